"""The model-error study and the crank's metrics on the true state: the crank's radial error is
the true hand's (checked against MuJoCo's forward kinematics computed here, independently of
the experiment), the references are planned with the controller's wrong model, a tool-offset
error shows as a rigid offset of the true tool point, and a tiny grid through the sweep engine
gives every metric, the composition x error ANOVA and the verdict."""

import mujoco
import numpy as np
import pandas as pd
import pytest

from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.app.studies import model_error, paper002
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.planning import LWR4_FIGURE_EIGHT_ROTATION, FigureEight

SHORT_CRANK = {"run.revolutions": 2, "case.condition": "fast"}


def crank_config(**overrides):
    return registry.resolve("crank", {**SHORT_CRANK, **overrides})


def mujoco_hand(config, q):
    """The true U-joint centre for each q (N x 3 [m]): MuJoCo's flange site plus the true tool offset."""
    model = mujoco.MjModel.from_xml_path(str(models.path(config["run"]["robot"])))
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "flange")
    hands = np.zeros((len(q), 3))
    for k, configuration in enumerate(q):
        data.qpos[:] = configuration
        mujoco.mj_kinematics(model, data)
        hands[k] = data.site_xpos[site] + data.site_xmat[site].reshape(3, 3) @ [0, 0, config["run"]["tool_offset_m"]]
    return hands


def test_crank_metric_is_the_true_hand_not_the_belief():
    config = crank_config(**{"model_error.lengths": 1.05, "case.composition": "mass"})
    trace, origin, measured = paper002.crank_run(config)
    hands = mujoco_hand(config, trace["q"])
    np.testing.assert_allclose(trace["truth.end_effector.position"], hands, atol=1e-9)
    true_radius = np.hypot(hands[:, 0] - origin[0], hands[:, 1] - origin[1])[measured]
    expected = np.sqrt(np.mean((config["task"]["radius_m"] - true_radius) ** 2)) * 1e3
    metrics = paper002.point(config)
    assert metrics["radial_rmse_mm"] == pytest.approx(expected, rel=1e-9)
    belief = trace["task.end_effector.position"][measured]
    assert np.linalg.norm(belief - hands[measured], axis=1).min() > 5e-3, "a 5 % longer model puts the hand elsewhere"
    assert abs(metrics["radial_rmse_mm"] - metrics["radial_rmse_belief_mm"]) > 0.5


def test_crank_true_model_belief_differs_from_truth_only_by_the_encoder_noise():
    """The belief is the model at the measured q (2e-5 rad of encoder noise, about 2e-5 m at the hand)."""
    config = crank_config(**{"case.composition": "identity"})
    metrics = paper002.point(config)
    assert metrics["radial_rmse_mm"] == pytest.approx(metrics["radial_rmse_belief_mm"], abs=0.01)
    noiseless = paper002.point(crank_config(**{"case.composition": "identity", "run.position_noise_rad": 0.0,
                                               "run.velocity_noise_rad_s": 0.0}))
    assert noiseless["radial_rmse_belief_mm"] == pytest.approx(noiseless["radial_rmse_mm"], abs=1e-9)


def test_crank_circle_is_planned_about_the_believed_hand():
    config = crank_config(**{"model_error.lengths": 1.05, "model_error.tool_offset_m": 0.01})
    trace, origin, _ = paper002.crank_run(config)
    believed = Robot.from_mjcf(models.path("kuka_iiwa7")).scaled(1.05, 1.0)
    believed.update(np.deg2rad(config["run"]["q0_deg"]))
    planned = believed.frame_position("flange", [0, 0, config["run"]["tool_offset_m"] + 0.01])
    np.testing.assert_allclose(trace.meta["planned_crank_origin_m"], planned, atol=1e-12)
    np.testing.assert_allclose(origin, mujoco_hand(config, [np.deg2rad(config["run"]["q0_deg"])])[0], atol=1e-9)
    assert np.linalg.norm(planned - origin) > 0.01


def study(**overrides):
    return registry.resolve("model-error", {"study.crank_revolutions": 2, "study.figure8_duration_s": 1.5,
                                            **overrides})


def test_figure8_references_are_planned_with_the_wrong_model():
    variant = model_error.figure8_config(study(**{"model_error.lengths": 1.05}))
    believed = model_error.believed_robot(variant)
    assert variant["model_error"]["lengths"] == 1.05
    plan = arm_on_path.plan(variant, believed)
    path = FigureEight(speed=variant["trajectory"]["speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION,
                       ramp=variant["run"]["ramp_s"]).sample(plan.times)[0]
    frame = variant["end_effector"]["frame"]
    in_belief = []
    for q in plan.track.q:
        believed.update(q)
        in_belief.append(believed.frame_position(frame))
    world = arm_on_path.prepare_rule(variant, plan, "antagonist").world
    in_truth = world.frame_poses(frame, plan.track.q)[0]
    assert np.abs(np.array(in_belief) - path).max() < 2e-3, "the believed model's hand follows the path"
    assert np.linalg.norm(in_truth - path, axis=1).min() > 5e-3, "the true hand does not"


def test_tool_offset_error_is_a_rigid_offset_of_the_true_tool_point():
    """The controller never sees the tool, so both runs are the same run; by Minkowski's
    inequality the tool point's RMSE is within the flange's RMSE of |o|."""
    offset = 0.01
    none = model_error.point(study(**{"case.plant": "figure8", "case.composition": "fic"}))
    tool = model_error.point(study(**{"case.plant": "figure8", "case.composition": "fic",
                                      "model_error.tool_offset_m": offset}))
    assert tool["error"] == "tool +10 mm" and none["error"] == "none"
    assert tool["rmse_belief"] == pytest.approx(none["rmse_belief"], rel=1e-12)
    assert abs(tool["rmse"] - offset * 1e3) <= none["rmse"] + 1e-9


def test_tiny_grid_through_the_sweep_engine(tmp_path):
    config = study(**{"errors.masses": [1.3], "errors.lengths": [1.05], "errors.tool_offsets_m": [0.01],
                      "sweep.nullspaces": [4], "sweep.constrained": [False]})
    result = registry.get("model-error").run(config, tmp_path, quick=True, workers=1)
    results = pd.read_parquet(tmp_path / "results.parquet")
    assert len(results) == len(model_error.grid(config, quick=True)) == 2 * 4 * 2 + 4 * 2
    for metric in ("setting", "unit", "error", "composition", "rmse", "rmse_belief", "radial_rmse_mm",
                   "radial_rmse_belief_mm", "finite", "rmse_x_mm", "stable"):
        assert metric in results, metric
    assert set(results["error"]) == {"none", "masses x1.3", "lengths x1.05", "tool +10 mm"}
    assert results["finite"].all() and np.isfinite(results["rmse"]).all()
    statistics = pd.read_json(tmp_path / "statistics.json", typ="series")
    crank = next(s for s in statistics["settings"] if s["setting"] == "crank, 4-D, free")
    sources = [row["source"] for row in crank["anova"]]
    assert sources == ["composition", "error", "composition:error", "Residual"]
    assert all(0.0 <= row["eta_sq"] <= 1.0 for row in crank["anova"] if row["source"] != "Residual")
    assert set(crank["verdicts"]) == {"mass"}
    figure8 = next(s for s in statistics["settings"] if s["setting"] == model_error.FIGURE8)
    assert [row["source"] for row in figure8["anova"]] == ["error", "Residual"]
    assert "Paper 002's hypothesis that projection (mass)" in result.report
    assert (tmp_path / "model_error_rmse.png").is_file()


def test_bad_study_input_names_the_field():
    with pytest.raises(ValueError, match="case.plant"):
        registry.resolve("model-error", {"case.plant": "moon"})
    with pytest.raises(ValueError, match="errors.masses"):
        registry.resolve("model-error", {"errors.masses": [-1.0]})
