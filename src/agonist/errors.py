"""The errors agonist raises, all derived from one base, :class:`AgonistError`.

- :class:`ConfigError`: an invalid parameter or configuration, raised where it is given (a
  constructor, a setter, a configuration file), never inside a control tick. It is also a
  ``ValueError``. The C++ core throws it too (``agonist::ConfigError``): both languages raise the
  same Python type.
- :class:`UnreachableTargetError`: the postural optimiser cannot place a frame at a target within
  its tolerances (the target is out of reach, or every restart ends in a local minimum). It is
  also a ``ValueError`` (the target is a bad argument), but not a ConfigError.
- :class:`SweepPointError`: a point of a sweep failed for a reason other than its configuration
  (a point with an invalid configuration raises ConfigError, naming the point). It is also a
  ``RuntimeError``; the point's own error is its ``__cause__``.

- :class:`RobotError`: a real robot's interface (libfranka) refused or failed an operation outside
  a control run: connecting, reading the state, loading its model, setting its thresholds. It is
  also a ``RuntimeError``; the interface's own exception is its ``__cause__``. (An error inside a
  run ends the run and is kept in its record instead.)

``except agonist.AgonistError`` catches all of them. Every message names the owner, the field
(or the point) and the value.
"""

from __future__ import annotations

from typing import Optional

from agonist._core import AgonistError, ConfigError

__all__ = ["AgonistError", "ConfigError", "RobotError", "SweepPointError", "UnreachableTargetError"]


class UnreachableTargetError(AgonistError, ValueError):
    """A target that inverse kinematics cannot reach within its tolerances; the message names
    the target [m] (and, along a trajectory, its time [s]) and the residual left."""


class RobotError(AgonistError, RuntimeError):
    """A robot interface's error outside a run; the message names what was asked and the
    interface's error (e.g. ``connecting to 172.16.0.2: NetworkException: ...``)."""


class SweepPointError(AgonistError, RuntimeError):
    """A sweep point that failed; the message names the point and its error.

    Args:
        message: what failed, naming the point.
        point: the point's id (see ``agonist.app.sweep.point_id``), or None.
        overrides: the point's dotted overrides, or None.
    """

    def __init__(self, message: str, point: Optional[str] = None, overrides: Optional[dict] = None):
        super().__init__(message)
        self.point = point
        self.overrides = overrides

    def __reduce__(self):
        # a failure in a worker process reaches the sweep pickled: keep the point with it
        return type(self), (str(self), self.point, self.overrides)
