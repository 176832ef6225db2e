"""Hand guiding (docs/theory.md, "Hand guiding"): the admittance from Python, the simulated hand's
path, and the teach experiment's short run on the hardware plant behind the output stage: the
drift after the release, the energy check with the admittance's storage and work in it, the
torque rate and the observer's estimate against MuJoCo's true force."""

import numpy as np
import pytest

import agonist as ag
from agonist import sim
from agonist.app import registry
from agonist.app.experiment import merge_overrides
from agonist.app.studies import teach


def test_the_admittance_stores_no_more_than_the_work_done_on_it_and_stays_within_its_bounds():
    admittance = ag.Admittance(stiffness=200.0, max_speed=0.1, max_offset=0.03)
    rng = np.random.default_rng(4)
    excess = []
    for k in range(6000):
        admittance.update(rng.normal(0.0, 25.0, 3) * (1.0 if k % 2000 < 1000 else 0.1))
        excess.append(admittance.stored_energy - admittance.input_work)
        assert np.linalg.norm(admittance.velocity) <= 0.1 * (1 + 1e-12)
        assert np.linalg.norm(admittance.offset) <= 0.03 * (1 + 1e-12)
    assert max(excess) <= 1e-12


@pytest.mark.parametrize("field, value, named", [("release_force", 7.0, "engage_force (F_on)"),
                                                  ("damping", 0.0, "damping (D_a)"),
                                                  ("max_speed", -1.0, "max_speed (v_cap)")])
def test_bad_admittance_options_are_named(field, value, named):
    with pytest.raises(ag.ConfigError, match=named.replace("(", r"\(").replace(")", r"\)")):
        ag.Admittance(**{field: value})


def test_the_hand_reaches_its_waypoints_at_rest_and_its_velocity_is_its_path_s_derivative():
    points = np.array([[0.5, 0.0, 0.5], [0.5, 0.1, 0.5], [0.4, 0.1, 0.4]])
    hand = sim.Hand("flange", points, [1.0, 2.0, 3.5], release=4.0)
    for point, time in zip(points, [1.0, 2.0, 3.5]):
        position, velocity = hand.hand(time)
        np.testing.assert_allclose(position, point, atol=1e-15)
        np.testing.assert_allclose(velocity, 0.0, atol=1e-12)
    for time in np.linspace(1.01, 3.49, 17):
        h = 1e-6
        numeric = (hand.hand(time + h)[0] - hand.hand(time - h)[0]) / (2 * h)
        np.testing.assert_allclose(hand.hand(time)[1], numeric, atol=1e-6)
    with pytest.raises(ag.ConfigError, match="release"):
        sim.Hand("flange", points, [1.0, 2.0, 3.5], release=3.0)
    with pytest.raises(ag.ConfigError, match="times increasing"):
        sim.Hand("flange", points, [1.0, 1.0, 3.5], release=4.0)


def test_an_elbow_task_or_a_rotation_only_task_cannot_be_guided_without_an_admittance():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ag.Sigmoid(500.0, 0.01, 0.02, 20.0)))
    controller = ag.Controller(ag.Superposition([elbow]), output_stage=ag.OutputStage(rate_hz=1000.0))
    with pytest.raises(ag.ConfigError, match="admittance"):
        controller.set_force_observer(elbow)


@pytest.fixture(scope="module")
def taught():
    """The teach experiment on the LWR 4+, its path shortened: (config, metrics, trace)."""
    config = registry.resolve("teach", {"teach.segment_s": 0.9, "teach.still_s": 0.8, "teach.after_s": 2.0})
    variant = merge_overrides(config, teach.arm_overrides(config["arms"][0]))
    variant, plan_, start = teach.teach_plan(variant)
    result, hand = teach.simulate_teach(variant, plan_, start)
    return variant, teach.measure(variant, plan_, result.trace, teach.replay(variant, result, hand)), result.trace


def test_after_the_release_the_flange_stays_and_the_run_meets_its_goals(taught):
    _, metrics, _ = taught
    assert metrics["drift_mm"] <= teach.GOALS["drift_mm"]
    assert metrics["max_torque_rate_nm_per_s"] <= teach.GOALS["max_torque_rate_nm_per_s"]
    assert metrics["energy_bounded"]
    assert metrics["hand_force_max_n"] > ag.Admittance().engage_force  # the hand had to push to guide it


def test_the_flange_went_where_the_hand_took_it(taught):
    config, metrics, trace = taught
    # the flange ends within the hand's grip stretch at F_off of the last waypoint, plus the law's error
    stretch = config["hand_guiding"]["release_force_n"] / config["teach"]["hand_stiffness_n_per_m"]
    assert metrics["reached_mm"] <= 2.0 * stretch * 1e3 + 5.0
    offset = trace["task.end_effector.admittance_offset"][-1]
    last = teach.waypoints(config["teach"])[-1]
    assert np.linalg.norm(offset - last) < 0.5 * np.linalg.norm(last)


def test_the_observer_s_estimate_follows_the_true_force_and_reads_little_at_rest(taught):
    config, metrics, trace = taught
    assert metrics["estimate_error_rms_n"] < 0.2 * metrics["hand_force_rms_n"]
    assert metrics["estimate_at_rest_n"] < ag.Admittance().release_force  # the noise never starts guiding
    engaged = np.asarray(trace["task.end_effector.admittance_engaged"], bool)
    time = np.asarray(trace["time"])
    assert not engaged[time < config["teach"]["grab_s"]].any()


def test_the_controller_s_storage_holds_the_admittance_s(taught):
    _, _, trace = taught
    total = (trace["task.end_effector.energy"] + trace["task.end_effector.admittance_energy"]
             + trace["task.posture.energy"])
    np.testing.assert_allclose(trace["energy_controller"], total, rtol=1e-12, atol=1e-12)
    assert trace["task.end_effector.admittance_work"][-1] > 0.0


def test_a_first_admittance_after_a_controller_laid_out_the_telemetry_is_refused_by_name():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(ag.Sigmoid(1000, 0.02, 0.022, 30)), name="ee")
    robot.update(np.zeros(7))
    ee.set_target(robot.frame_position("flange"))
    controller = ag.Controller(ag.Superposition([ee]))
    with pytest.raises(ag.ConfigError, match="FrameTask 'ee': set the admittance before the Controller"):
        ee.set_admittance(ag.Admittance(period=1e-3))
    assert np.all(np.isfinite(controller.torque(np.zeros(7), np.zeros(7), sequence=1)))
