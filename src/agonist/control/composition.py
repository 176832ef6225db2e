"""Compositions: tasks turned into one joint-torque vector, one call per control tick.

- :class:`Superposition`: tau = sum_i J_i^T h_i + joint torques (paper 000 eq. 8, paper 002
  eq. 7); no model, no inverse.
- :class:`NullspaceProjection`: tau = tau_1 + N tau_2 with N = I - J^T (J#)^T and a weighting
  W in {I, M(q), B_q, K_q} or W^-1 = 0 (paper 002 eqs. 3, 5, 15, 16).
- :class:`Hierarchy`: more than two levels by successive projection.

Every composition is a controller: ``torque(q, dq)`` updates the robot model once, asks each
task for its torque, composes, and optionally adds the model's gravity torques. A non-finite
input or result returns a safe torque (the gravity torque of the last good configuration when
gravity compensation is on, zero otherwise) and latches ``fault``. A composition can also be
the secondary part of a NullspaceProjection.
"""

from __future__ import annotations

import math
from typing import Sequence, Union

import numpy as np

from agonist._core import ConfigError, LinearImpedance, NullspaceProjector, SuccessiveProjector
from agonist.control.tasks import FrameTask, JointTask
from agonist.robot import Robot, as_vector

WEIGHTINGS = ("none", "identity", "mass", "damping", "stiffness")


class Controller:
    """The per-tick wrapper shared by every composition (see the module docstring)."""

    name = "composition"

    def __init__(self, robot: Robot, gravity_compensation: bool = False):
        self.robot = robot
        self.force_reading = None
        self.gravity_compensation = bool(gravity_compensation)
        self._fault = False
        self._safe_torque = np.zeros(robot.nv)

    def torque(self, q, dq, force=None) -> np.ndarray:
        """Joint torques [N m] for the measured q [rad] and dq [rad/s]; always finite.

        ``force`` is the world's force reading where it has one; it is kept as
        ``force_reading`` for the parts that use it (force feedback, paper 001 Alg. 2)."""
        self.force_reading = force
        owner = f"{type(self).__name__}.torque"
        q = as_vector(q, self.robot.nq, owner, "q")
        dq = as_vector(dq, self.robot.nv, owner, "dq")
        if not math.isfinite(q.sum() + dq.sum()):  # any NaN or Inf makes the sum non-finite
            self._fault = True
            return self._safe_torque.copy()
        self.robot.update(q, dq)
        tau = self.compose()
        if self.gravity_compensation:
            gravity = self.robot.gravity()
            tau = tau + gravity
            self._safe_torque = gravity.copy()
        if not math.isfinite(tau.sum()):
            self._fault = True
            return self._safe_torque.copy()
        return tau

    def compose(self) -> np.ndarray:
        """The composed task torque at the robot's current state (without gravity)."""
        raise NotImplementedError

    def parts(self) -> list:
        """The tasks and compositions this one is made of."""
        raise NotImplementedError

    @property
    def fault(self) -> bool:
        """Latched: a non-finite input or output, or a fault of any part."""
        return self._fault or any(part.fault for part in self.parts())

    def reset(self) -> None:
        """Resets every part's state and clears the fault."""
        self._fault = False
        for part in self.parts():
            part.reset()

    @property
    def stored_energy(self) -> float:
        """The sum of the parts' storage functions at the last tick [J] (docs/theory.md, "Energy")."""
        return sum(part.stored_energy for part in self.parts())

    def telemetry(self) -> dict:
        """Every part's telemetry, keyed ``task.<name>.<field>`` (a repeated name gets ``#2``...)."""
        values = {}
        for part, prefix in self._telemetry_prefixes():
            for key, value in part.telemetry().items():
                values[key if key.startswith("task.") else prefix + key] = value
        return values

    def _telemetry_prefixes(self) -> list:
        if getattr(self, "_prefixes", None) is None:
            self._prefixes, seen = [], {}
            for part in self.parts():
                seen[part.name] = seen.get(part.name, 0) + 1
                name = part.name if seen[part.name] == 1 else f"{part.name}#{seen[part.name]}"
                self._prefixes.append((part, f"task.{name}."))
        return self._prefixes


def _listed(parts, owner: str) -> list:
    """A task, a composition or a sequence of them, as a non-empty list."""
    parts = [parts] if isinstance(parts, (FrameTask, JointTask, Controller)) else list(parts)
    if not parts:
        raise ConfigError(f"{owner}: needs at least one task")
    return parts


def _as_parts(parts, robot: Robot, owner: str) -> list:
    parts = _listed(parts, owner)
    for part in parts:
        if not isinstance(part, (FrameTask, JointTask, Controller)):
            raise ConfigError(f"{owner}: parts must be tasks or compositions, got {type(part).__name__}")
        if part.robot is not robot:
            raise ConfigError(f"{owner}: every task must use the same Robot")
    return parts


def _task_rows(parts: list, owner: str) -> int:
    """The rows a projected level stacks; its parts must be tasks (checked once, at construction)."""
    for part in parts:
        if not isinstance(part, (FrameTask, JointTask)):
            raise ConfigError(f"{owner}: a projected level must be made of tasks, got {type(part).__name__}")
    return sum(part.rows for part in parts)


def _stacked_jacobian(tasks: list) -> np.ndarray:
    return np.vstack([task.jacobian() for task in tasks])


def _part_torque(part) -> np.ndarray:
    return part.compose() if isinstance(part, Controller) else part.torque()


class Superposition(Controller):
    """tau = sum_i J_i^T h_i (+ g(q) with gravity_compensation): paper 000 eq. 8.

    Args:
        tasks: frame tasks, joint tasks or other compositions, all on the same Robot.
        gravity_compensation: add the model's gravity torques (default off: model-free).
    """

    def __init__(self, tasks: Sequence, gravity_compensation: bool = False):
        tasks = _listed(tasks, "Superposition")
        super().__init__(tasks[0].robot, gravity_compensation)
        self.tasks = _as_parts(tasks, self.robot, "Superposition")

    def compose(self) -> np.ndarray:
        tau = np.zeros(self.robot.nv)
        for task in self.tasks:
            tau += _part_torque(task)
        return tau

    def parts(self) -> list:
        return self.tasks


def _joint_impedance(secondary: list, weighting: str) -> LinearImpedance:
    """The joint impedance whose B_q or K_q serves as W (paper 002 Table I)."""
    for part in secondary:
        if isinstance(part, JointTask) and isinstance(part.law, LinearImpedance) and part.rows == part.robot.nv:
            return part.law
    raise ConfigError(f"NullspaceProjection: weighting='{weighting}' needs a secondary JointTask with a "
                      f"LinearImpedance over all joints (its {'B_q' if weighting == 'damping' else 'K_q'} is W)")


def _configure(projector, weighting, secondary: list, owner: str) -> bool:
    """Sets a projector's weighting; returns True when W is the mass matrix (per tick)."""
    if isinstance(weighting, str):
        if weighting not in WEIGHTINGS:
            raise ConfigError(f"{owner}: weighting must be one of {WEIGHTINGS} or a matrix, got '{weighting}'")
        if weighting == "none":
            projector.set_no_weighting()
        elif weighting == "damping":
            projector.set_weighting(_joint_impedance(secondary, weighting).damping)
        elif weighting == "stiffness":
            projector.set_weighting(_joint_impedance(secondary, weighting).stiffness)
        return weighting == "mass"
    projector.set_weighting(np.asarray(weighting, dtype=float))
    return False


class _Projected(Controller):
    """What nullspace projection and hierarchies share: a core projector whose weighting may be
    the per-tick mass matrix, and whose fault is the composition's too."""

    def _configure(self, projector, weighting, secondary: list, owner: str) -> None:
        self.projector = projector
        self.weighting = weighting
        self._per_tick_mass = _configure(projector, weighting, secondary, owner)

    def _update_projector(self, jacobian: np.ndarray) -> None:
        if self._per_tick_mass:
            self.projector.update(jacobian, self.robot.mass_matrix())
        else:
            self.projector.update(jacobian)

    @property
    def fault(self) -> bool:
        return super().fault or self.projector.fault

    def reset(self) -> None:
        super().reset()
        self.projector.clear_fault()


class NullspaceProjection(_Projected):
    """tau = tau_1 + N tau_2, N = I - J^T (J#)^T, J# = W^-1 J^T (J W^-1 J^T)^-1 (paper 002).

    Args:
        primary: a task, or a list of tasks whose Jacobians are stacked (J) and torques summed.
        secondary: a task, a list of tasks (superimposed) or a composition, projected into the
            primary's nullspace.
        weighting: ``"identity"`` (W = I), ``"mass"`` (W = M(q) from the model, per tick),
            ``"damping"`` / ``"stiffness"`` (W = B_q / K_q of the secondary joint impedance),
            ``"none"`` (W^-1 = 0: a superposition), or a constant symmetric positive definite
            matrix.
        gravity_compensation: add the model's gravity torques outside the projection.
        singular_threshold, max_damping: the damped inverse near singular J W^-1 J^T
            (relative to its largest eigenvalue; see ``agonist.NullspaceProjector``).
    """

    def __init__(self, primary, secondary, weighting: Union[str, np.ndarray] = "identity",
                 gravity_compensation: bool = False, singular_threshold: float = 1e-6, max_damping: float = 1e-6):
        owner = "NullspaceProjection"
        primary_parts = _listed(primary, owner)
        super().__init__(primary_parts[0].robot, gravity_compensation)
        self.primary = _as_parts(primary_parts, self.robot, owner)
        self.secondary = _as_parts(secondary, self.robot, owner)
        rows = _task_rows(self.primary, owner)
        self._configure(NullspaceProjector(rows, self.robot.nv, singular_threshold, max_damping), weighting,
                        self.secondary, owner)

    def compose(self) -> np.ndarray:
        self._update_projector(_stacked_jacobian(self.primary))
        primary = sum(_part_torque(part) for part in self.primary)
        secondary = sum(_part_torque(part) for part in self.secondary)
        return self.projector.project(primary, secondary)

    @property
    def nullspace(self) -> np.ndarray:
        """N of the last tick."""
        return self.projector.nullspace

    @property
    def conditioning(self) -> float:
        """sigma_max / sigma_min of J W^-1 J^T at the last tick."""
        return self.projector.conditioning

    def parts(self) -> list:
        return self.primary + self.secondary


class Hierarchy(_Projected):
    """Successive projection over levels: tau = tau_1 + N_1 tau_2 + N_12 tau_3 + ..., each level
    projected into the nullspace of all higher ones together (N_1..k of [J_1; ...; J_k]).

    Args:
        levels: the first level is the most important; each is a task or a list of tasks. The
            last level needs no Jacobian and may be any task or composition.
        weighting: as for NullspaceProjection (``"damping"`` / ``"stiffness"`` take B_q / K_q
            of a JointTask with a LinearImpedance in the last level).
    """

    def __init__(self, levels: Sequence, weighting: Union[str, np.ndarray] = "identity",
                 gravity_compensation: bool = False, singular_threshold: float = 1e-6, max_damping: float = 1e-6):
        levels = list(levels)
        if len(levels) < 2:
            raise ConfigError(f"Hierarchy: needs at least 2 levels, got {len(levels)}")
        super().__init__(_listed(levels[0], "Hierarchy")[0].robot, gravity_compensation)
        self.levels = [_as_parts(level, self.robot, "Hierarchy") for level in levels]
        level_rows = [_task_rows(level, "Hierarchy") for level in self.levels[:-1]]
        self._projected = [task for level in self.levels[:-1] for task in level]
        if sum(level_rows) > self.robot.nv:
            raise ConfigError(f"Hierarchy: the levels above the last stack {sum(level_rows)} task rows, more than "
                              f"the {self.robot.nv} joints")
        self._configure(SuccessiveProjector(level_rows, self.robot.nv, singular_threshold, max_damping), weighting,
                        self.levels[-1], "Hierarchy")

    def compose(self) -> np.ndarray:
        self._update_projector(_stacked_jacobian(self._projected))
        torques = np.column_stack([sum(_part_torque(part) for part in level) for level in self.levels])
        return self.projector.torque(torques)

    def parts(self) -> list:
        return [part for level in self.levels for part in level]
