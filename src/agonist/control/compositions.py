"""Compositions: tasks turned into one joint-torque vector, one C++ call per control tick.

- :class:`Superposition`: tau = sum_i J_i^T h_i + joint torques (paper 000 eq. 8, paper 002
  eq. 7); no model, no inverse.
- :class:`NullspaceProjection`: tau = tau_1 + N tau_2 with N = I - J^T (J#)^T and a weighting
  W in {I, M(q), B_q, K_q} or W^-1 = 0 (paper 002 eqs. 3, 5, 15, 16).
- :class:`Hierarchy`: more than two levels by successive projection.
- :class:`GravityCompensation`: tau = g(q) of the model, a node like any other.
- :class:`CartesianImpedance`: Franka's Cartesian impedance example controller, a baseline:
  tau = J^T F + (I - J^T (J^T)^#) tau_ns + C(q, dq) dq with the damped pseudo-inverse
  J^# = J^T (J J^T + lambda^2 I)^-1; :func:`critical_damping` gives D = 2 zeta sqrt(K m_eff).

Each is a node of the C++ control tree and may be nested in another. Each is also a controller:
``torque(q, dq, force=None)`` runs the tree below it as a root :class:`Controller` does (the
model updated once, the context passed down, the safe output and the latched fault reason).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Optional, Union

import numpy as np

from agonist import _core
from agonist._core import FaultReason, LinearImpedance, Weighting
from agonist.arm.robot import Robot
from agonist.control.controller import Controller
from agonist.control.tasks import FrameTask, JointTask
from agonist.design import dynamics
from agonist.errors import ConfigError
from agonist.validation import non_negative, positive, vector
from agonist.validation import postures as validated_postures

WEIGHTINGS = ("none", "identity", "mass", "damping", "stiffness")


def _listed(parts, owner: str) -> list:
    """A node or a sequence of nodes, as a non-empty list."""
    parts = [parts] if isinstance(parts, _core.Node) else list(parts)
    if not parts:
        raise ConfigError(f"{owner}: needs at least one task")
    for part in parts:
        if not isinstance(part, _core.Node):
            raise ConfigError(f"{owner}: parts must be tasks or compositions, got {type(part).__name__}")
    robot = parts[0].robot
    if any(part.robot is not robot for part in parts):
        raise ConfigError(f"{owner}: every task must use the same Robot")
    return parts


def _tasks(parts: list, owner: str) -> list:
    """The parts of a projected level: nodes with a Jacobian (checked once, at construction)."""
    for part in parts:
        if not isinstance(part, _core.Task):
            raise ConfigError(f"{owner}: a projected level must be made of tasks, got {type(part).__name__}")
    return parts


class _Composed:
    """What every composition adds in Python: its robot and parts, and the controller calls."""

    robot: Robot
    gravity_compensation: bool
    _parts: list  # the C++ composition's

    def parts(self) -> list:
        """The tasks and compositions this one is made of."""
        return list(self._parts)

    def _controller(self) -> Controller:
        controller = self.__dict__.get("_own_controller")
        if controller is None:
            controller = self._own_controller = Controller(self, _borrowed=True)
        return controller

    def torque(self, q, dq, force: Optional[float] = None) -> np.ndarray:
        """Joint torques [N m] for the measured q [rad] and dq [rad/s]; always finite. ``force``
        is the world's force reading where it has one (force feedback)."""
        return self._controller().torque(q, dq, force)

    def compiled_tick(self) -> Optional[_core.Controller]:
        """The C++ root a compiled loop ticks (see Controller.compiled_tick)."""
        return self._controller().compiled_tick()

    def raise_configuration_fault(self) -> None:
        """See Controller.raise_configuration_fault."""
        self._controller().raise_configuration_fault()

    @property
    def fault_reason(self) -> FaultReason:
        """The latched reason: the one of the composition's own ticks (:meth:`torque`, e.g.
        ``non_finite_input`` after a NaN state) where there is one, else the C++ composition's
        (a part's fault, as a Controller above it sees it); ``none`` while healthy."""
        controller = self.__dict__.get("_own_controller")
        if controller is not None and controller.fault_reason != FaultReason.none:
            return controller.fault_reason
        return super().fault_reason  # type: ignore[misc]

    @property
    def fault(self) -> bool:
        """Latched: a tick fell back to the safe output, or a part has a fault."""
        return self.fault_reason != FaultReason.none

    def reset(self) -> None:
        """Resets every part's state and clears the fault."""
        self._controller().reset()

    @property
    def telemetry_vector(self) -> np.ndarray:
        return self._controller().telemetry_vector

    @property
    def telemetry_layout(self) -> list:
        return self._controller().telemetry_layout

    def telemetry(self) -> dict:
        """Every part's telemetry, keyed ``task.<name>.<field>`` (see Controller.telemetry)."""
        return self._controller().telemetry()


class GravityCompensation(_core.GravityCompensation):
    """tau = g(q) of the robot's model: superimpose it to hold the arm against gravity."""

    def __init__(self, robot: Robot):
        super().__init__(robot.model)
        self.robot = robot

    def parts(self) -> list:
        return []


class Superposition(_Composed, _core.Superposition):
    """tau = sum_i tau_i (+ g(q) with gravity_compensation): paper 000 eq. 8.

    Args:
        tasks: frame tasks, joint tasks or other compositions, all on the same Robot.
        gravity_compensation: add the model's gravity torques (default off: model-free).
    """

    def __init__(self, tasks: Sequence, gravity_compensation: bool = False):
        parts = _listed(tasks, "Superposition")
        super().__init__(parts, bool(gravity_compensation))
        self.robot, self.tasks, self._parts = parts[0].robot, parts, parts


def _joint_impedance(secondary: list, weighting: str) -> LinearImpedance:
    """The joint impedance whose B_q or K_q serves as W (paper 002 Table I)."""
    for part in secondary:
        if isinstance(part, JointTask) and isinstance(part.law, LinearImpedance) and part.rows == part.robot.nv:
            return part.law
    raise ConfigError(f"NullspaceProjection: weighting='{weighting}' needs a secondary JointTask with a "
                      f"LinearImpedance over all joints (its {'B_q' if weighting == 'damping' else 'K_q'} is W)")


def _weighting(weighting, secondary: list, owner: str) -> tuple:
    """(Weighting, matrix or None) from a name or a constant matrix."""
    if not isinstance(weighting, str):
        return Weighting.matrix, np.asarray(weighting, dtype=float)
    if weighting not in WEIGHTINGS:
        raise ConfigError(f"{owner}: weighting must be one of {WEIGHTINGS} or a matrix, got '{weighting}'")
    if weighting == "damping":
        return Weighting.matrix, _joint_impedance(secondary, weighting).damping
    if weighting == "stiffness":
        return Weighting.matrix, _joint_impedance(secondary, weighting).stiffness
    return Weighting.__members__[weighting], None


class NullspaceProjection(_Composed, _core.NullspaceProjection):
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
        primary = _tasks(_listed(primary, owner), owner)
        secondary = _listed(secondary, owner)
        if secondary[0].robot is not primary[0].robot:
            raise ConfigError(f"{owner}: every task must use the same Robot")
        kind, matrix = _weighting(weighting, secondary, owner)
        super().__init__(primary, secondary, kind, matrix, bool(gravity_compensation), singular_threshold, max_damping)
        self.robot, self.primary, self.secondary = primary[0].robot, primary, secondary
        self._parts = primary + secondary


class Hierarchy(_Composed, _core.Hierarchy):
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
        levels = [_listed(level, "Hierarchy") for level in levels]
        upper = [_tasks(level, "Hierarchy") for level in levels[:-1]]
        robot = levels[0][0].robot
        if any(level[0].robot is not robot for level in levels):
            raise ConfigError("Hierarchy: every task must use the same Robot")
        rows = sum(task.rows for level in upper for task in level)
        if rows > robot.nv:
            raise ConfigError(f"Hierarchy: the levels above the last stack {rows} task rows, more than the "
                              f"{robot.nv} joints")
        kind, matrix = _weighting(weighting, levels[-1], "Hierarchy")
        super().__init__(upper, levels[-1], kind, matrix, bool(gravity_compensation), singular_threshold, max_damping)
        self.robot, self.levels = robot, levels
        self._parts = [part for level in levels for part in level]


class CartesianImpedance(_Composed, _core.CartesianImpedance):
    """Franka's Cartesian impedance example controller (libfranka / franka_ros
    ``cartesian_impedance_example_controller``) as a composition, a baseline beside
    :class:`Superposition` and :class:`NullspaceProjection`:

        tau = J^T F + (I - J^T (J^T)^#) tau_ns (+ C(q, dq) dq),   J^# = J^T (J J^T + lambda^2 I)^-1,

    with F the task's wrench (for the example a :class:`~agonist.LinearImpedance`,
    F = K (x_d - x) - D J dq) and tau_ns the posture's torque (K_ns (q_d - q) - 2 sqrt(K_ns) dq).
    The damped projector is symmetric with eigenvalues in (0, 1] (bounded at singular postures);
    it lets ||J N|| <= lambda / 2 of the posture torque reach the task. No gravity term: the arm's
    own compensation carries the arm, as on a Franka. :meth:`franka_example` builds the example.

    Args:
        task: the primary task (a FrameTask), its Jacobian J projected against.
        posture: the nullspace task or composition (e.g. a JointTask over every joint).
        pseudo_inverse_damping: lambda [-] (J's units) of J^#, > 0; the example's 0.2.
        coriolis: add the model's C(q, dq) dq (the example does).
    """

    def __init__(self, task, posture, pseudo_inverse_damping: float = 0.2, coriolis: bool = True):
        owner = "CartesianImpedance"
        primary = _tasks(_listed(task, owner), owner)
        secondary = _listed(posture, owner)
        if len(primary) != 1 or len(secondary) != 1:
            raise ConfigError(f"{owner}: needs one task and one posture node, got {len(primary)} and {len(secondary)}")
        if secondary[0].robot is not primary[0].robot:
            raise ConfigError(f"{owner}: every task must use the same Robot")
        lam = positive(owner, "pseudo_inverse_damping (lambda)", pseudo_inverse_damping)
        super().__init__(primary[0], secondary[0], lam, bool(coriolis))
        self.robot, self.task, self.posture = primary[0].robot, primary[0], secondary[0]
        self._parts = [self.task, self.posture]

    @classmethod
    def franka_example(cls, robot: Robot, frame: str, posture, translation_stiffness: float = 200.0,
                       rotation_stiffness: float = 10.0, damping=None, nullspace_stiffness: float = 10.0,
                       pseudo_inverse_damping: float = 0.2, coriolis: bool = True, orientation="rotation_vector",
                       name: str = "end_effector") -> CartesianImpedance:
        """The example's controller on ``frame``: K = diag(translation_stiffness [N/m] x 3,
        rotation_stiffness [N m/rad] x 3), D = ``damping`` (6 values [N s/m, N m s/rad]; default
        the example's 2 sqrt(K), which assumes a unit mass: see :func:`critical_damping`), and a
        posture task over every joint towards ``posture`` (q_d_ns [rad]) with K_ns =
        ``nullspace_stiffness`` [N m/rad] and 2 sqrt(K_ns). The example's orientation error is
        the quaternion's vector part (about half the rotation vector near the target); this one
        uses the task's ``orientation`` error."""
        owner = "CartesianImpedance.franka_example"
        stiffness = np.array([positive(owner, "translation_stiffness [N/m]", translation_stiffness)] * 3
                             + [positive(owner, "rotation_stiffness [N m/rad]", rotation_stiffness)] * 3)
        gains = 2.0 * np.sqrt(stiffness) if damping is None else np.array(vector(owner, "damping", damping, 6,
                                                                                   "N s/m, N m s/rad"))
        if np.any(gains < 0):
            raise ConfigError(f"{owner}: damping must be >= 0 on every axis, got {gains.tolist()}")
        task = FrameTask(robot, frame, LinearImpedance(stiffness, gains), orientation=orientation, name=name)
        k_ns = positive(owner, "nullspace_stiffness (K_ns) [N m/rad]", nullspace_stiffness)
        joints = JointTask(robot, LinearImpedance(np.full(robot.nv, k_ns), np.full(robot.nv, 2.0 * np.sqrt(k_ns))),
                           target=posture, name="posture")
        return cls(task, joints, pseudo_inverse_damping, coriolis)


def effective_masses(task, postures) -> np.ndarray:
    """m_eff = 1 / diag(J M^-1 J^T) of a task's rows [kg or kg m^2] at each posture (N x nq
    [rad]), N x rows, on the task's robot (its state is restored)."""
    robot = task.robot
    postures = validated_postures("effective_masses", postures, robot.nq)
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    masses = []
    for q in postures:
        robot.update(q)
        jacobian = task.jacobian()
        masses.append(dynamics.effective_masses(jacobian, robot.mass_matrix()))
    robot.update(q_before, dq_before)
    return np.array(masses)


def critical_damping(task, stiffness, postures, ratio: float = 1.0) -> np.ndarray:
    """D = 2 zeta sqrt(K m_eff) per row of ``task`` [N s/m or N m s/rad], m_eff the smallest
    :func:`effective_masses` over ``postures``; ``stiffness`` K per row [N/m or N m/rad] and
    ``ratio`` zeta >= 0. (D = 2 sqrt(K), Franka's example, is the case m_eff = 1.)"""
    owner = "critical_damping"
    gains = np.array(vector(owner, "stiffness", stiffness, task.rows, "N/m or N m/rad"))
    if np.any(gains < 0):
        raise ConfigError(f"{owner}: stiffness must be >= 0 on every row, got {gains.tolist()}")
    zeta = non_negative(owner, "ratio (zeta)", ratio)
    return 2.0 * zeta * np.sqrt(gains * effective_masses(task, postures).min(axis=0))
