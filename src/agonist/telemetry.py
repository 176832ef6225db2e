"""Telemetry as one float vector per tick and its layout: the C++ control tree writes every
task's blocks into one preallocated vector, and this splits them back into named arrays (for
one tick, or for a recorded ticks x size array)."""

from __future__ import annotations

import numpy as np


def split_telemetry(values: np.ndarray, layout: list) -> dict:
    """Named blocks from one telemetry vector, or from a ticks x size array of them.

    ``layout`` holds (name, offset, size, boolean, scalar) per block: boolean blocks come back
    as bool arrays, scalar blocks as one number (per tick), every other block as a copy."""
    values = np.asarray(values)
    blocks = {}
    for name, offset, size, boolean, scalar in layout:
        block = values[..., offset:offset + size]
        if scalar:
            block = block[..., 0]
        blocks[name] = block.astype(bool) if boolean else np.array(block, copy=True)
    return blocks
