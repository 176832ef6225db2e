"""The fault suite on real runs (short ones): each run writes its summary with the verdict's
facts, the watchdog and the non-finite guard stop the arm for the right reason, and a broken law
fails where the packaged laws pass."""

import json

import agonist as ag
from agonist.experiments import faults, registry

SHORT = {"run.duration_s": 4.0}  # the faults begin at 2-3 s


def quick_config():
    return registry.resolve("faults", SHORT)


def test_quick_suite_writes_every_case_and_stops_safely_for_the_right_reason(tmp_path):
    config = quick_config()
    result = faults.run("faults", config, tmp_path, workers=1, quick=True)
    grid = faults.cases(config, quick=True)
    assert len(result.metrics) == len(grid) == 5 * len(config["suite"]["laws"])
    for fault, law, rule in grid:
        summary = json.loads((tmp_path / faults.folder(fault, law, rule) / "summary.json").read_text())
        metrics = summary["metrics"]
        for key in ("fault", "law", "rule", "expected", "passed", "fault_reason", "verdict", "stable", "safe_stop",
                    "max_abs_torque_nm", "max_torque_rate_nm_per_s", "energy_bounded", "output_stage_counts"):
            assert key in metrics, key
        assert metrics["all_torques_finite"] and metrics["command_within_limits"]
        assert metrics["max_command_rate_nm_per_s"] <= config["output_stage"]["max_torque_rate_nm_per_s"] * (1 + 1e-9)
    by_case = {(m["fault"], m["law"]): m for m in result.metrics.values()}
    for law in config["suite"]["laws"]:
        frozen, burst = by_case[("frozen state", law)], by_case[("NaN burst", law)]
        assert frozen["passed"] and frozen["fault_reason"] == "stale_state"
        assert burst["passed"] and burst["fault_reason"] == "non_finite_input"
        assert 0 <= frozen["safe_mode_from_s"] - 3.0 <= 0.02 and 0 <= burst["safe_mode_from_s"] - 3.0 <= 0.002
        assert by_case[("none", law)]["passed"]
    report = (tmp_path / "report.md").read_text()
    assert f"of {len(grid)} runs pass" in report


class AntiDampedSpring(ag.Task):
    """A deliberately broken end-effector law: a spring with no bound on its force and damping
    of the wrong sign (it feeds the measured velocity back, injecting energy)."""

    def __init__(self, task: ag.FrameTask, stiffness: float = 3000.0, damping: float = 40.0):
        super().__init__(task.robot, 3, name="broken")
        self.task, self.stiffness, self.damping = task, stiffness, damping

    def jacobian(self):
        return self.robot.frame_jacobian(self.task.frame)[:3]

    def wrench(self):
        error = self.task.target_position - self.robot.frame_position(self.task.frame)
        velocity = self.jacobian() @ self.robot.dq
        return self.stiffness * error + self.damping * velocity


def broken(config, setup):
    """The suite's tree with the broken law added at the end-effector."""
    ee, elbow = setup.tasks["end_effector"], setup.tasks["elbow"]
    return ag.Superposition([ee, elbow, AntiDampedSpring(ee)])


def test_a_broken_law_fails_the_suite(tmp_path):
    config = quick_config()
    by_name = {fault["name"]: fault for fault in config["faults"]}
    free = faults.run_case("faults", config, by_name["none"], "papers", "antagonist", str(tmp_path), None, broken)[3]
    step = faults.run_case("faults", config, by_name["target step 0.3 m"], "papers", "antagonist", str(tmp_path),
                           free, broken)[3]
    for metrics in (free, step):
        assert not metrics["passed"], metrics["verdict"]
        assert metrics["all_torques_finite"] and metrics["command_within_limits"], "the output stage holds"
