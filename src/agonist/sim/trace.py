"""Traces of a run: named columns sampled once per control tick, held in memory as NumPy arrays
(the reproduction app writes them to Parquet: :mod:`agonist.app.runs`)."""

from __future__ import annotations

from typing import Optional

import numpy as np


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
