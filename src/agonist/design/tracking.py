"""What an arm can track with a design (docs/theory.md, "What an arm can track"): the quasi-static
error each task needs to carry the loads that the model-free law leaves to it, along a planned
path, before anything runs.

The fractal impedance tasks have no dynamics model. With the arm's gravity compensated, they carry
the rest of its inverse dynamics, the inertial load tau_in = M(q) qdd + C(q, qd) qd, and its
joints' viscous friction, the dissipative load tau_f = D qd (D [N m s/rad] as the arm's file
states it, or any the caller adds; Coulomb friction: :class:`JointFriction`). At a
sample of the path, the tasks' errors e_i = J_i dq settle where the superimposed forces balance
the load,

    sum_i J_i^T F_i(J_i dq) = tau,

the minimiser of the convex potential Phi(dq) = sum_i E_i(J_i dq) - tau . dq (each axis's force
F is monotone, so its potential E is convex). It exists while tau lies inside what the saturated
profiles can exert together, and Newton's method on the tangent stiffness sum_i J_i^T F_i'(e) J_i,
with a backtracking line search on Phi, finds it. Where it does not exist, some error grows past
its band: if it is the end-effector's translation's, the tasks cannot carry that load at any error;
if it is another axis's (a soft rotation), that axis slips at its F_max while the end-effector
holds.

Two loads are told apart. The inertial one changes sign along a periodic path, and an arm swings
through a sample where it cannot be carried and comes back; the dissipative one is there whenever
the arm moves, and a path on which it cannot be carried is one the arm cannot follow. The error is
quasi-static: the arm's own dynamic response to the load is left out, so on a heavy arm with a low
natural frequency the measured error is larger (docs/theory.md gives the measured ratios).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

import mujoco
import numpy as np

from agonist._core import Sigmoid
from agonist.arm.robot import Robot
from agonist.errors import ConfigError

#: Newton iterations per sample (a converging sample takes a few).
NEWTON_ITERATIONS = 60
#: The force balance is met when the residual torque is below this share of the load (plus 1e-9 N m).
BALANCE_TOLERANCE = 1e-6
#: The finite-difference step of a profile's slope, as a share of its linear limit x_0.
SLOPE_STEP = 1e-4


@dataclass(frozen=True)
class TaskAxes:
    """Three axes of one task that carry a load: a frame's translations (rows 0:3 of its
    world-aligned Jacobian, errors in m) or rotations (rows 3:6, rad), all with one profile."""

    name: str
    frame: str
    rows: slice
    profile: Sigmoid


@dataclass(frozen=True)
class JointFriction:
    """A joint's friction as the plant applies it: viscous ``damping`` [N m s/rad] and Coulomb
    ``coulomb`` [N m], one value per joint of the robot, in its order.

    The balance takes the viscous part as the load: MuJoCo's Coulomb friction (``frictionloss``)
    is a soft constraint that gives no more than the force the motion needs up to F_c, and taking
    the full F_c sign(qd) as a load predicts that the Unitree Z1 (F_c = 1-2 N m) cannot follow the
    figure-of-8, which it tracks at about 1 mm (docs/theory.md, "What an arm can track")."""

    damping: np.ndarray
    coulomb: np.ndarray

    def torque(self, dq: np.ndarray) -> np.ndarray:
        """The dissipative load D dq [N m] of joint velocities ``dq`` [rad/s]."""
        return self.damping * dq

    @property
    def any(self) -> bool:
        return bool(np.any(self.damping > 0))


def joint_friction(path: Union[str, Path], joint_names: Sequence[str], added: Sequence[float] = (0.0, 0.0)
                   ) -> JointFriction:
    """The friction of every joint in ``joint_names`` as MuJoCo reads the arm's file ``path`` (a
    URDF's ``<dynamics damping friction>``, an MJCF's ``damping`` and ``frictionloss``, defaults
    resolved), plus ``added`` = (viscous [N m s/rad], Coulomb [N m]) on every joint (the plant's
    ``friction``). A joint the file does not name gets ``added`` alone."""
    try:
        model = mujoco.MjSpec.from_file(str(path)).compile()
    except ValueError as error:
        raise ConfigError(f"joint_friction: cannot compile '{path}': {error}") from error
    damping, coulomb = np.full(len(joint_names), float(added[0])), np.full(len(joint_names), float(added[1]))
    for index, name in enumerate(joint_names):
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if joint >= 0:
            dof = model.jnt_dofadr[joint]
            damping[index] += model.dof_damping[dof]
            coulomb[index] += model.dof_frictionloss[dof]
    return JointFriction(damping, coulomb)


@dataclass(frozen=True)
class TrackingPrediction:
    """The quasi-static errors along a path (see the module's docstring), for its first task.

    rmse_m: that task's RMSE per axis [m or rad] over the samples where it stays within its band;
    max_error_m: its largest error there; samples: the samples of the path; unreached: those where
    the whole load moves it beyond its band; unreached_dissipative: those where the friction alone
    does; slipping: those where it holds but another axis cannot balance its share (it slips at its
    F_max, e.g. a rotation); friction_joint, friction_nm: the joint with the largest viscous
    friction torque along the path and that torque [N m]."""

    rmse_m: tuple
    max_error_m: float
    samples: int
    unreached: int
    unreached_dissipative: int
    slipping: int
    friction_joint: str
    friction_nm: float

    @property
    def can_follow(self) -> bool:
        """False where the joints' viscous friction alone moves the first task beyond its band somewhere
        on the path (the inertial load may: it turns back within a period)."""
        return self.unreached_dissipative == 0

    def reason(self) -> Optional[str]:
        """Why the arm cannot follow the path (None if it can)."""
        if self.can_follow:
            return None
        return (f"the joints' viscous friction (up to {self.friction_nm:.3g} N m, at joint "
                f"'{self.friction_joint}') needs more than the designed end-effector's band can give on "
                f"{self.unreached_dissipative} of {self.samples} samples of the path, so no error there balances "
                f"it; a drive that compensates its own friction, or a slower path, removes this load")

    def note(self) -> str:
        """One line for a design's notes."""
        if self.unreached == self.samples:
            return "predicted tracking (quasi-static): on no sample of the path do the tasks carry the load"
        rmse = " / ".join(f"{1e3 * value:.3g}" for value in self.rmse_m)
        line = (f"predicted tracking (quasi-static, docs/theory.md \"What an arm can track\"): RMSE {rmse} mm, "
                f"max {1e3 * self.max_error_m:.3g} mm")
        if self.unreached:
            line += f"; on {self.unreached} of {self.samples} samples the load moves it beyond its band"
        if self.slipping:
            line += f"; on {self.slipping} another axis slips at its F_max"
        return line

    def as_dict(self) -> dict:
        return {"rmse_mm": [round(1e3 * value, 4) for value in self.rmse_m],
                "max_error_mm": round(1e3 * self.max_error_m, 4), "samples": self.samples,
                "unreached": self.unreached, "unreached_dissipative": self.unreached_dissipative,
                "slipping": self.slipping, "friction_joint": self.friction_joint,
                "friction_nm": round(self.friction_nm, 4)}


def _slope(profile: Sigmoid, errors: np.ndarray) -> np.ndarray:
    step = SLOPE_STEP * profile.linear_limit
    return np.array([(profile.force(e + step) - profile.force(e - step)) / (2 * step) for e in errors])


def balance(jacobians: list, axes: Sequence[TaskAxes], load: np.ndarray) -> tuple:
    """The tasks' errors (one array per entry of ``axes``) where sum_i J_i^T F_i(J_i dq) = ``load``
    [N m], from dq = 0, and whether the balance was met. The first entry's errors must stay within
    its band; the others may leave theirs (the axis slips at its F_max while the first still holds):
    (errors, True) where the load is balanced, (errors, False) where it is not but the first entry
    stays within its band (another axis slips), (None, False) where the first entry leaves it."""
    dq = np.zeros(load.shape[0])
    tolerance = BALANCE_TOLERANCE * float(np.linalg.norm(load)) + 1e-9

    def state(dq: np.ndarray):
        errors = [jacobian @ dq for jacobian in jacobians]
        torque = sum(jacobian.T @ np.array([task.profile.force(e) for e in error])
                     for jacobian, task, error in zip(jacobians, axes, errors))
        potential = sum(sum(task.profile.energy(e) for e in error) for task, error in zip(axes, errors))
        return errors, load - torque, potential - load @ dq

    errors, residual, potential = state(dq)
    for _ in range(NEWTON_ITERATIONS):
        if np.linalg.norm(residual) <= tolerance:
            break
        stiffness = sum(jacobian.T @ (_slope(task.profile, error)[:, None] * jacobian)
                        for jacobian, task, error in zip(jacobians, axes, errors))
        step = np.linalg.lstsq(stiffness, residual, rcond=None)[0]
        length = 1.0
        while length > 1e-6 and (trial := state(dq + length * step))[2] > potential:
            length /= 2
        if length <= 1e-6:
            break
        dq = dq + length * step
        errors, residual, potential = trial
    if np.any(np.abs(errors[0]) > axes[0].profile.saturation):
        return None, False
    return errors, bool(np.linalg.norm(residual) <= tolerance)


def predict_tracking(robot: Robot, axes: Sequence[TaskAxes], q: np.ndarray, dq: np.ndarray, period: float,
                     friction: JointFriction, stride: int = 1) -> TrackingPrediction:
    """The quasi-static tracking of ``axes`` (its first entry is the one whose RMSE is reported)
    along the joint path ``q``, ``dq`` [rad, rad/s] sampled every ``period`` [s] (qdd by finite
    differences), every ``stride``-th sample, with the arm's gravity compensated and ``friction``
    in its joints. The robot's state is left at the last sample."""
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    if q.ndim != 2 or q.shape != dq.shape or q.shape[0] < 3:
        raise ConfigError(f"predict_tracking: q and dq must be (N >= 3, nv) and alike, got {q.shape} and {dq.shape}")
    if not axes:
        raise ConfigError("predict_tracking: axes must name at least one task")
    ddq = np.gradient(dq, period, axis=0)
    errors, unreached, unreached_dissipative, slipping = [], 0, 0, 0
    largest, joint = 0.0, robot.joint_names[0]
    for k in range(0, q.shape[0], stride):
        robot.update(q[k], dq[k])
        jacobians = [robot.frame_jacobian(task.frame)[task.rows] for task in axes]
        dissipative = friction.torque(dq[k])
        inertial = robot.mass_matrix() @ ddq[k] + robot.nonlinear_effects() - robot.gravity()
        if friction.any:
            strongest = int(np.argmax(np.abs(dissipative)))
            if abs(dissipative[strongest]) > largest:
                largest, joint = float(abs(dissipative[strongest])), robot.joint_names[strongest]
            if balance(jacobians, axes, dissipative)[0] is None:
                unreached_dissipative += 1
        found, balanced = balance(jacobians, axes, inertial + dissipative)
        if found is None:
            unreached += 1
        else:
            errors.append(found[0])
            slipping += not balanced
    samples = len(range(0, q.shape[0], stride))
    table = np.array(errors) if errors else np.full((1, 3), np.nan)
    return TrackingPrediction(tuple(np.sqrt(np.mean(table ** 2, axis=0)).tolist()), float(np.max(np.abs(table))),
                              samples, unreached, unreached_dissipative, slipping, joint, largest)
