"""Targets along a run, as arrays: what ``simulate(targets=...)`` sets before each control tick.

A :class:`TargetSchedule` moves one task's target along a plan: row k of each part is set before
tick k. The compiled loop reads the arrays directly, with no Python per tick; called as
``schedule(k, time)`` it sets tick k's row itself (what the Python loop does).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from agonist._core import FrameTask, JointTask
from agonist.errors import ConfigError
from agonist.validation import rotations, whole


@dataclass(frozen=True)
class TargetSchedule:
    """The targets of one task along a run.

    Args:
        task: a FrameTask or a JointTask.
        position: the target per tick, N x 3 [m] (frame task) or N x joints [rad] (joint task).
        rotation: the target rotation per tick (N x 3 x 3), or one 3 x 3 for every tick (frame
            task only).
        velocity: the target's velocity per tick, N x 3 [m/s] or N x joints [rad/s].
        angular_velocity: N x 3 [rad/s] (frame task only).
        periodic: repeat the rows: tick k takes row k mod N (a cyclic trajectory planned once).
        repeat_from: periodic: past the last row the rows from this one repeat (a lead-in, such
            as a start-up ramp, then the cycle): tick k >= N takes row
            repeat_from + (k - repeat_from) mod (N - repeat_from).
    A part left None keeps the task's own value (as ``set_target`` does).
    """

    task: Union[FrameTask, JointTask]
    position: Optional[np.ndarray] = None
    rotation: Optional[np.ndarray] = None
    velocity: Optional[np.ndarray] = None
    angular_velocity: Optional[np.ndarray] = None
    periodic: bool = False
    repeat_from: int = 0

    def __post_init__(self):
        owner = f"TargetSchedule({type(self.task).__name__})"
        object.__setattr__(self, "repeat_from", whole(owner, "repeat_from", self.repeat_from, 0, "rows"))
        frame = isinstance(self.task, FrameTask)
        if not frame and not isinstance(self.task, JointTask):
            raise ConfigError(f"{owner}: task must be a FrameTask or a JointTask, got {type(self.task).__name__}")
        width = 3 if frame else self.task.rows
        parts = {"position": width, "velocity": width}
        if frame:
            parts.update(rotation=9, angular_velocity=3)
        elif self.rotation is not None or self.angular_velocity is not None:
            raise ConfigError(f"{owner}: rotation and angular_velocity are parts of a frame task's target")
        for name, columns in parts.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _rows(value, columns, owner, name))
        if self.rotation is not None:
            rotations(owner, "rotation", self.rotation.reshape(-1, 3, 3))
        longest = max((len(part) for part in self.parts().values()), default=1)
        if self.repeat_from and (not self.periodic or self.repeat_from >= longest):
            raise ConfigError(f"{owner}: repeat_from = {self.repeat_from} must be a row of a periodic schedule "
                              f"(0 .. {longest - 1})")

    def rows(self) -> int:
        """The ticks the schedule covers (a part of one row, or a periodic one, covers any number)."""
        lengths = [len(part) for part in self.parts().values() if len(part) > 1]
        return min(lengths) if lengths and not self.periodic else np.iinfo(np.int64).max

    def __call__(self, k: int, _time: float = 0.0) -> None:
        """Sets the targets of tick ``k``, straight through the task's compiled setters: the rows
        were checked when the schedule was made (a 1 kHz loop in Python sets them every tick)."""
        def row(part: np.ndarray) -> np.ndarray:
            if len(part) == 1:
                return part[0]
            if self.periodic and k >= len(part):
                return part[self.repeat_from + (k - self.repeat_from) % (len(part) - self.repeat_from)]
            return part[k]

        task = self.task
        if self.position is not None:
            task.set_target_position(row(self.position))
        if not isinstance(task, FrameTask):
            if self.velocity is not None:
                task.set_target_velocity(row(self.velocity))
            return
        if self.rotation is not None:
            task.set_target_rotation(row(self.rotation).reshape(3, 3))
        if self.velocity is not None or self.angular_velocity is not None:
            twist = task.target_velocity
            task.set_target_velocity(twist[:3] if self.velocity is None else row(self.velocity),
                                     twist[3:] if self.angular_velocity is None else row(self.angular_velocity))

    def bind(self, loop, first_tick: int = 0) -> None:
        """Hands the arrays to a compiled loop (agonist._sim.Loop); its tick ``first_tick`` takes
        row 0 (a schedule started during a run)."""
        parts = self.parts()
        if isinstance(self.task, FrameTask):
            loop.schedule_frame(self.task, self.periodic, *(parts.get(name, np.zeros((0, width))) for name, width in
                                             (("position", 3), ("rotation", 9), ("velocity", 3),
                                              ("angular_velocity", 3))), self.repeat_from, first_tick)
        else:
            width = self.task.rows
            loop.schedule_joints(self.task, self.periodic, parts.get("position", np.zeros((0, width))),
                                 parts.get("velocity", np.zeros((0, width))), self.repeat_from, first_tick)

    def parts(self) -> dict:
        """The parts given, by name (position, rotation, velocity, angular_velocity), as checked rows."""
        names = ("position", "rotation", "velocity", "angular_velocity")
        return {name: getattr(self, name) for name in names if getattr(self, name) is not None}


def _rows(value, columns: int, owner: str, field: str) -> np.ndarray:
    """``value`` as a C-contiguous (rows x columns) float array: one target (a vector, or a 3 x 3
    rotation) is one row; a stack of them (N x columns, N x 3 x 3) is one row per tick."""
    array = np.asarray(value, dtype=float)
    one_target = array.ndim == 0 or (array.ndim == 1 and columns > 1) or (columns == 9 and array.shape == (3, 3))
    rows = array.reshape(1, -1) if one_target else array.reshape(len(array), -1)
    if rows.shape[1] != columns or len(rows) == 0:
        raise ConfigError(f"{owner}: {field} must be {columns} numbers or one row of {columns} per tick, "
                          f"got shape {array.shape}")
    if not np.all(np.isfinite(rows)):
        row = int(np.argwhere(~np.isfinite(rows))[0][0])
        raise ConfigError(f"{owner}: {field} must be finite, got a non-finite entry in row {row}")
    return np.ascontiguousarray(rows)
