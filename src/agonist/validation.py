"""The checks of the parameters the library takes: numbers, vectors and rotations.

Each check returns the value converted (a float, a flat float array, a 3 x 3 array) or raises
:class:`~agonist.ConfigError` with a one-line message that names the owner, the field and the
value, in the words of the C++ core's checks (``include/agonist/validation.hpp``), e.g.
``"Push on 'link7': duration [s] must be finite and > 0, got 0"``. They run where a parameter is
given (a constructor, a setter), never inside a control tick's C++ code.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Optional

import numpy as np

from agonist.errors import ConfigError

__all__ = ["ROTATION_TOLERANCE", "finite", "is_rotation", "non_negative", "number", "positive", "rotation",
           "rotations", "vector", "whole"]

#: How far a rotation may be from orthonormal with det +1: the largest entry of |R^T R - I|
#: (and 3 x this for |det R - 1|).
ROTATION_TOLERANCE = 1e-6


def _named(field: str, unit: str) -> str:
    """The field as a message names it: with its unit in brackets, as the C++ core does."""
    return f"{field} [{unit}]" if unit else field


def _shown(value) -> str:
    """A value as a one-line message shows it (an array as its list of entries)."""
    return str(value.tolist()) if isinstance(value, np.ndarray) else repr(value)


def number(owner: str, field: str, value) -> float:
    """``value`` as a float if it is a real number (not a bool, not a string; NaN and inf pass:
    for a field whose range the C++ constructor that takes it checks)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise ConfigError(f"{owner}: {field} must be a number, got {value!r}")
    return float(value)


def finite(owner: str, field: str, value, unit: str = "") -> float:
    """``value`` as a finite float."""
    converted = number(owner, field, value)
    if not math.isfinite(converted):
        raise ConfigError(f"{owner}: {_named(field, unit)} must be finite, got {value}")
    return converted


def non_negative(owner: str, field: str, value, unit: str = "") -> float:
    """``value`` as a finite float >= 0."""
    converted = number(owner, field, value)
    if not (math.isfinite(converted) and converted >= 0.0):
        raise ConfigError(f"{owner}: {_named(field, unit)} must be finite and >= 0, got {value}")
    return converted


def positive(owner: str, field: str, value, unit: str = "") -> float:
    """``value`` as a finite float > 0."""
    converted = number(owner, field, value)
    if not (math.isfinite(converted) and converted > 0.0):
        raise ConfigError(f"{owner}: {_named(field, unit)} must be finite and > 0, got {value}")
    return converted


def whole(owner: str, field: str, value, minimum: int = 0, unit: str = "") -> int:
    """``value`` as an int >= ``minimum`` (an integral float such as 2.0 is accepted)."""
    converted = number(owner, field, value)
    if not (math.isfinite(converted) and converted == int(converted) and converted >= minimum):
        raise ConfigError(f"{owner}: {_named(field, unit)} must be a whole number >= {minimum}, got {value}")
    return int(converted)


def vector(owner: str, field: str, value, size: Optional[int], unit: str = "",
           require_finite: bool = True) -> np.ndarray:
    """``value`` (any array-like) as a flat float array of ``size`` entries (any number when
    ``size`` is None), every one finite unless ``require_finite`` is False (where the C++ call
    that takes it checks that itself). A float64 array of shape (size,) is returned as it is,
    without a copy."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.ndim == 1 and size in (None, value.size):
        array = value
    else:
        try:
            array = np.asarray(value, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            count = "" if size is None else f"{size} "
            raise ConfigError(f"{owner}: {_named(field, unit)} must be {count}numbers, got {value!r}") from None
        if size is not None and array.size != size:
            raise ConfigError(f"{owner}: {field} must have {size} entries, got {array.size}: {_shown(value)}")
    if require_finite and not np.isfinite(array).all():
        raise ConfigError(f"{owner}: {_named(field, unit)} must be finite, got {array.tolist()}")
    return array


def postures(owner: str, value, joints: int) -> np.ndarray:
    """``value`` as postures: N x ``joints`` finite numbers [rad], N >= 1 (one posture may be given
    flat); a ConfigError names the owner, the shape wanted and the one given."""
    try:
        array = np.atleast_2d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ConfigError(f"{owner}: postures must be N x {joints} numbers [rad], got {value!r}") from None
    if array.ndim != 2 or array.shape[1] != joints or len(array) == 0:
        raise ConfigError(f"{owner}: postures must be N x {joints} [rad] (N >= 1), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ConfigError(f"{owner}: postures must be finite [rad]")
    return array


def is_rotation(matrices) -> np.ndarray:
    """Whether each 3 x 3 matrix of ``matrices`` (..., 3, 3) is a rotation: finite, R^T R = I
    and det R = +1 within ROTATION_TOLERANCE (a few dozen flops each: cheap enough for every
    tick). One bool per matrix."""
    matrices = np.asarray(matrices, dtype=float)
    finite_entries = np.isfinite(matrices).all(axis=(-2, -1))
    matrices = np.where(finite_entries[..., None, None], matrices, 0.0)
    gram_error = np.abs(np.swapaxes(matrices, -1, -2) @ matrices - np.eye(3)).max(axis=(-2, -1))
    determinant_error = np.abs(np.linalg.det(matrices) - 1.0)
    return finite_entries & (gram_error <= ROTATION_TOLERANCE) & (determinant_error <= 3 * ROTATION_TOLERANCE)


def _matrices(owner: str, field: str, value) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{owner}: {field} must be 3 x 3 rotation matrices, got {value!r}") from None
    if array.ndim < 2 or array.shape[-2:] != (3, 3):
        raise ConfigError(f"{owner}: {field} must be 3 x 3, got shape {array.shape}")
    return array


def _refuse_non_rotations(owner: str, field: str, stack: np.ndarray) -> None:
    refused = np.flatnonzero(~is_rotation(stack))
    if refused.size:
        row = f" row {refused[0]}" if len(stack) > 1 else ""
        raise ConfigError(f"{owner}: {field}{row} = {stack[refused[0]].round(4).tolist()} is not a rotation: it "
                          f"must be orthonormal with det +1 (within {ROTATION_TOLERANCE:g})")


def rotations(owner: str, field: str, matrices) -> np.ndarray:
    """``matrices`` (..., 3, 3) as an (N, 3, 3) float array of rotations (see
    :func:`is_rotation`); the error names the first row that is not one, and its entries."""
    stack = _matrices(owner, field, matrices).reshape(-1, 3, 3)
    _refuse_non_rotations(owner, field, stack)
    return stack


def rotation(owner: str, field: str, value) -> np.ndarray:
    """``value`` as a 3 x 3 float array if it is a rotation (see :func:`is_rotation`)."""
    matrix = _matrices(owner, field, value)
    if matrix.shape != (3, 3):
        raise ConfigError(f"{owner}: {field} must be 3 x 3, got shape {matrix.shape}")
    _refuse_non_rotations(owner, field, matrix[np.newaxis])
    return matrix
