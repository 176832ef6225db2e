"""Short runs of `figure8-hardware` and of the paper-000 runner on the hardware plant: every
field the summary promises, tracking read from the true state, and the energy balance of a run
with the arm's own gravity compensation."""

import json

import mujoco
import numpy as np
import pytest

from agonist.app import registry
from agonist.app.runs import read_trace
from agonist.arm import models
from agonist.sim import World

FIELDS = ("law", "rule", "robot_gravity_compensation", "obstacle", "ee_rmse_mm", "max_torque_rate_nm_per_s",
          "max_torque_rate_after_ramp_nm_per_s", "p99_torque_rate_nm_per_s", "max_torque_rate_per_joint_nm_per_s",
          "max_torque_rate_after_ramp_per_joint_nm_per_s", "p99_torque_rate_per_joint_nm_per_s", "refused_ticks",
          "energy_bounded", "stable", "tables")


@pytest.fixture(scope="module")
def short_grid(tmp_path_factory):
    """The papers' two rules x both laws with the arm's gravity compensation, 2.5 s each."""
    out = tmp_path_factory.mktemp("hardware")
    config = registry.resolve("figure8-hardware", {"run.duration_s": 2.5, "grid.robot_gravity_compensation": [True],
                                                   "grid.obstacle": False, "run.rules": ["original", "antagonist"]})
    return config, out, registry.get("figure8-hardware").run(config, out, False, workers=2)


def test_every_run_writes_a_summary_with_every_field(short_grid):
    config, out, result = short_grid
    assert len(result.metrics) == 4
    for label in result.metrics:
        summary = json.loads((out / label / "summary.json").read_text())
        for field in FIELDS:
            assert field in summary["metrics"], (label, field)
        m = summary["metrics"]
        assert set(m["ee_rmse_mm"]) == {"x", "y", "z"} and len(m["p99_torque_rate_per_joint_nm_per_s"]) == 7
        assert (m["p99_torque_rate_nm_per_s"] <= m["max_torque_rate_after_ramp_nm_per_s"]
                <= m["max_torque_rate_nm_per_s"])
        assert m["tables"]["plant"]["preset"] == "hardware" and m["tables"]["plant"]["control_rate_hz"] == 1000.0
        assert m["tables"]["law"]["kind"] == m["law"] and m["robot_gravity_compensation"] is True
        if m["law"] == "sampled-data":
            assert m["tables"]["law"]["assumed_delay_ticks"] == 1 and m["tables"]["law"]["axes"]
        assert (out / label / "trace.parquet").is_file()
    report = (out / "report.md").read_text()
    assert "| original | sampled-data |" in report and "paper 5.6 / 4.6 / 6.1" in report
    assert "### The sampled-data law, rule = antagonist" in report and "a_loop" in report
    assert (out / "torque_rates.png").stat().st_size > 10_000


def test_the_sampled_data_law_calms_the_command(short_grid):
    _, _, result = short_grid
    for rule in ("original", "antagonist"):
        papers = result.metrics[f"{rule}-papers-gcomp"]
        sampled = result.metrics[f"{rule}-sampled-data-gcomp"]
        assert sampled["p99_torque_rate_nm_per_s"] < papers["p99_torque_rate_nm_per_s"], rule
        assert sampled["stable"], rule


def test_tracking_metrics_read_the_true_state(tmp_path):
    """With link lengths x 1.05 in the controller's model the belief and the truth part; the
    reported RMSE is the truth's, recomputed here from MuJoCo's site."""
    config = registry.resolve("figure8", {"run.duration_s": 1.5, "run.rules": ["antagonist"],
                                          "model_error.lengths": 1.05, "law.hold_period_s": 0.001})
    metrics = registry.get("figure8").run(config, tmp_path, False).metrics["antagonist"]
    trace = read_trace(tmp_path / "antagonist" / "trace.parquet")
    world = World(models.path("kuka_lwr4"))
    data = mujoco.MjData(world.model)
    site = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE, "flange")
    truth = np.empty((len(trace), 3))
    for k, q in enumerate(trace["q"]):
        data.qpos[:] = q
        mujoco.mj_kinematics(world.model, data)
        truth[k] = data.site_xpos[site]
    reference = trace["task.end_effector.target_position"]
    measured = trace["time"] >= config["run"]["ramp_s"]
    rmse = np.sqrt(np.mean((reference - truth)[measured] ** 2, axis=0)) * 1e3
    assert [metrics["ee_rmse_mm"][axis] for axis in "xyz"] == pytest.approx(rmse, abs=2e-3)
    belief = np.array([metrics["ee_rmse_belief_mm"][axis] for axis in "xyz"])
    assert np.abs(belief - rmse).max() > 5.0, "a 5 % longer model believes the flange elsewhere"


def test_energy_balance_closes_with_the_arms_gravity_compensation(tmp_path):
    """Noise-free sensors with a tick of delay, the sampled-data law without a rest band (whose
    exits mid-convergence may raise the storage, docs/theory.md): the balance (kinetic + the
    storage of the true error, no gravity potential) stays within its tolerance."""
    config = registry.resolve("figure8-hardware", {"run.duration_s": 3.0, "run.rules": ["antagonist"],
                                                   "grid.laws": ["sampled-data"],
                                                   "grid.robot_gravity_compensation": [True], "grid.obstacle": False,
                                                   "plant.position_noise": 0.0, "plant.velocity_noise": 0.0,
                                                   "law.rest_band": 0.0})
    metrics = registry.get("figure8-hardware").run(config, tmp_path, False, workers=1).metrics
    run = metrics["antagonist-sampled-data-gcomp"]
    assert run["energy_bounded"], (run["energy_excess_j"], run["energy_tolerance_j"])
    assert run["energy_tolerance_j"] < 0.01, "the gravity potential does not widen the tolerance"
