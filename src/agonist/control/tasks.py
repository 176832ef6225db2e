"""Tasks: a core law bound to a frame of the robot model, or to its joints.

Each task is a node of the C++ control tree (:mod:`agonist._core`): a composition ticks it once
per control period on the Robot's model, and it returns J^T h. The law is a
:class:`~agonist.FractalImpedance` (paper 000, 001) or a :class:`~agonist.LinearImpedance`
(paper 002) with one axis per controlled coordinate; the task shares it, so its phases and
retuning are visible between ticks. The task protocol every composition relies on is ``rows``,
``jacobian()``, ``torque()`` and ``telemetry()``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Optional

import numpy as np

from agonist import _core
from agonist._core import (
    FractalImpedance,
    LinearImpedance,
    OrientationError,
    orientation_error,
)
from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from agonist.telemetry import split_telemetry
from agonist.validation import rotation as checked_rotation
from agonist.validation import vector

#: The task-space coordinates a frame task can control, world-aligned: positions, then rotations.
FRAME_AXES = ("x", "y", "z", "rx", "ry", "rz")


def _law_size(law, owner: str) -> int:
    if not isinstance(law, (FractalImpedance, LinearImpedance)):
        raise ConfigError(f"{owner}: law must be a FractalImpedance or a LinearImpedance, got {type(law).__name__}")
    return len(law)


def _set(setter, value, checked) -> None:
    """Calls a C++ setter with ``value`` as it is where it is a finite float64 array (one of the
    right shape converts without a copy), else with ``checked()``, which converts, or raises a
    ConfigError naming the field (a NaN target among them)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and np.isfinite(value).all():
        try:
            setter(value)
            return
        except TypeError:
            pass
    setter(checked())


def _orientation(value, owner: str) -> OrientationError:
    if isinstance(value, OrientationError):
        return value
    if value not in OrientationError.__members__:
        raise ConfigError(f"{owner}: orientation must be one of {tuple(OrientationError.__members__)}, got '{value}'")
    return OrientationError[value]


# What the mixin below is mixed into: a C++ task (at run time the mixin's base is object, so that
# the C++ class comes right after it in the order of bases).
if TYPE_CHECKING:
    _CppTask = _core.Task
else:
    _CppTask = object


class _TaskProtocol(_CppTask):
    """What every task adds in Python: its robot, its law, and telemetry outside a controller."""

    robot: Robot
    law = None

    def _require_target(self) -> None:
        """Raises ConfigError when the task lacks a target it needs (each task says which)."""

    @property
    def fault(self) -> bool:
        """The task's fault (its law's, or a missing target at the last tick)."""
        return self.fault_reason != _core.FaultReason.none

    def torque(self) -> np.ndarray:
        """J^T h [N m] at the robot's current state (after robot.update); this advances the law
        one tick, as a composition's tick does."""
        self._require_target()
        return self.tick(self.robot.model)

    def telemetry(self) -> dict:
        """What the last tick saw, keyed by field (see Controller.telemetry for the fields)."""
        layout, values = self.own_telemetry()
        return split_telemetry(values, layout)


class FrameTask(_TaskProtocol, _core.FrameTask):
    """Drives a frame of the robot, or a point fixed on it, towards a target pose.

    Args:
        robot: the controller's model.
        frame: the frame's name (e.g. ``"flange"``, ``"link4"``).
        law: a FractalImpedance or LinearImpedance with one axis per controlled coordinate.
        axes: the controlled coordinates, a subset of ``FRAME_AXES`` in that order (world-aligned
            x, y, z [m] and rx, ry, rz [rad]); default all six for a 6-axis law, x, y, z for 3.
        offset: a point [m] fixed on the frame, in the frame's own axes (default its origin).
        orientation: ``OrientationError.rotation_vector`` (log(R_d R^T), world frame) or
            ``OrientationError.euler_xyz`` (differences of roll-pitch-yaw, paper 000 Table 1), or
            their names.
        name: the task's name in traces (default the frame's).
    """

    def __init__(self, robot: Robot, frame: str, law, axes: Optional[Sequence[str]] = None,
                 offset=None, orientation="rotation_vector", name: Optional[str] = None):
        owner = f"FrameTask '{frame}'"
        size = _law_size(law, owner)
        if axes is None:
            defaults = {6: FRAME_AXES, 3: FRAME_AXES[:3]}
            if size not in defaults:
                raise ConfigError(f"{owner}: a {size}-axis law needs axes=... naming its {size} coordinates")
            axes = defaults[size]
        axes = tuple(axes)
        unknown = [axis for axis in axes if axis not in FRAME_AXES]
        if unknown or len(set(axes)) != len(axes) or list(axes) != sorted(axes, key=FRAME_AXES.index):
            raise ConfigError(f"{owner}: axes must be distinct names from {FRAME_AXES} in that order, got {axes}")
        if len(axes) != size:
            raise ConfigError(f"{owner}: the law has {size} axes but axes names {len(axes)}: {axes}")
        mode = _orientation(orientation, owner)
        point = np.zeros(3) if offset is None else vector(owner, "offset", offset, 3, "m")
        super().__init__(robot.model, frame, law, [_core.FrameAxis[axis] for axis in axes], point, mode,
                         name or frame)
        self.robot, self.frame, self.law, self.axes = robot, frame, law, axes
        self.axis_kinds = tuple("rotation" if axis.startswith("r") else "translation" for axis in axes)
        self.orientation = mode.name
        self.offset = None if offset is None else point
        self._rows = np.array([FRAME_AXES.index(axis) for axis in axes])
        self._needs_position = any(not axis.startswith("r") for axis in axes)
        self._needs_rotation = any(axis.startswith("r") for axis in axes)
        self._owner = owner

    def set_target(self, position=None, rotation=None, velocity=None, angular_velocity=None) -> None:
        """Sets the target: position [m] (3,), rotation (3 x 3) or a placement (anything with
        ``translation`` and ``rotation``, e.g. ``robot.frame_placement(...)``) as ``position``,
        and optionally the target's linear [m/s] and angular [rad/s] velocity (world frame;
        default zero). Parts left as None keep their previous value."""
        if hasattr(position, "translation") and hasattr(position, "rotation"):
            position, rotation = position.translation, position.rotation
        if position is not None:
            _set(self.set_target_position, position, lambda: vector(self._owner, "position", position, 3, "m"))
        if rotation is not None:
            self.set_target_rotation(checked_rotation(self._owner, "rotation", rotation))
        if velocity is not None or angular_velocity is not None:
            twist = self.target_velocity
            linear = twist[:3] if velocity is None else velocity
            angular = twist[3:] if angular_velocity is None else angular_velocity
            self.set_target_velocity(vector(self._owner, "velocity", linear, 3, "m/s"),
                                     vector(self._owner, "angular_velocity", angular, 3, "rad/s"))

    def coordinate(self, axis: int) -> float:
        """The measured value of controlled translation ``axis`` (an index into ``axes``) [m]."""
        row = self._translation_row(axis)
        return float(self.robot.frame_position(self.frame_index, self.offset)[row])

    def set_axis_target(self, axis: int, value: float, velocity: float = 0.0) -> None:
        """Moves the target of one controlled translation axis [m] with its velocity [m/s]."""
        self._translation_row(axis)
        self._require_target()
        super().set_axis_target(axis, float(value), float(velocity))

    def _translation_row(self, axis: int) -> int:
        if not 0 <= axis < len(self.axes) or self.axes[axis].startswith("r"):
            raise ConfigError(f"{self._owner}: axis {axis} must index a translation in {self.axes}")
        return int(self._rows[axis])

    def _require_target(self) -> None:
        if self._needs_position and self.target_position is None:
            raise ConfigError(f"{self._owner}: no target position; call set_target(position=...) first")
        if self._needs_rotation and self.target_rotation is None:
            raise ConfigError(f"{self._owner}: no target rotation; call set_target(rotation=...) first")

    def jacobian(self) -> np.ndarray:
        """The controlled rows of the frame's world-aligned Jacobian (rows x nv) at the robot's
        current state."""
        return self.robot.frame_jacobian(self.frame_index, self.offset)[self._rows]

    def error(self) -> np.ndarray:
        """e = x_d - x for the controlled coordinates [m, rad] at the robot's current state."""
        self._require_target()
        full = np.zeros(6)
        if self._needs_position:
            full[:3] = self.target_position - self.robot.frame_position(self.frame_index, self.offset)
        rotation = self.target_rotation
        if self._needs_rotation and rotation is not None:
            full[3:] = orientation_error(rotation, self.robot.frame_rotation(self.frame_index),
                                         OrientationError[self.orientation])
        return full[self._rows]

    def __repr__(self) -> str:
        return f"FrameTask('{self.frame}', axes={self.axes}, law={self.law!r})"


class JointTask(_TaskProtocol, _core.JointTask):
    """Drives joints towards a target configuration: paper 002 eq. 14 with a LinearImpedance
    (tau_q = K_q (q_0 - q) - B_q dq), or an FIC per joint.

    Args:
        robot: the controller's model.
        law: one axis per controlled joint.
        joints: the controlled joints, by name or index (default all).
        target: q_0 [rad] of the controlled joints (may also be set later with set_target).
        name: the task's name in traces.
    """

    def __init__(self, robot: Robot, law, joints: Optional[Sequence] = None, target=None, name: str = "joints"):
        owner = "JointTask"
        size = _law_size(law, owner)
        indices = [robot.joint_index(joint) for joint in (range(robot.nv) if joints is None else joints)]
        if len(set(indices)) != len(indices):
            raise ConfigError(f"{owner}: joints = {[robot.joint_names[i] for i in indices]} names a joint twice: "
                              f"each joint at most once")
        if len(indices) != size:
            raise ConfigError(f"{owner}: the law has {size} axes but {len(indices)} joints are named")
        super().__init__(robot.model, law, indices, name)
        self.robot, self.law = robot, law
        self.joints = np.array(indices)
        self.axis_kinds = ("rotation",) * size  # revolute joints: rad, N m
        self._owner = owner
        if target is not None:
            self.set_target(target)

    def set_target(self, position=None, velocity=None) -> None:
        """Sets q_0 [rad] and optionally the target joint velocity [rad/s] (default zero)."""
        if position is not None:
            self.set_target_position(vector(self._owner, "target", position, self.rows, "rad"))
        if velocity is not None:
            self.set_target_velocity(vector(self._owner, "velocity", velocity, self.rows, "rad/s"))

    @property
    def target(self) -> Optional[np.ndarray]:
        """q_0 [rad] of the controlled joints (None until set)."""
        return self.target_position

    def coordinate(self, axis: int) -> float:
        """The measured position of controlled joint ``axis`` (an index into ``joints``) [rad]."""
        return float(self.robot.q[self.joints[self._axis(axis)]])

    def set_axis_target(self, axis: int, value: float, velocity: float = 0.0) -> None:
        """Moves the target of one controlled joint [rad] with its velocity [rad/s]."""
        self._require_target()
        super().set_axis_target(self._axis(axis), float(value), float(velocity))

    def _axis(self, axis: int) -> int:
        if not 0 <= axis < self.rows:
            raise ConfigError(f"{self._owner}: axis {axis} out of range [0, {self.rows})")
        return axis

    def _require_target(self) -> None:
        if self.target_position is None:
            raise ConfigError(f"{self._owner}: no target; pass target=... or call set_target(...) first")

    def jacobian(self) -> np.ndarray:
        """The selection matrix of the controlled joints (rows x nv)."""
        return super().jacobian()

    def error(self) -> np.ndarray:
        """q_0 - q of the controlled joints [rad] at the robot's current state."""
        self._require_target()
        return self.target_position - self.robot.q[self.joints]

    def __repr__(self) -> str:
        return f"JointTask(joints={self.joints.tolist()}, law={self.law!r})"


class Task(_core.PythonTask):
    """The base of a task written in Python: subclass it and define ``jacobian()`` (rows x nv)
    and ``wrench()`` (rows,) at the robot's current state; its torque is J^T h, and it plugs into
    any composition like the built-in tasks (the tree calls it once per tick). Not real-time: the
    tree calls back into the interpreter. An exception in either method is raised again by the
    controller after the tick (the tick itself returns the safe output).

    Args:
        robot: the controller's model (read its state in ``jacobian`` and ``wrench``).
        rows: the number of coordinates the task controls.
        name: the task's name in traces.
    """

    def __init__(self, robot: Robot, rows: int, name: str = "task"):
        super().__init__(name, int(rows), robot.nv)
        self.robot = robot
        self.error_raised: Optional[BaseException] = None

    def evaluate(self):
        """(J, h) for the tree: called once per tick."""
        try:
            return np.asarray(self.jacobian(), dtype=float), np.asarray(self.wrench(), dtype=float).reshape(-1)
        except BaseException as error:
            self.error_raised = error
            raise

    def jacobian(self) -> np.ndarray:
        """J (rows x nv) at the robot's current state."""
        raise NotImplementedError(f"{type(self).__name__} must define jacobian()")

    def wrench(self) -> np.ndarray:
        """h (rows,) [N, N m] at the robot's current state."""
        raise NotImplementedError(f"{type(self).__name__} must define wrench()")

    def torque(self) -> np.ndarray:
        """J^T h [N m] at the robot's current state."""
        jacobian, wrench = self.evaluate()
        return jacobian.T @ wrench

    @property
    def fault(self) -> bool:
        return self.fault_reason != _core.FaultReason.none

