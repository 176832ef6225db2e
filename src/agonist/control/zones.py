"""Keep-out and keep-in zones for the whole arm: its links as capsules, the zones as boxes,
spheres and cylinders, and a passive, bounded barrier on the nearest points of every (capsule,
zone) pair that any composition superimposes like any task (docs/theory.md, "Zones").

Within a margin delta of a zone the clearance d (capsule surface to zone surface) meets a force
f(d) = min(k (delta - d), F_max) along its gradient, with the potential V(d) = integral_d^delta
f, and a damper that grows from zero at the margin; past the surface the force stays F_max.
The barrier's stored energy is the sum of V, so the composition stays passive.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Optional

import numpy as np

from agonist import _core
from agonist.arm.robot import Robot
from agonist.control.tasks import _TaskProtocol
from agonist.errors import ConfigError
from agonist.validation import number, positive, vector

_OWNER = "Zone"


def _rotation(rotation) -> np.ndarray:
    if rotation is None:
        return np.eye(3)
    matrix = np.asarray(rotation, dtype=float)
    if matrix.shape != (3, 3):
        raise ConfigError(f"{_OWNER}: rotation must be a 3 x 3 rotation matrix, got shape {matrix.shape}")
    return matrix


def box(centre, half_size, rotation=None, keep_in: bool = False, name: str = "box") -> _core.Zone:
    """A box zone: centre [m], half-extents [m] along its axes, rotation (its axes in the world)."""
    return _core.Zone(_core.ZoneShape.box, vector(_OWNER, "centre", centre, 3, "m"),
                      _rotation(rotation), vector(_OWNER, "half_size", half_size, 3, "m"), bool(keep_in), name)


def sphere(centre, radius: float, keep_in: bool = False, name: str = "sphere") -> _core.Zone:
    """A sphere zone: centre [m], radius [m]."""
    return _core.Zone(_core.ZoneShape.sphere, vector(_OWNER, "centre", centre, 3, "m"), np.eye(3),
                      np.array([positive(_OWNER, "radius", radius, "m"), 0.0, 0.0]), bool(keep_in), name)


def cylinder(centre, radius: float, half_length: float, rotation=None, keep_in: bool = False,
             name: str = "cylinder") -> _core.Zone:
    """A cylinder zone: centre [m], radius [m], half-length [m] along its own z, rotation (its
    axes in the world)."""
    return _core.Zone(_core.ZoneShape.cylinder, vector(_OWNER, "centre", centre, 3, "m"), _rotation(rotation),
                      np.array([positive(_OWNER, "radius", radius, "m"),
                                positive(_OWNER, "half_length", half_length, "m"), 0.0]), bool(keep_in), name)


def capsule(frame: str, start, end, radius: float) -> _core.LinkCapsule:
    """A link as a capsule: the segment from start to end [m] in ``frame``'s coordinates, radius [m]."""
    owner = "LinkCapsule"
    return _core.LinkCapsule(str(frame), vector(owner, "start", start, 3, "m"), vector(owner, "end", end, 3, "m"),
                             number(owner, "radius", radius))


class ZoneBarrier(_TaskProtocol, _core.ZoneBarrier):
    """Zones against capsules on ``robot``'s links; its telemetry: clearance [m] and force [N] per
    (capsule, zone) pair, capsule-major, and energy [J].

    Args:
        robot: the controller's model.
        capsules: the links as :func:`capsule` s (at least one).
        zones: :func:`box`, :func:`sphere` and :func:`cylinder` zones (keep-out, or keep_in=True).
        margin: delta [m], the clearance at which the barrier starts acting.
        max_force: F_max [N], the most a pair pushes with (also past the surface).
        stiffness: k [N/m]; default F_max / delta (F_max at contact).
        damping: b [N s/m] at the surface; default 0.05 s x k.
        name: the task's name in traces.
    """

    def __init__(self, robot: Robot, capsules: Sequence, zones: Sequence, margin: float = 0.05,
                 max_force: float = 50.0, stiffness: Optional[float] = None, damping: Optional[float] = None,
                 name: str = "zones"):
        owner = "ZoneBarrier"
        for field, items, kind in (("capsules", capsules, _core.LinkCapsule), ("zones", zones, _core.Zone)):
            wrong = [type(item).__name__ for item in items if not isinstance(item, kind)]
            if wrong:
                raise ConfigError(f"{owner}: {field} must be {kind.__name__}s (agonist.control.zones), got {wrong}")
        super().__init__(robot.model, list(capsules), list(zones), number(owner, "margin [m]", margin),
                         number(owner, "max_force [N]", max_force),
                         0.0 if stiffness is None else number(owner, "stiffness [N/m]", stiffness),
                         -1.0 if damping is None else number(owner, "damping [N s/m]", damping), name)
        self.robot = robot

    def __repr__(self) -> str:
        return f"ZoneBarrier({len(self.capsules)} capsules, {len(self.zones)} zones, margin={self.margin:g})"
