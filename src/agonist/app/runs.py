"""A run on disk (the reproduction app's): a :class:`~agonist.sim.Trace` as a Parquet file and the
``summary.json`` beside it (config, metrics, run facts, versions and git revision)."""

from __future__ import annotations

import json
import platform
from pathlib import Path

import mujoco
import numpy as np
import pinocchio
import pyarrow as pa
import pyarrow.parquet as pq

from agonist._core import __version__
from agonist.app.outputs import replacing, write_json
from agonist.sim.trace import Trace

#: The Parquet schema's metadata keys: the shape of each column, and the trace's run facts.
SHAPES_KEY = b"agonist.shapes"
META_KEY = b"agonist.meta"


def write_trace(trace: Trace, path) -> None:
    """Writes ``trace`` to the Parquet file ``path``; an (N, k) column becomes k columns
    ``name[i]``, which :func:`read_trace` puts back together."""
    arrays, names, shapes = [], [], {}
    for name, values in trace.columns.items():
        shapes[name] = list(values.shape[1:])
        if values.ndim == 1:
            arrays.append(pa.array(values))
            names.append(name)
            continue
        flat = values.reshape(len(values), -1)
        for i in range(flat.shape[1]):
            arrays.append(pa.array(flat[:, i]))
            names.append(f"{name}[{i}]")
    table = pa.Table.from_arrays(arrays, names=names)
    table = table.replace_schema_metadata({SHAPES_KEY: json.dumps(shapes).encode(),
                                           META_KEY: json.dumps(trace.meta, default=str).encode()})
    pq.write_table(table, str(path))


def read_trace(path) -> Trace:
    """The trace :func:`write_trace` wrote to ``path``, each column in its shape."""
    table = pq.read_table(str(path))
    metadata = table.schema.metadata or {}
    shapes = json.loads(metadata.get(SHAPES_KEY, b"{}"))
    meta = json.loads(metadata.get(META_KEY, b"{}"))
    columns = {}
    for name, shape in shapes.items():
        if not shape:
            columns[name] = table.column(name).to_numpy()
            continue
        width = int(np.prod(shape))
        parts = [table.column(f"{name}[{i}]").to_numpy() for i in range(width)]
        columns[name] = np.stack(parts, axis=1).reshape(-1, *shape)
    return Trace(columns, meta)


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
    return {"agonist": __version__, "mujoco": mujoco.__version__, "pinocchio": pinocchio.__version__,
            "numpy": np.__version__, "python": platform.python_version()}


def write_run(directory, trace: Trace, config: dict, metrics: dict) -> Path:
    """Writes ``trace.parquet`` and ``summary.json`` (config, metrics, run facts, versions and
    the git revision) into ``directory``, each atomically; returns the summary's path. The
    summary is valid JSON: a NaN or infinite metric is null, listed under ``nulls`` with why."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    with replacing(directory / "trace.parquet") as temporary:
        write_trace(trace, temporary)
    interrupted = bool(trace.meta.get("interrupted"))
    summary = {"config": config, "metrics": metrics, "run": trace.meta, "interrupted": interrupted,
               "versions": versions(), "git_revision": git_revision()}
    reason = "the run was interrupted before it finished" if interrupted else "the run produced no finite value"
    return write_json(directory / "summary.json", summary, reason)
