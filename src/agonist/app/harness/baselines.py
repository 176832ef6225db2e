"""The linear baselines the fault suite runs beside the FIC, behind the same output stage and on
the same plan (docs/results/faults.md):

- ``franka``: Franka's Cartesian impedance example controller (libfranka / franka_ros), with the
  mass-aware damping D = 2 zeta sqrt(K m_eff) (m_eff the smallest along the plan; the example's
  own D = 2 sqrt(K) assumes a unit mass) and its nullspace posture following the planned q_ref(t);
- ``joint_impedance``: a joint-space linear impedance tau = K (q_ref - q) + D (dq_ref - dq) on the
  planned q_ref(t), D = 2 zeta sqrt(K M_jj) with M_jj the smallest diagonal of the model's mass
  matrix along the plan.

No gravity term in either: the hardware plant's arm compensates its own gravity, as a Franka does.
"""

from __future__ import annotations

import numpy as np

from agonist._core import LinearImpedance
from agonist.app.harness import arm_on_path
from agonist.arm.robot import Robot
from agonist.control import CartesianImpedance, JointTask, critical_damping
from agonist.errors import ConfigError
from agonist.sim import TargetSchedule

COMPOSITIONS = ("fic", "franka", "joint_impedance")


def franka(robot: Robot, plan_: arm_on_path.Plan, frame: str, translation_stiffness: float, rotation_stiffness: float,
           damping_ratio: float, nullspace_stiffness: float, pseudo_inverse_damping: float,
           orientation: str = "rotation_vector") -> CartesianImpedance:
    """Franka's example on ``frame`` at K = diag(translation [N/m] x 3, rotation [N m/rad] x 3)
    with D = 2 zeta sqrt(K m_eff) (see the module); the posture starts at the plan's first q."""
    options = dict(nullspace_stiffness=nullspace_stiffness, coriolis=True,
                   pseudo_inverse_damping=pseudo_inverse_damping, orientation=orientation)
    posture = plan_.track.q[0]
    probe = CartesianImpedance.franka_example(robot, frame, posture, translation_stiffness, rotation_stiffness,
                                              **options)
    stiffness = np.array([translation_stiffness] * 3 + [rotation_stiffness] * 3)
    damping = critical_damping(probe.task, stiffness, plan_.track.q[::arm_on_path.LAW_POSTURE_STRIDE], damping_ratio)
    return CartesianImpedance.franka_example(robot, frame, posture, translation_stiffness, rotation_stiffness,
                                             damping, **options)


def joint_impedance(robot: Robot, plan_: arm_on_path.Plan, stiffness, damping_ratio: float) -> JointTask:
    """The joint impedance on every joint (see the module): K [N m/rad] one per joint or one for all."""
    gains = np.broadcast_to(np.asarray(stiffness, float), (robot.nv,)).copy()
    if np.any(gains <= 0) or not np.all(np.isfinite(gains)):
        raise ConfigError(f"joint_impedance: stiffness must be finite and > 0 [N m/rad], got {gains.tolist()}")
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    inertia = np.full(robot.nv, np.inf)
    for q in plan_.track.q[::arm_on_path.LAW_POSTURE_STRIDE]:
        robot.update(q)
        inertia = np.minimum(inertia, np.diag(robot.mass_matrix()))
    robot.update(q_before, dq_before)
    damping = 2.0 * damping_ratio * np.sqrt(gains * inertia)
    return JointTask(robot, LinearImpedance(gains, damping), target=plan_.track.q[0], name="joints")


def baseline_setup(config: dict, plan_: arm_on_path.Plan, setup: arm_on_path.RuleSetup,
                   table: dict) -> arm_on_path.RuleSetup:
    """``setup`` (an FIC run's world, sensors and pushes) with the baseline of ``table`` (a
    ``[[controllers]]`` entry) as its tree, its tasks and its targets along the plan."""
    robot = setup.tasks["end_effector"].robot  # the controller's (believed) model
    joint_velocity = plan_.track.dq
    if table["composition"] == "franka":
        root = franka(robot, plan_, config["end_effector"]["frame"], table["translation_stiffness"],
                      table["rotation_stiffness"], table["damping_ratio"], table["nullspace_stiffness"],
                      table["pseudo_inverse_damping"], config["end_effector"]["orientation"])
        reference = plan_.references[config["end_effector"]["frame"]]
        targets = [TargetSchedule(root.task, reference.positions, plan_.track.rotation, reference.velocities[:, :3],
                                  reference.velocities[:, 3:]),
                   TargetSchedule(root.posture, plan_.track.q, velocity=joint_velocity)]
        tasks = {"end_effector": root.task, "posture": root.posture}
    elif table["composition"] == "joint_impedance":
        root = joint_impedance(robot, plan_, table["joint_stiffness"], table["damping_ratio"])
        targets = [TargetSchedule(root, plan_.track.q, velocity=joint_velocity)]
        tasks = {"joints": root}
    else:
        raise ConfigError(f"controllers: composition must be one of {COMPOSITIONS}, got {table['composition']!r}")
    setup.controller, setup.tasks, setup.targets, setup.law_report = root, tasks, targets, None
    return setup


#: The bisection of a matched stiffness: the scales of the table's stiffness tried, and the steps.
MATCH_SCALES = (0.05, 100.0)
MATCH_STEPS = 9


def matched_scale(target_rmse_mm: float, evaluate) -> tuple:
    """The scale s of a baseline's stiffness whose fault-free run meets ``target_rmse_mm``:
    ``evaluate(s)`` gives (RMSE [mm], clean), clean when the run latched no fault and kept the
    output stage within its budget (a stiffness the interface cannot hold is not a match). A
    bisection of log s over MATCH_SCALES in MATCH_STEPS runs: a clean run at or below the target
    goes softer, a clean one above it stiffer, an unclean one softer. Returns (s, its RMSE [mm]):
    the softest clean scale that met the target, else the clean one with the smallest RMSE (the
    stiffest the interface holds), else the softest tried."""
    low, high = (float(np.log(scale)) for scale in MATCH_SCALES)
    met, clean_runs, tried = [], [], []
    for _ in range(MATCH_STEPS):
        middle = 0.5 * (low + high)
        scale = float(np.exp(middle))
        rmse, clean = evaluate(scale)
        tried.append((scale, rmse))
        if clean:
            clean_runs.append((scale, rmse))
            if rmse <= target_rmse_mm:
                met.append((scale, rmse))
        low, high = (middle, high) if clean and rmse > target_rmse_mm else (low, middle)
    if met:
        return min(met)
    if clean_runs:
        return min(clean_runs, key=lambda run: run[1])
    return min(tried)
