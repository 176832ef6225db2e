"""figure8-franka: paper 000's figure-of-8 on franky-sim's FR3 through libfranka, in short runs. The
tracking, the torque rates as sent and as the robot echoed them, the limiter after the ramp and
the loop's record are judged on the run; a server that stops mid-run ends the CLI with code 2, the
record kept and marked interrupted; the checks before the first command refuse what they should."""

import json

import numpy as np
import pytest

from agonist import Controller, FractalImpedance, FrameTask, Robot, Sigmoid, Superposition, describe_arm, models
from agonist.app import registry
from agonist.app.cli import main
from agonist.app.harness import arm_on_path
from agonist.app.runs import read_trace
from agonist.app.studies import figure8_franka, paper000
from agonist.errors import ConfigError
from agonist.robots import FrankySim, franka_output_stage
from agonist.robots.franka_checks import VelocityLimits, collision_thresholds
from extras import needed

#: A short run: the 1 s ramp and one period of the path (4 s), measured after the ramp.
SHORT = {"run.duration_s": 5.0, "franka.move_speed_rad_s": 1.0}


#: a loop paced by franky-sim's clock: run alone (pyproject's markers)
pytestmark = pytest.mark.paced


@pytest.fixture
def franka_installed():
    needed("pylibfranka")
    needed("franky_sim")


def test_a_command_that_reaches_the_robot_after_its_cycle_is_found_late():
    sent = np.cumsum(np.full((8, 7), 0.01), axis=0)  # 10 N m/s on every joint
    echoed = np.vstack([np.zeros((1, 7)), sent[:-1]]).astype(np.float32)  # each state: the tick before's
    echoed[4] = echoed[3]  # the command of tick 3 came late: state 4 still shows tick 2's
    late = figure8_franka.late_commands(sent, echoed)
    assert late.tolist() == [False, False, False, False, True, False, False, False]


def loop_timing(metrics: dict) -> dict:
    """What the host's scheduling did to a run on franky-sim (paced by this machine's clock)."""
    return {name: metrics[name] for name in ("lost_cycles", "late_cycles", "late_commands", "ticks", "compute_us")}


def timing_broken(metrics: dict) -> bool:
    """The machine, not the law, broke the run: the robot's clock skipped, more than 3 % of the
    commands reached franky-sim after their cycle, or more than 1 % of the cycles overran the
    loop's compute budget."""
    ticks = metrics["ticks"]
    return (metrics["lost_cycles"] > 0 or metrics["late_commands"] > 0.03 * ticks
            or metrics["late_cycles"] > 0.01 * ticks)


def test_the_figure8_on_the_simulated_fr3_tracks_within_frankas_rules(franka_installed, tmp_path):
    config = registry.resolve("figure8-franka", SHORT)
    result = registry.get("figure8-franka").run(config, tmp_path, False)
    first = loop_timing(result.metrics["run"])
    if timing_broken(result.metrics["run"]):  # once: a run the shared machine disturbed says nothing of the law
        result = registry.get("figure8-franka").run(config, tmp_path, False)
    metrics = result.metrics["run"]
    timing = {"this run": loop_timing(metrics), "first run": first}
    assert result.error is None and not result.interrupted and metrics["fault_reason"] == "none"
    paper = paper000.PAPER_RMSE_MM["free"]
    assert all(metrics["ee_rmse_mm"][axis] <= paper[i] for i, axis in enumerate("xyz")), (metrics["ee_rmse_mm"],
                                                                                           timing)
    assert metrics["max_torque_rate_nm_per_s"] <= 1000.0 + 1e-6  # the whole run, as sent
    # as received (float32), where each command reached the robot in its cycle; franky-sim, paced by this
    # machine's wall clock, sometimes takes a command a cycle late, and then shows two commands' change at once
    assert metrics["echoed_max_torque_rate_after_ramp_nm_per_s"] <= 1000.0 + 0.5, timing
    assert metrics["late_commands"] <= 0.03 * metrics["ticks"], timing
    assert metrics["echoed_max_torque_rate_with_late_commands_nm_per_s"] <= 2 * 1000.0 + 1.0, timing
    assert metrics["limited_ticks_after_ramp"] == 0, ("the law's own rate stays within the limit", timing)
    assert metrics["torque_within_limits"] and metrics["stable"]
    assert metrics["ticks"] >= 0.9 * 5000 and metrics["compute_us"]["p50"] > 0
    assert metrics["checks"]["model_differences"]["mass_matrix"] < 0.05
    assert metrics["checks"]["move_error_rad"] < 0.02
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["interrupted"] is False and summary["metrics"]["ticks"] == metrics["ticks"]
    band = summary["config"]["end_effector"]["translation"]["saturation"]  # x_b [m] of the designed profile
    assert metrics["ee_max_error_mm"] <= band * 1e3, "the error never leaves the designed profile's band"
    assert "figure8-franka" in result.report and "Collision thresholds" in result.report
    trace = read_trace(tmp_path / "run" / "trace.parquet")  # the simulation's columns, and libfranka's
    for column in ("task.end_effector.error", "task.elbow.diverging", "output.safe_mode", "echoed", "compute_s"):
        assert len(trace[column]) == metrics["ticks"], column
    assert not trace["output.safe_mode"].any() and set(metrics["phases"]) == {"end_effector", "elbow", "posture"}


def test_a_server_that_stops_mid_run_ends_the_cli_with_code_2_and_the_record_kept(franka_installed, tmp_path,
                                                                                  monkeypatch, capsys):
    follow = figure8_franka.follow
    with FrankySim() as server:
        def follow_then_stop(*args):
            before_tick = follow(*args)

            def tick(elapsed):
                if elapsed > 1.0:
                    server.stop()
                before_tick(elapsed)

            return tick

        monkeypatch.setattr(figure8_franka, "follow", follow_then_stop)
        code = main(["reproduce", "figure8-franka", "--robot-ip", server.address, "--set", "franka.realtime=ignore",
                     "--set", "run.duration_s=4", "--set", "franka.move_speed_rad_s=1.0", "--out", str(tmp_path),
                     "--no-progress"])
    captured = capsys.readouterr()
    assert code == 2 and "Traceback" not in captured.err
    assert "ended early" in captured.err and "Exception" in captured.err  # libfranka's error, named
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["metrics"]["error"]
    assert 900 <= summary["metrics"]["ticks"] < 4000  # the second it ran, kept
    assert "**Interrupted**" in (tmp_path / "report.md").read_text()


def test_no_robot_at_the_address_is_one_line_and_code_2(franka_installed, tmp_path, capsys):
    code = main(["reproduce", "figure8-franka", "--robot-ip", "127.0.0.1", "--set", "franka.realtime=ignore",
                 "--out", str(tmp_path), "--no-progress"])
    error = capsys.readouterr().err
    assert code == 2 and "Traceback" not in error
    assert error.startswith("agonist: error: connecting to 127.0.0.1") and "NetworkException" in error


def test_a_dry_run_checks_and_times_the_loop_and_moves_nothing(franka_installed, tmp_path):
    config = registry.resolve("figure8-franka", {**SHORT, "run.duration_s": 2.0, "franka.dry_run": True})
    result = registry.get("figure8-franka").run(config, tmp_path, False)
    metrics, checks = result.metrics["run"], result.metrics["run"]["checks"]
    assert result.error is None and "move_error_rad" not in checks and checks["start_distance_rad"] > 0.1
    assert metrics["max_abs_torque_nm"] == [0.0] * 7 and metrics["max_torque_rate_nm_per_s"] == 0.0
    assert metrics["compute_us"]["p50"] > 0 and "dry run: nothing commanded" in result.report
    assert "not tracked (dry run" in result.report
    trace = read_trace(tmp_path / "run" / "trace.parquet")
    assert np.abs(trace["computed"]).max() > 0.1, "every command computed"
    assert np.abs(trace["q"] - trace["q"][0]).max() < 2e-3  # [rad]: held by the arm's own gravity compensation


def test_a_plan_faster_than_the_fr3s_velocity_limits_is_refused_before_connecting(franka_installed):
    config, plan_ = arm_on_path.plan_arm(registry.resolve("figure8-franka", {**SHORT, "trajectory.speed": 3.0}))
    with pytest.raises(ConfigError, match=r"franka.velocity_margin: the plan moves joint \d"):
        figure8_franka.prepare(config, plan_)


def test_position_based_velocity_limits_stop_each_joint_at_its_limits(franka_installed):
    path = models.resolve("fr3")
    joints = [f"fr3_joint{j}" for j in range(1, 8)]
    limits = VelocityLimits.from_urdf(path, joints)
    middle = (limits.lower + limits.upper) / 2
    low, high = limits.at(middle)
    np.testing.assert_allclose(high, limits.max_velocity)  # far from the limits: the joint's maximum
    np.testing.assert_allclose(low, -limits.max_velocity)
    assert not limits.at(limits.upper)[1].any() and not limits.at(limits.lower)[0].any()
    # the allowed speed shrinks towards each limit, and a joint may still stop before it at the deceleration
    sweep = limits.lower + np.linspace(0.0, 1.0, 200)[:, None] * (limits.upper - limits.lower)
    up, down = limits.at(sweep)[1], limits.at(sweep)[0]
    assert np.all(np.diff(up, axis=0) <= 1e-12) and np.all(np.diff(down, axis=0) <= 1e-12)
    assert np.all(up ** 2 <= 2 * limits.deceleration * (limits.upper - sweep) + 1e-9)
    usage = limits.usage(middle[None], (limits.max_velocity / 2)[None])
    np.testing.assert_allclose(usage, 0.5)


def test_velocity_limits_need_the_urdfs_element(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text('<robot name="arm"><joint name="j1" type="revolute"><limit velocity="2" lower="-1" upper="1"/>'
                    '</joint></robot>')
    with pytest.raises(ConfigError, match="'j1' has no <limit> and <position_based_velocity_limits>"):
        VelocityLimits.from_urdf(urdf, ["j1"])


def test_collision_thresholds_are_the_margin_above_the_tasks_peak_loads():
    robot = Robot.load(models.path("kuka_iiwa7"))
    arm = describe_arm(models.path("kuka_iiwa7"))
    translation = Sigmoid(stiffness=1000.0, linear_limit=0.01, saturation=0.05, max_force=40.0)
    rotation = Sigmoid(stiffness=20.0, linear_limit=0.1, saturation=0.5, max_force=3.0)
    task = FrameTask(robot, arm.end_effector, FractalImpedance.pose(translation, rotation))
    controller = Controller(Superposition([task]), output_stage=franka_output_stage(robot))
    posture = np.array([0.1, 0.5, -0.2, -1.4, 0.3, 0.8, 0.0])
    torque, force = collision_thresholds(controller, posture[None], margin=1.5)
    robot.update(posture)
    peaks = np.array([translation.peak_force] * 3 + [rotation.peak_force] * 3)
    expected = np.minimum(1.5 * np.abs(task.jacobian()).T @ peaks, robot.torque_limits)
    np.testing.assert_allclose(torque, expected)
    np.testing.assert_allclose(force, 1.5 * peaks)
    with pytest.raises(ConfigError, match="margin must be >= 1"):
        collision_thresholds(controller, posture[None], margin=0.9)
