"""Traces of a run: named columns sampled once per control tick, stored as Parquet, with a
``summary.json`` beside them (config, metrics, versions, git revision)."""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Optional

import numpy as np

SHAPES_KEY = b"agonist.shapes"


class Trace:
    """Columns of equal length (one row per control tick); a column is (N,) or (N, k).

    ``meta`` holds run facts (rate, ticks completed, whether the run was interrupted).
    """

    def __init__(self, columns: Optional[dict] = None, meta: Optional[dict] = None):
        self.columns = {name: np.asarray(values) for name, values in (columns or {}).items()}
        self.meta = dict(meta or {})
        lengths = {len(values) for values in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"Trace: columns differ in length: {sorted(lengths)}")

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"Trace has no column '{name}'; columns: {', '.join(self.columns)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def to_parquet(self, path) -> None:
        """Writes the trace; (N, k) columns become k columns ``name[i]``, restored on reading."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays, names, shapes = [], [], {}
        for name, values in self.columns.items():
            flat = values.reshape(len(values), -1)
            shapes[name] = list(values.shape[1:])
            if values.ndim == 1:
                arrays.append(pa.array(values))
                names.append(name)
            else:
                for i in range(flat.shape[1]):
                    arrays.append(pa.array(flat[:, i]))
                    names.append(f"{name}[{i}]")
        table = pa.Table.from_arrays(arrays, names=names)
        table = table.replace_schema_metadata({SHAPES_KEY: json.dumps(shapes).encode(),
                                               b"agonist.meta": json.dumps(self.meta, default=str).encode()})
        pq.write_table(table, str(path))

    @classmethod
    def from_parquet(cls, path) -> "Trace":
        import pyarrow.parquet as pq

        table = pq.read_table(str(path))
        metadata = table.schema.metadata or {}
        shapes = json.loads(metadata.get(SHAPES_KEY, b"{}"))
        meta = json.loads(metadata.get(b"agonist.meta", b"{}"))
        columns = {}
        for name, shape in shapes.items():
            if not shape:
                columns[name] = table.column(name).to_numpy()
            else:
                width = int(np.prod(shape))
                parts = [table.column(f"{name}[{i}]").to_numpy() for i in range(width)]
                columns[name] = np.stack(parts, axis=1).reshape(-1, *shape)
        return cls(columns, meta)


def git_revision() -> str:
    """The git revision the installed package was built from (``-dirty`` when it had
    uncommitted changes), or "unknown"."""
    try:
        from agonist._build_info import GIT_REVISION
    except ImportError:
        return "unknown"
    return GIT_REVISION


def versions() -> dict:
    """Versions of what produced a result."""
    import mujoco
    import pinocchio

    from agonist import __version__

    return {"agonist": __version__, "mujoco": mujoco.__version__, "pinocchio": pinocchio.__version__,
            "numpy": np.__version__, "python": platform.python_version()}


def write_run(directory, trace: Trace, config: dict, metrics: dict) -> Path:
    """Writes ``trace.parquet`` and ``summary.json`` (config, metrics, run facts, versions and
    the git revision) into ``directory``, each atomically; returns the summary's path. The
    summary is valid JSON: a NaN or infinite metric is null, listed under ``nulls`` with why."""
    from agonist.outputs import replacing, write_json

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    with replacing(directory / "trace.parquet") as temporary:
        trace.to_parquet(temporary)
    interrupted = bool(trace.meta.get("interrupted"))
    summary = {"config": config, "metrics": metrics, "run": trace.meta, "interrupted": interrupted,
               "versions": versions(), "git_revision": git_revision()}
    reason = "the run was interrupted before it finished" if interrupted else "the run produced no finite value"
    return write_json(directory / "summary.json", summary, reason)
