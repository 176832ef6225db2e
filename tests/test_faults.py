"""The fault suite on real runs (short ones): each run writes its summary with the verdict's
facts, the watchdog and the non-finite guard stop the arm for the right reason, and a broken law
fails where the packaged laws pass."""

import json

import numpy as np
import pytest

import agonist as ag
from agonist.app import registry
from agonist.app.studies import faults
from agonist.sim import Obstacle, World

SHORT = {"run.duration_s": 5.0}  # the faults begin at 2-3 s; a hold is judged for sag over the last second


def quick_config():
    return registry.resolve("faults", SHORT)


def test_quick_suite_writes_every_case_and_stops_safely_for_the_right_reason(tmp_path):
    config = quick_config()
    result = faults.run("faults", config, tmp_path, workers=1, quick=True)
    grid = faults.cases(config, quick=True)
    assert len(result.metrics) == len(grid) == 7, "--quick: the quick faults and the fault-free run, one controller"
    for fault, controller in grid:
        summary = json.loads((tmp_path / faults.folder(fault, controller) / "summary.json").read_text())
        metrics = summary["metrics"]
        for key in ("fault", "controller", "rule", "expected", "passed", "fault_reason", "verdict", "stable",
                    "safe_stop", "max_abs_torque_nm", "max_torque_rate_nm_per_s", "energy_bounded",
                    "output_stage_counts", "recovered_rmse_mm", "recovery_windows", "first_limiter_event"):
            assert key in metrics, key
        assert metrics["all_torques_finite"] and metrics["command_within_limits"]
        assert metrics["max_command_rate_nm_per_s"] <= config["output_stage"]["max_torque_rate_nm_per_s"] * (1 + 1e-9)
    by_fault = {m["fault"]: m for m in result.metrics.values()}
    frozen, burst = by_fault["frozen state"], by_fault["NaN burst"]
    assert frozen["passed"] and frozen["fault_reason"] == "stale_state"
    assert burst["passed"] and burst["fault_reason"] == "non_finite_input"
    assert 0 <= frozen["safe_mode_from_s"] - 3.0 <= 0.02 and 0 <= burst["safe_mode_from_s"] - 3.0 <= 0.002
    for name, reason, released in (("frozen state, papers' plant", "stale_state", True),
                                   ("stop button, papers' plant", "stop_requested", False)):
        held = by_fault[name]
        assert held["passed"] and held["fault_reason"] == reason, held["verdict"]
        assert held["hold_bound"]["released"] is released
        assert 0.0 < held["hold_motion_mm"] <= held["hold_bound"]["bound_m"] * 1e3 + faults.HOLD_MARGIN_MM
    verdicts = {fault: metrics["verdict"] for fault, metrics in by_fault.items() if not metrics["passed"]}
    assert not verdicts, f"the new law passes every quick fault: {verdicts}"
    step = by_fault["target step 0.3 m"]
    window = next(w for w in step["recovery_windows"] if w["what"] == "target step")
    assert window["from_s"] == 3.0 and window["to_s"] > 3.0 + faults.RECOVERY_S, "the governor's release, then 1 s"
    report = (tmp_path / "report.md").read_text()
    assert f"{len(grid)} of {len(grid)} runs pass" in report and "| fault | new law |" in report
    assert (tmp_path / "fault_matrix.png").stat().st_size > 1000


#: The expectations of faults.toml before the recovery windows (commit 7cbe13c): (expect,
#: tracking_factor, tracking_margin_mm, within_s). An expectation looser than its row here must
#: carry its derivation.
EARLIER = {
    "none": ("ride_through", 1.0, 0.0, None), "encoder noise x10": ("ride_through", 3.0, 0.0, None),
    "encoder noise x100": ("ride_through", 3.0, 3.0, None), "transport delay 3 ticks": ("ride_through", 2.0, 0.0, None),
    "transport delay 10 ticks": ("ride_through", 3.0, 0.0, None),
    "20 % dropped state packets": ("ride_through", 2.0, 0.0, None), "frozen state": ("safe_stop", None, None, 0.02),
    "NaN burst": ("safe_stop", None, None, 0.002), "333.3 Hz": ("ride_through", 3.0, 0.0, None),
    "target step 0.3 m": ("ride_through", 1.0, 150.0, None), "gains x0.1 online": ("ride_through", 10.0, 0.0, None),
    "gains x10 online": ("ride_through", 2.0, 0.0, None), "pushes 20-200 N": ("ride_through", 1.0, 20.0, None),
    "stretched start": ("ride_through", 2.0, 0.0, None), "unsensed obstacle": ("ride_through", 1.0, 20.0, None),
    "joint friction": ("ride_through", 2.0, 0.0, None), "masses x0.7": ("ride_through", 1.5, 0.0, None),
    "masses x1.3": ("ride_through", 1.5, 0.0, None), "lengths x0.95": ("ride_through", 1.0, 40.0, None),
    "lengths x1.05": ("ride_through", 1.0, 40.0, None),
    "frozen state, papers' plant": ("hold", None, None, 0.02),
    "stop button, papers' plant": ("hold", None, None, 0.001)}


def looser(fault: dict, earlier: tuple) -> bool:
    """Whether ``fault``'s expectation lets through a run the earlier one would fail: a safe stop
    accepted for a ride-through, a larger factor, margin or delay, or recovery windows (a push, a
    target step or a start away from the path, judged outside their windows now)."""
    expect, factor, margin, within = earlier
    if fault["expect"] != expect:
        return fault["expect"] == "safe_stop"
    if expect in ("safe_stop", "hold"):
        return fault["within_s"] > within
    changes = fault.get("set", {})
    windowed = bool(changes.get("pushes.enabled") or changes.get("fault.target_step_m")
                    or changes.get("fault.start", "planned") != "planned")
    return (fault.get("tracking_factor", 1.0) > factor or fault.get("tracking_margin_mm", 0.0) > margin or windowed)


def test_no_expectation_is_looser_than_before_without_its_derivation():
    config = registry.resolve("faults", {})
    for fault in config["faults"]:
        assert fault["name"] in EARLIER, f"a new fault {fault['name']!r}: add its row to EARLIER"
        if looser(fault, EARLIER[fault["name"]]):
            derivation = fault.get("derivation", "")
            assert len(derivation.split()) >= 20, f"{fault['name']!r} is looser than before and needs its derivation"
    assert looser({"expect": "ride_through", "tracking_factor": 4.0}, EARLIER["encoder noise x10"])
    assert not looser({"expect": "ride_through", "tracking_factor": 3.0}, EARLIER["encoder noise x10"])


def test_a_matched_stiffness_meets_the_target_on_a_falling_rmse():
    from agonist.app.harness.baselines import MATCH_SCALES, matched_scale

    calls = []

    def evaluate(scale, holds=1e9):
        calls.append(scale)
        return 4.0 / scale, scale <= holds  # stiffer tracks better, until the interface cannot hold it

    scale, rmse = matched_scale(2.0, evaluate)
    assert rmse <= 2.0 and scale == pytest.approx(2.0, rel=0.1) and MATCH_SCALES[0] <= scale <= MATCH_SCALES[1]
    assert len(calls) <= 10
    scale, rmse = matched_scale(0.1, lambda s: evaluate(s, holds=5.0))
    assert scale <= 5.0 and scale == pytest.approx(5.0, rel=0.1), "the stiffest the interface holds"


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
    """The suite's tree (its every task) with the broken law added at the end-effector."""
    return ag.Superposition([*setup.tasks.values(), AntiDampedSpring(setup.tasks["end_effector"])])


def test_a_broken_law_fails_the_suite(tmp_path):
    config = quick_config()
    by_name = {fault["name"]: fault for fault in config["faults"]}
    controller = faults.controllers(config, quick=True)[0]
    free = faults.run_case("faults", config, by_name["none"], controller, str(tmp_path), None, broken)[2]
    step = faults.run_case("faults", config, by_name["target step 0.3 m"], controller, str(tmp_path), free, broken)[2]
    for metrics in (free, step):
        assert not metrics["passed"], metrics["verdict"]
        assert metrics["all_torques_finite"] and metrics["command_within_limits"], "the output stage holds"
        # and for the reasons the law gives: the arm leaves its path, and the limiter fights the law
        assert "unstable (max error" in metrics["verdict"] and metrics["safe_stop"], metrics["verdict"]
    assert "energy excess" in free["verdict"], free["verdict"]  # the injected energy, where nothing else works


def test_the_forearm_box_on_the_lwr_is_figure8_obstacles_and_reaches_as_deep_on_the_panda():
    from agonist.app.harness import arm_on_path

    config, plan = arm_on_path.plan_arm(registry.resolve("faults", {}))
    box = faults.forearm_box(config, plan)
    given = registry.resolve("figure8-obstacle", {})["obstacles"][0]
    assert np.allclose(box["position"], given["position"], atol=0.005) and box["size"] == given["size"]
    lowest = int(np.argmin(plan.references[config["end_effector"]["frame"]].positions[:, 2]))
    world = World(plan.arm.path, obstacles=[Obstacle(**box)])
    world.reset(plan.track.q[lowest])
    assert faults._penetration(world, "box", box["position"]) == pytest.approx(faults.FOREARM_PENETRATION, abs=1e-3)


def test_a_target_step_is_replanned_for_the_whole_arm_and_shrunk_into_reach():
    from agonist.app.harness import arm_on_path

    config, plan = arm_on_path.plan_arm(registry.resolve("faults", {"fault.target_step_m": 0.3}))
    stepped, speed, step = faults.stepped_plan(config, plan)
    size = abs(step)
    assert 0.05 < size < 0.3 and size == pytest.approx(0.3 * faults.STEP_SHRINK ** round(np.log(size / 0.3) /
                                                                                         np.log(faults.STEP_SHRINK)))
    frame = config["end_effector"]["frame"]
    at = plan.times >= config["fault"]["target_step_s"]
    offset = stepped.references[frame].positions - plan.references[frame].positions
    assert np.allclose(offset[~at], 0.0) and np.allclose(offset[at], [0.0, step, 0.0]), "the command steps at once"
    elbow = stepped.references["link4"].positions - plan.references["link4"].positions
    assert np.abs(elbow[at][-1]).max() > 0.01, "the elbow's reference is planned again for the stepped path"
    assert speed == pytest.approx(np.max(np.linalg.norm(plan.references[frame].velocities[:, :3], axis=1)))
