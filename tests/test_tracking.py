"""What an arm can track (agonist.design.tracking) on the packaged LWR 4+: the balance meets its
load and is the linear spring's below x_0, a slower path needs a quarter of the inertial error, a
load beyond the end-effector's band has no balance, the joints' friction is read as the plant
applies it, and designed gains refuse an arm whose friction no error balances."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agonist import Robot, Sigmoid, models
from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.app.studies import hardware, paper000
from agonist.design.tracking import (
    JointFriction,
    TaskAxes,
    TrackingPrediction,
    balance,
    joint_friction,
    predict_tracking,
)
from agonist.errors import ConfigError
from agonist.planning import LWR4_FIGURE_EIGHT_POSTURE

#: Profiles wide enough that the loads below stay in their linear regions (x_0), and stiff enough
#: to carry them.
AXES = (("end_effector.translation", "flange", slice(0, 3), Sigmoid(5000.0, 0.01, 0.05, 80.0, 20.0)),
        ("end_effector.rotation", "flange", slice(3, 6), Sigmoid(50.0, 0.2, 1.0, 20.0, 20.0)),
        ("elbow.translation", "elbow", slice(0, 3), Sigmoid(3000.0, 0.01, 0.05, 60.0, 20.0)))


def _lwr():
    return Robot.load(models.path("kuka_lwr4"))


def _axes():
    return [TaskAxes(*entry) for entry in AXES]


def _jacobians(robot, q, axes):
    robot.update(q)
    return [robot.frame_jacobian(task.frame)[task.rows] for task in axes]


def test_the_balance_meets_its_load_and_is_the_linear_springs_below_x0():
    robot, axes = _lwr(), _axes()
    jacobians = _jacobians(robot, LWR4_FIGURE_EIGHT_POSTURE, axes)
    load = np.random.default_rng(3).uniform(-1.0, 1.0, robot.nv)  # [N m]
    errors, balanced = balance(jacobians, axes, load)
    assert balanced
    torque = sum(jacobian.T @ np.array([task.profile.force(e) for e in error])
                 for jacobian, task, error in zip(jacobians, axes, errors))
    np.testing.assert_allclose(torque, load, atol=1e-6 * np.linalg.norm(load))
    assert all(np.all(np.abs(error) < task.profile.linear_limit) for task, error in zip(axes, errors))
    stiffness = sum(jacobian.T @ (task.profile.stiffness * jacobian) for jacobian, task in zip(jacobians, axes))
    linear = np.linalg.solve(stiffness, load)
    for jacobian, error in zip(jacobians, errors):
        np.testing.assert_allclose(error, jacobian @ linear, atol=1e-9)


def test_a_load_beyond_the_end_effectors_band_has_no_balance():
    robot, axes = _lwr(), _axes()
    jacobians = _jacobians(robot, LWR4_FIGURE_EIGHT_POSTURE, axes)
    reach = sum(np.abs(jacobian).T @ np.full(3, task.profile.max_force) for jacobian, task in zip(jacobians, axes))
    errors, balanced = balance(jacobians, axes, 2.0 * reach)
    assert errors is None and not balanced


def test_a_path_twice_as_slow_needs_a_quarter_of_the_inertial_error():
    """Along the same joint path run at half the speed, M qdd + C(q, qd) qd is a quarter (both are
    quadratic in the speed), and so are the linear springs' errors."""
    robot, axes = _lwr(), _axes()
    times = np.linspace(0.0, 2.0, 201)
    q = LWR4_FIGURE_EIGHT_POSTURE + 0.3 * np.sin(np.pi * times)[:, None] * np.linspace(1.0, 0.4, robot.nv)
    dq = 0.3 * np.pi * np.cos(np.pi * times)[:, None] * np.linspace(1.0, 0.4, robot.nv)
    still = JointFriction(np.zeros(robot.nv), np.zeros(robot.nv))
    fast = predict_tracking(robot, axes, q, dq, times[1], still, stride=10)
    slow = predict_tracking(robot, axes, q, dq / 2.0, 2.0 * times[1], still, stride=10)
    assert fast.unreached == slow.unreached == 0 and fast.can_follow
    assert min(fast.rmse_m) > 0
    np.testing.assert_allclose(np.array(slow.rmse_m) / np.array(fast.rmse_m), 0.25, rtol=1e-6)


def _damped_lwr(folder, damping: float, frictionloss: float = 0.0):
    source = Path(models.path("kuka_lwr4")).read_text()
    default = '<joint type="hinge" limited="true" damping="0" frictionloss="0"/>'
    assert default in source
    path = folder / "kuka_lwr4_damped.xml"
    path.write_text(source.replace(default, f'<joint type="hinge" limited="true" damping="{damping:g}" '
                                            f'frictionloss="{frictionloss:g}"/>'))
    return path


def test_the_joints_friction_is_the_files_plus_the_plants(tmp_path):
    path = _damped_lwr(tmp_path, 3.0, 0.5)
    names = [f"joint{i}" for i in range(1, 8)] + ["not_a_joint"]
    friction = joint_friction(path, names, added=(1.0, 0.25))
    np.testing.assert_array_equal(friction.damping, [4.0] * 7 + [1.0])
    np.testing.assert_array_equal(friction.coulomb, [0.75] * 7 + [0.25])
    np.testing.assert_array_equal(friction.torque(np.full(8, -0.5)), -0.5 * friction.damping)


def test_designed_gains_refuse_an_arm_whose_friction_no_error_balances(tmp_path):
    config = registry.resolve("figure8-hardware", {"run.robot": str(_damped_lwr(tmp_path, 40.0)),
                                                   "gains.design": "auto", "end_effector.frame": "flange",
                                                   "elbow.frame": "elbow", "run.duration_s": 4.0})
    with pytest.raises(ConfigError, match=r"viscous friction \(up to .* N m, at joint 'joint\d'\).*no error"):
        arm_on_path.plan_arm(config)
    config["gains"]["refuse_infeasible"] = False
    _, plan_ = arm_on_path.plan_arm(config)
    tracking = plan_.design["tracking"]
    assert tracking["unreached_dissipative"] > 0 and tracking["samples"] > 0
    assert any(note.startswith("predicted tracking") for note in plan_.design["notes"])


def test_figure8_hardware_refuses_a_predicted_miss_of_the_papers_rmse():
    paper = paper000.PAPER_RMSE_MM["free"]
    plan_ = SimpleNamespace(design={"tracking": {"rmse_mm": [paper[0] / 2, 1.5 * paper[1], paper[2] / 2]}})
    config = {"gains": {"refuse_infeasible": True}, "run": {"robot": "an_arm"},
              "end_effector": {"translation": {"stiffness": 900.0}}}
    free = [("continuous", "sampled-data", True, False, "auto")]  # (rule, law, g comp., obstacle, a_max)
    obstacle = [("continuous", "sampled-data", True, True, "auto")]
    reason = hardware.predicted_miss(config, plan_, free)
    assert reason is not None and f"y {1.5 * paper[1]:.3g} mm (paper {paper[1]:g})" in reason and "x " not in reason
    assert hardware.predicted_miss(config, plan_, obstacle) is None
    assert hardware.predicted_miss({**config, "gains": {"refuse_infeasible": False}}, plan_, free) is None
    plan_.design["tracking"]["rmse_mm"][1] = paper[1]
    assert hardware.predicted_miss(config, plan_, free) is None


def test_postures_rank_by_what_can_follow_then_the_fewest_unreached_samples_then_the_rmse():
    def prediction(rmse, unreached=0, dissipative=0):
        return TrackingPrediction(tuple(rmse), 0.0, 240, unreached, dissipative, 0, "joint1", 0.0)

    ranked = sorted([prediction([1e-3, 1e-3, 1e-3]), prediction([1e-4] * 3, dissipative=1),
                     prediction([1e-4] * 3, unreached=2), prediction([2e-4] * 3), prediction([np.nan] * 3, 240)],
                    key=arm_on_path._tracking_rank)
    assert [p.rmse_m[0] for p in ranked[:2]] == [2e-4, 1e-3]
    assert ranked[2].unreached == 2 and np.isnan(ranked[3].rmse_m[0]) and not ranked[4].can_follow
    assert arm_on_path._tracking_rank(None) < arm_on_path._tracking_rank(prediction([1e-4] * 3))
