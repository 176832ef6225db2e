"""Short runs of the experiments through the registry and the CLI (the long ones live behind
`agonist reproduce`)."""

import json

import numpy as np
import pytest

import agonist as ag
from agonist.app import cli, registry
from agonist.app.runs import read_trace


@pytest.fixture(scope="module")
def short_figure8(tmp_path_factory):
    """Two seconds of the figure-of-8 with both rules, the passive hold-averaged force on."""
    out = tmp_path_factory.mktemp("figure8")
    config = registry.resolve("figure8", {"run.duration_s": 2.0, "law.hold_period_s": 0.001})
    return config, out, registry.get("figure8").run(config, out, False)


def test_short_figure8_is_stable_passive_and_within_the_saturation(short_figure8):
    config, out, result = short_figure8
    saturation = config["end_effector"]["translation"]["saturation"]
    assert set(result.metrics) == {"original", "antagonist"}
    for rule, metrics in result.metrics.items():
        assert metrics["stable"] and metrics["energy_bounded"] and metrics["torque_within_limits"], rule
        trace = read_trace(out / rule / "trace.parquet")
        measured = trace["time"] >= config["run"]["ramp_s"]
        error = np.abs(trace["task.end_effector.error"][measured, :3])
        assert error.max() < 2 * saturation, f"{rule}: the FIC holds the error near its saturation"
        assert np.all(np.abs(trace["torque_applied"]) <= ag.Robot.from_mjcf(ag.models.path("kuka_lwr4")).torque_limits)


def test_run_writes_summary_figures_and_report(short_figure8):
    _, out, result = short_figure8
    summary = json.loads((out / "antagonist" / "summary.json").read_text())
    assert summary["config"]["run"]["rule"] == "antagonist" and summary["git_revision"]
    for key in ("ee_rmse_mm", "ee_max_error_mm", "elbow_rmse_mm", "max_abs_torque_nm", "max_torque_rate_nm_per_s",
                "energy_bounded", "contact_time_s", "stable"):
        assert key in summary["metrics"], key
    for name in ("end_effector_tracking.png", "elbow_tracking.png", "torques.png"):
        assert (out / "antagonist" / name).stat().st_size > 10_000
    report = (out / "report.md").read_text()
    assert "| paper 000, free |" in report and "| end-effector RMSE x [mm] | 5.6 |" in report
    assert "rule = original" in report


def test_obstacle_is_touched_and_the_elbow_yields(tmp_path):
    config = registry.resolve("figure8-obstacle", {"run.rules": ["antagonist"], "run.duration_s": 4.0,
                                                   "law.hold_period_s": 0.001})
    free = registry.resolve("figure8", {"run.rules": ["antagonist"], "run.duration_s": 4.0,
                                        "law.hold_period_s": 0.001})
    touched = registry.get("figure8-obstacle").run(config, tmp_path / "obstacle", False).metrics["antagonist"]
    untouched = registry.get("figure8").run(free, tmp_path / "free", False).metrics["antagonist"]
    assert touched["contact_time_s"] > 0.1 and untouched["contact_time_s"] == 0
    assert touched["stable"]
    assert touched["elbow_rmse_mm"]["y"] > 3 * untouched["elbow_rmse_mm"]["y"], "the elbow yields"
    assert (tmp_path / "obstacle" / "antagonist" / "contact.png").is_file()


def test_cli_list_and_help(capsys):
    assert cli.main(["list"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in ("figure8", "figure8-obstacle", "line", "line-pushes"))
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["reproduce", "--help"])
    assert exit_info.value.code == 0 and "--rule" in capsys.readouterr().out


def test_cli_refuses_bad_input_with_one_line(tmp_path, capsys):
    assert cli.main(["reproduce", "figure9"]) == 2
    error = capsys.readouterr().err
    assert "unknown experiment 'figure9'; experiments: " in error
    assert "figure8, figure8-franka, figure8-hardware, figure8-obstacle" in error
    assert cli.main(["reproduce", "figure8", "--set", "elbow.stifness=10", "--out", str(tmp_path)]) == 2
    assert "unknown field 'elbow.stifness'" in capsys.readouterr().err
    assert cli.main(["reproduce", "figure8", "--set", "run.rate_hz=fast", "--out", str(tmp_path)]) == 2
    assert "field 'run.rate_hz' must be float" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert cli.main(["reproduce", "figure8", "--out", str(blocker / "sub")]) == 2
    assert "is not writable" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text('experiment = "figure8"\n[run]\nrate = 5\n')
    assert cli.main(["run", str(bad)]) == 2
    assert "unknown field 'run.rate'" in capsys.readouterr().err


def test_cli_run_config_file(tmp_path, capsys):
    config = tmp_path / "mine.toml"
    config.write_text('experiment = "line"\n[run]\nduration_s = 1.2\nrules = ["antagonist"]\n')
    assert cli.main(["run", str(config), "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    assert "| end-effector RMSE x [mm]" in capsys.readouterr().out
    assert (tmp_path / "out" / "antagonist" / "summary.json").is_file()


def test_the_stable_flag_says_no_for_an_arm_its_gains_cannot_hold():
    """Profiles too soft for the LWR's weight (the papers' plant does not compensate gravity): the
    arm falls, and ``stable`` says so, for the reason the rule gives (the error beyond max_error_m)."""
    from agonist.app.harness import arm_on_path

    soft = {"stiffness": 50.0, "linear_limit": 0.05, "saturation": 0.1, "max_force": 5.0, "shape": 20.0}
    config = registry.resolve("figure8", {"run.rules": ["antagonist"], "run.duration_s": 3.0,
                                          "end_effector.translation": soft, "elbow.translation": soft})
    config, plan = arm_on_path.plan_arm(config)
    metrics = arm_on_path.measure(config, plan, arm_on_path.simulate_rule(config, plan, "antagonist"))
    assert not metrics["robot_gravity_compensation"] and not metrics["stable"]
    assert metrics["ee_max_error_mm"] > 1e3 * config["stability"]["max_error_m"], metrics["ee_max_error_mm"]
