"""Writing results: every file atomically (a temporary file in the same folder, then a rename),
so that an interrupt or a crash leaves either the whole file or none, and JSON that is valid
(non-finite numbers become null, and the summary lists where and why)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Optional


@contextmanager
def replacing(path) -> Iterator[Path]:
    """A temporary path beside ``path`` (with the same suffix, so that writers that go by it
    keep working) to write to; when the block ends normally it replaces ``path``, otherwise it
    is removed and ``path`` is left as it was. The folder is made if it is missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
    os.close(handle)
    try:
        yield Path(temporary)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> Path:
    """Writes ``text`` to ``path`` atomically; returns the path."""
    with replacing(path) as temporary:
        temporary.write_text(text)
    return Path(path)


def finite_json(value: Any, reason: str = "", path: str = "") -> tuple:
    """``value`` with every NaN or infinite float (also in NumPy scalars and arrays) replaced by
    None, and the list of what was replaced: ``[{"field": "metrics.x", "value": "NaN",
    "reason": ...}]``. ``reason`` says why such values arose (e.g. the run was interrupted)."""
    nulls: list = []

    def clean(item: Any, where: str) -> Any:
        if hasattr(item, "tolist") and not isinstance(item, (str, bytes)):
            item = item.tolist()
        if isinstance(item, float) and not math.isfinite(item):
            text = "NaN" if math.isnan(item) else "inf" if item > 0 else "-inf"
            why = "not a number" if text == "NaN" else "infinite"
            nulls.append({"field": where, "value": text, "reason": f"{why}{': ' + reason if reason else ''}"})
            return None
        if isinstance(item, dict):
            return {key: clean(entry, f"{where}.{key}" if where else str(key)) for key, entry in item.items()}
        if isinstance(item, (list, tuple)):
            return [clean(entry, f"{where}[{index}]") for index, entry in enumerate(item)]
        return item

    return clean(value, path), nulls


def write_json(path, value: Any, reason: str = "", indent: Optional[int] = 2) -> Path:
    """Writes ``value`` as valid JSON, atomically. A dict whose values hold NaN or inf gets them
    as null, listed under ``"nulls"`` (field, value, reason); anything JSON cannot hold is
    written as its text."""
    cleaned, nulls = finite_json(value, reason)
    if nulls and isinstance(cleaned, dict):
        cleaned["nulls"] = nulls
    return write_text(path, json.dumps(cleaned, indent=indent, allow_nan=False, default=str) + "\n")
