"""Franka's Cartesian impedance baseline in Python and the singularity study: the damped
projector is bounded at the stretched posture, D = 2 zeta sqrt(K m_eff) is computed from
J M^-1 J^T, bad input names its field, the conditioning grows towards the stretched posture, and
a very short run's stall counter is the time the output stage's flag was set."""

import numpy as np
import pytest

from agonist import CartesianImpedance, ConfigError, Robot, models
from agonist.app import registry
from agonist.app.studies import singularity
from agonist.control import critical_damping, effective_masses
from agonist.planning import LWR4_FIGURE_EIGHT_POSTURE


@pytest.fixture(scope="module")
def robot():
    return Robot.from_mjcf(models.path("kuka_lwr4"))


def test_franka_example_is_finite_and_bounded_at_the_stretched_posture(robot):
    controller = CartesianImpedance.franka_example(robot, "flange", LWR4_FIGURE_EIGHT_POSTURE)
    robot.update(LWR4_FIGURE_EIGHT_POSTURE)
    controller.task.set_target(robot.frame_placement("flange"))
    tau = controller.torque(np.zeros(7), np.full(7, 0.1))
    assert np.all(np.isfinite(tau)) and not controller.fault
    nullspace = controller.nullspace
    assert np.allclose(nullspace, nullspace.T)
    eigenvalues = np.linalg.eigvalsh(nullspace)
    assert eigenvalues.min() > 0 and eigenvalues.max() <= 1 + 1e-12
    # the damping's leak into the task: ||J N|| <= lambda / 2
    assert np.linalg.norm(controller.task.jacobian() @ nullspace, 2) <= controller.pseudo_inverse_damping / 2 + 1e-12


def test_critical_damping_is_two_zeta_sqrt_k_m_eff(robot):
    controller = CartesianImpedance.franka_example(robot, "flange", LWR4_FIGURE_EIGHT_POSTURE)
    postures = [LWR4_FIGURE_EIGHT_POSTURE, LWR4_FIGURE_EIGHT_POSTURE + 0.1]
    stiffness = np.array([5000.0] * 3 + [100.0] * 3)
    damping = critical_damping(controller.task, stiffness, postures, 0.7)
    masses = []
    for q in postures:
        robot.update(q)
        jacobian = robot.frame_jacobian("flange")
        masses.append(1 / np.diag(jacobian @ np.linalg.inv(robot.mass_matrix()) @ jacobian.T))
    assert np.allclose(effective_masses(controller.task, postures), masses)
    assert np.allclose(damping, 2 * 0.7 * np.sqrt(stiffness * np.min(masses, axis=0)))
    assert np.allclose(critical_damping(controller.task, stiffness, postures, 1.4), 2 * damping)


def test_bad_input_names_the_field(robot):
    task = CartesianImpedance.franka_example(robot, "flange", LWR4_FIGURE_EIGHT_POSTURE).task
    with pytest.raises(ConfigError, match="pseudo_inverse_damping"):
        CartesianImpedance.franka_example(robot, "flange", LWR4_FIGURE_EIGHT_POSTURE, pseudo_inverse_damping=0.0)
    with pytest.raises(ConfigError, match="nullspace_stiffness"):
        CartesianImpedance.franka_example(robot, "flange", LWR4_FIGURE_EIGHT_POSTURE, nullspace_stiffness=-1.0)
    with pytest.raises(ConfigError, match="ratio"):
        critical_damping(task, np.ones(6), [LWR4_FIGURE_EIGHT_POSTURE], -1.0)
    with pytest.raises(ConfigError, match="stiffness"):
        critical_damping(task, np.ones(5), [LWR4_FIGURE_EIGHT_POSTURE])
    with pytest.raises(ConfigError, match="franka.pseudo_inverse_damping"):
        registry.resolve("singularity", {"franka.pseudo_inverse_damping": 0.0})


def test_conditioning_grows_towards_the_stretched_posture(robot):
    postures = np.tile(LWR4_FIGURE_EIGHT_POSTURE, (4, 1))
    postures[:, singularity.ELBOW_JOINT] = [1.2, 0.6, 0.2, 0.02]
    kappa = singularity.conditioning(robot.copy(), "flange", postures, 1)
    assert np.all(kappa >= 1) and np.all(np.diff(kappa) > 0)


def test_the_line_reaches_the_boundary(robot):
    config = registry.resolve("singularity")
    line = singularity.boundary_line(config, robot)
    far = line.centre + line.direction * line.stroke / 2  # the stroke's far end
    plan = singularity.arm_on_path.plan(config, robot, line)
    robot.update(plan.track.q[np.argmin(np.abs(plan.track.q[:, singularity.ELBOW_JOINT]))])
    assert np.linalg.norm(robot.frame_position("flange") - far) < 2e-3
    assert np.abs(plan.track.q[:, singularity.ELBOW_JOINT]).min() == pytest.approx(
        config["trajectory"]["elbow_angle_rad"], abs=0.01)


def test_a_short_run_counts_stalls_as_the_flag_was_set(tmp_path):
    # Every |dq| below 10 rad/s and any error above 1 um counts as still and far: the flag sets
    # after stall_time, and the counter must equal the ticks it was set.
    config = registry.resolve("singularity", {
        "singularity.cases": ["stretched"], "singularity.compositions": ["superposition", "franka_example"],
        "singularity.quick_duration_s": 1.0, "singularity.torque_rate_limits": ["none"],
        "output_stage.stall_error": 1e-6, "output_stage.stall_speed": 10.0, "output_stage.stall_time": 0.1})
    result = registry.get("singularity").run(config, tmp_path, quick=True)
    assert len(result.metrics) == 2
    for metrics in result.metrics.values():
        assert metrics["stalled_ticks"] == metrics["stalled_flag_ticks"] > 0
        assert metrics["stalled_s"] <= 1.0 - 0.1 + 1e-3 + 1e-9  # set from the stall_time-th tick on
        assert metrics["conditioning_max"] >= metrics["conditioning_median"] >= 1
        assert metrics["torque_within_limits"]
    assert (tmp_path / "report.md").is_file() and (tmp_path / "stretched_rate-none_error.png").is_file()
