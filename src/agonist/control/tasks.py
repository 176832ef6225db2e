"""Tasks: a core control law bound to a frame of the robot model, or to its joints.

A task reads the state from its :class:`~agonist.robot.Robot` (updated once per tick by the
composition that owns it) and returns its joint torque J^T h. The law is a
:class:`~agonist.FractalImpedance` (paper 000, 001) or a :class:`~agonist.LinearImpedance`
(paper 002) with one axis per controlled coordinate.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import pinocchio as pin

from agonist._core import ConfigError, FractalImpedance, LinearImpedance, orientation_error
from agonist.robot import Robot, as_vector

#: The task-space coordinates a frame task can control, world-aligned: positions, then rotations.
FRAME_AXES = ("x", "y", "z", "rx", "ry", "rz")


def _law_size(law, owner: str) -> int:
    if not isinstance(law, (FractalImpedance, LinearImpedance)):
        raise ConfigError(f"{owner}: law must be a FractalImpedance or a LinearImpedance, got {type(law).__name__}")
    return len(law)


def _apply_law(law, error: np.ndarray, error_rate: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """h from either law: the FIC uses the error rate for its phase and the measured velocity
    for its damping; the linear impedance damps the measured velocity (paper 002)."""
    if isinstance(law, FractalImpedance):
        return law.update(error, error_rate, velocity)
    return law.update(error, velocity)


class _Task:
    """What every task shares: its law's fault, reset, storage and telemetry."""

    law = None
    name = "task"
    _telemetry: dict = {}
    _energy = None

    @property
    def fault(self) -> bool:
        """The law's latched fault (a non-finite error or velocity reached it)."""
        return self.law.fault

    def reset(self) -> None:
        """Forgets the law's state (FIC phases and peaks) and clears its fault."""
        self.law.reset()
        self._energy = None

    @property
    def stored_energy(self) -> float:
        """The law's storage function at the last tick [J] (docs/theory.md, "Energy")."""
        if self._energy is None:
            energy = self.law.stored_energy  # per axis (FIC) or a float (linear impedance)
            self._energy = float(energy.sum()) if isinstance(energy, np.ndarray) else float(energy)
        return self._energy

    #: The kind of each controlled coordinate, "translation" or "rotation" (set by subclasses).
    axis_kinds: tuple = ()

    def telemetry(self) -> dict:
        """What the last tick saw: target, measured coordinates, error [m, rad], the storage [J]
        and the reference power h . v_d [W] (a moving target does work on the storage at that
        rate, dS/dt = h . v_d - h . v); for an FIC also, per axis, the phase (True = diverging),
        x_max [m, rad], K_c [N/m, N m/rad] and the force h [N, N m]."""
        values = dict(self._telemetry)
        if isinstance(self.law, FractalImpedance):
            values["diverging"] = self.law.diverging
            values["peak_error"] = self.law.peak_error
            values["convergence_stiffness"] = self.law.convergence_stiffness
            values["force"] = self.law.force
        values["energy"] = self.stored_energy
        return values


class FrameTask(_Task):
    """Drives a frame of the robot, or a point fixed on it, towards a target pose.

    Args:
        robot: the controller's model.
        frame: the frame's name (e.g. ``"flange"``, ``"link4"``).
        law: a FractalImpedance or LinearImpedance with one axis per controlled coordinate.
        axes: the controlled coordinates, a subset of ``FRAME_AXES`` in that order (world-aligned
            x, y, z [m] and rx, ry, rz [rad]); default all six for a 6-axis law, x, y, z for 3.
        offset: a point [m] fixed on the frame, in the frame's own axes (default its origin).
        orientation: ``"rotation_vector"`` (log(R_d R^T), world frame) or ``"euler_xyz"``
            (differences of roll-pitch-yaw, paper 000 Table 1).
        name: the task's name in traces (default the frame's).
    """

    def __init__(self, robot: Robot, frame: str, law, axes: Optional[Sequence[str]] = None,
                 offset=None, orientation: str = "rotation_vector", name: Optional[str] = None):
        owner = f"FrameTask '{frame}'"
        self.robot, self.frame, self.law = robot, frame, law
        self.name = name or frame
        self._frame_id = robot.frame_id(frame)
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
        if orientation not in ("rotation_vector", "euler_xyz"):
            raise ConfigError(f"{owner}: orientation must be 'rotation_vector' or 'euler_xyz', got '{orientation}'")
        self.axes = axes
        self.axis_kinds = tuple("rotation" if axis.startswith("r") else "translation" for axis in axes)
        self.orientation = orientation
        self.offset = None if offset is None else as_vector(offset, 3, owner, "offset")
        self._rows = np.array([FRAME_AXES.index(axis) for axis in axes])
        self._needs_rotation = any(axis.startswith("r") for axis in axes)
        self._owner = owner
        self.target_position: Optional[np.ndarray] = None
        self.target_rotation: Optional[np.ndarray] = None
        self.target_velocity = np.zeros(6)

    @property
    def rows(self) -> int:
        """The number of controlled coordinates."""
        return len(self.axes)

    def set_target(self, position=None, rotation=None, velocity=None, angular_velocity=None) -> None:
        """Sets the target: position [m] (3,), rotation (3 x 3) or a ``pinocchio.SE3`` as
        ``position``, and optionally the target's linear [m/s] and angular [rad/s] velocity
        (world frame; default zero). Parts left as None keep their previous value."""
        if isinstance(position, pin.SE3):
            position, rotation = position.translation, position.rotation
        if position is not None:
            self.target_position = as_vector(position, 3, self._owner, "position").copy()
        if rotation is not None:
            rotation = np.asarray(rotation, dtype=float)
            if rotation.shape != (3, 3):
                raise ConfigError(f"{self._owner}: rotation must be 3 x 3, got shape {rotation.shape}")
            self.target_rotation = rotation.copy()
        if velocity is not None:
            self.target_velocity[:3] = as_vector(velocity, 3, self._owner, "velocity")
        if angular_velocity is not None:
            self.target_velocity[3:] = as_vector(angular_velocity, 3, self._owner, "angular_velocity")

    def coordinate(self, axis: int) -> float:
        """The measured value of controlled translation ``axis`` (an index into ``axes``) [m]."""
        row = self._translation_row(axis)
        return float(self.robot.frame_position(self._frame_id, self.offset)[row])

    def set_axis_target(self, axis: int, value: float, velocity: float = 0.0) -> None:
        """Moves the target of one controlled translation axis [m] with its velocity [m/s]."""
        row = self._translation_row(axis)
        self._check_target()
        self.target_position[row] = value
        self.target_velocity[row] = velocity

    def _translation_row(self, axis: int) -> int:
        if not 0 <= axis < len(self.axes) or self.axes[axis].startswith("r"):
            raise ConfigError(f"{self._owner}: axis {axis} must index a translation in {self.axes}")
        return int(self._rows[axis])

    def _check_target(self) -> None:
        if self.target_position is None and any(not axis.startswith("r") for axis in self.axes):
            raise ConfigError(f"{self._owner}: no target position; call set_target(position=...) first")
        if self._needs_rotation and self.target_rotation is None:
            raise ConfigError(f"{self._owner}: no target rotation; call set_target(rotation=...) first")

    def jacobian(self) -> np.ndarray:
        """The controlled rows of the frame's world-aligned Jacobian (rows x nv)."""
        return self.robot.frame_jacobian(self._frame_id, self.offset)[self._rows]

    def error(self) -> np.ndarray:
        """e = x_d - x for the controlled coordinates [m, rad] at the robot's current state."""
        self._check_target()
        placement = self.robot.frame_placement(self._frame_id)
        full = np.zeros(6)
        position = placement.translation
        if self.offset is not None:
            position = position + placement.rotation @ self.offset
        if self.target_position is not None:
            full[:3] = self.target_position - position
        if self._needs_rotation:
            full[3:] = orientation_error(self.target_rotation, placement.rotation, self.orientation)
        error = full[self._rows]
        self._telemetry = {"position": position.copy(), "error": error}
        if self.target_position is not None:
            self._telemetry["target_position"] = self.target_position
        return error

    def torque(self) -> np.ndarray:
        """J^T h [N m] for the robot's current state (call after robot.update)."""
        error = self.error()
        jacobian = self.robot.frame_jacobian(self._frame_id, self.offset)[self._rows]
        velocity = jacobian @ self.robot.dq
        target_velocity = self.target_velocity[self._rows]
        wrench = _apply_law(self.law, error, target_velocity - velocity, velocity)
        self._telemetry["reference_power"] = float(wrench @ target_velocity)
        self._energy = None
        return jacobian.T @ wrench

    def __repr__(self) -> str:
        return f"FrameTask('{self.frame}', axes={self.axes}, law={self.law!r})"


class JointTask(_Task):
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
        self.robot, self.law, self.name = robot, law, name
        size = _law_size(law, owner)
        if joints is None:
            joints = list(range(robot.nv))
        indices = []
        for joint in joints:
            if isinstance(joint, str):
                if joint not in robot.joint_names:
                    raise ConfigError(f"{owner}: unknown joint '{joint}'; joints: {', '.join(robot.joint_names)}")
                joint = robot.joint_names.index(joint)
            if not 0 <= int(joint) < robot.nv:
                raise ConfigError(f"{owner}: joint index {joint} out of range [0, {robot.nv})")
            indices.append(int(joint))
        if len(indices) != size:
            raise ConfigError(f"{owner}: the law has {size} axes but {len(indices)} joints are named")
        self.joints = np.array(indices)
        self.axis_kinds = ("rotation",) * size  # revolute joints: rad, N m
        self._owner = owner
        self._selection = np.eye(robot.nv)[self.joints]
        self.target: Optional[np.ndarray] = None
        self.target_velocity = np.zeros(size)
        if target is not None:
            self.set_target(target)

    @property
    def rows(self) -> int:
        return len(self.joints)

    def set_target(self, position=None, velocity=None) -> None:
        """Sets q_0 [rad] and optionally the target joint velocity [rad/s] (default zero)."""
        if position is not None:
            self.target = as_vector(position, self.rows, self._owner, "target").copy()
        if velocity is not None:
            self.target_velocity = as_vector(velocity, self.rows, self._owner, "velocity").copy()

    def coordinate(self, axis: int) -> float:
        """The measured position of controlled joint ``axis`` (an index into ``joints``) [rad]."""
        return float(self.robot.q[self.joints[self._axis(axis)]])

    def set_axis_target(self, axis: int, value: float, velocity: float = 0.0) -> None:
        """Moves the target of one controlled joint [rad] with its velocity [rad/s]."""
        if self.target is None:
            raise ConfigError(f"{self._owner}: no target; pass target=... or call set_target(...) first")
        self.target[self._axis(axis)] = value
        self.target_velocity[self._axis(axis)] = velocity

    def _axis(self, axis: int) -> int:
        if not 0 <= axis < self.rows:
            raise ConfigError(f"{self._owner}: axis {axis} out of range [0, {self.rows})")
        return axis

    def jacobian(self) -> np.ndarray:
        """The selection matrix of the controlled joints (rows x nv)."""
        return self._selection

    def torque(self) -> np.ndarray:
        if self.target is None:
            raise ConfigError(f"{self._owner}: no target; pass target=... or call set_target(...) first")
        q, dq = self.robot.q[self.joints], self.robot.dq[self.joints]
        error = self.target - q
        self._telemetry = {"error": error, "target": self.target}
        tau = np.zeros(self.robot.nv)
        tau[self.joints] = wrench = _apply_law(self.law, error, self.target_velocity - dq, dq)
        self._telemetry["reference_power"] = float(wrench @ self.target_velocity)
        self._energy = None
        return tau

    def __repr__(self) -> str:
        return f"JointTask(joints={self.joints.tolist()}, law={self.law!r})"
