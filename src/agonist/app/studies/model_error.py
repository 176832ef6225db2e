"""The model-error study (paper 002's hypothesis, left open there): is nullspace projection the
more sensitive to the controller's model error than superposition?

Both compositions need the kinematics (J and the task errors use the link lengths and the tool
offset); projection also builds its nullspace from the weighting (W = M(q) needs the mass
matrix); the crank's gravity compensation uses the model for every composition. The study runs
paper 002's crank (:mod:`agonist.app.studies.paper002`: 1-D and 4-D nullspace, constraint off
and on) and paper 000's figure-of-8 on the hardware-faithful plant
(:mod:`agonist.app.harness.arm_on_path`, the superimposed FICs, model-free: the model enters only
through the kinematics, the planning and the sampled-data law's sizing) with one factor of the
controller's model wrong at a time:

- masses: the model's link masses and rotational inertias x a factor (``Robot.scaled``);
- lengths: its link offsets, centres of mass and frame placements x a factor;
- tool offset o [m]: the controller believes the tool point o further along the flange's z
  than it truly is. On the crank the true U-joint centre is ``run.tool_offset_m`` beyond the
  flange and the controller's task point ``run.tool_offset_m + o``; on the figure-of-8 the
  controller's point is the end-effector task's (the flange's origin) and the true tool point is
  o short of it (at -o along the flange's z).

The references are planned with the controller's (wrong) model, as on a real robot: the crank's
circle about where the model puts the hand at q0, the figure-of-8's posture track by the
postural optimisation on the believed model. Every tracking metric is taken on the simulator's
true state (the crank's true hand radius and the handle's force; the figure-of-8's true tool
point against the planned path); the controller's belief is reported beside it.

The figure-of-8 runs the hardware plant (1 kHz, a tick of delay, encoder noise, the arm's own
gravity compensation) because it is the faithful one: a model error shows there as on a real
arm, not hidden by the papers' idealised plant.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agonist.app.config import flatten
from agonist.app.experiment import RunResult, SweepPoint, configuration, register
from agonist.app.harness import arm_on_path
from agonist.app.outputs import write_json, write_text
from agonist.app.studies import paper002
from agonist.arm import models
from agonist.arm.robot import Robot

NAME = "model-error"
#: The controller's true model (no factor wrong).
TRUE_MODEL = {"masses": 1.0, "lengths": 1.0, "tool_offset_m": 0.0}
FIGURE8 = "figure-8 (hardware plant)"


def error_levels(config: dict) -> list:
    """(label, model_error table) of every wrong model of the ``[errors]`` table, one factor at a
    time, after the true model ``"none"``."""
    errors = config["errors"]
    levels = [(error_label(TRUE_MODEL), dict(TRUE_MODEL))]
    for key, values in (("masses", errors["masses"]), ("lengths", errors["lengths"]),
                        ("tool_offset_m", errors["tool_offsets_m"])):
        for value in values:
            model = {**TRUE_MODEL, key: float(value)}
            levels.append((error_label(model), model))
    return levels


def error_label(model_error: dict) -> str:
    """``"none"``, or the wrong factors: ``"masses x1.3"``, ``"lengths x0.95"``, ``"tool +10 mm"``."""
    parts = [f"{key} x{model_error[key]:g}" for key in ("masses", "lengths") if model_error[key] != 1.0]
    if model_error["tool_offset_m"] != 0.0:
        parts.append(f"tool {model_error['tool_offset_m'] * 1e3:+g} mm")
    return ", ".join(parts) or "none"


def crank_config(config: dict) -> dict:
    """The crank configuration (crank.toml) of the study's [case] and [model_error]."""
    case = config["case"]
    return configuration("crank", {
        "run": {"revolutions": config["study"]["crank_revolutions"]},
        "case": {key: case[key] for key in ("composition", "nullspace", "condition", "constrained", "trial")},
        "model_error": dict(config["model_error"])}, NAME)


def figure8_config(config: dict) -> dict:
    """The figure-of-8 configuration (figure8_hardware.toml) of the study's [case] and the
    masses and lengths of its [model_error] (the tool offset is the study's, see the module)."""
    study, model_error = config["study"], config["model_error"]
    return configuration("figure8_hardware", {
        "run": {"rules": [study["figure8_rule"]], "seed": config["case"]["trial"],
                "duration_s": study["figure8_duration_s"]},
        "model_error": {"lengths": model_error["lengths"], "masses": model_error["masses"]}}, NAME)


def believed_robot(config: dict) -> Robot:
    """The controller's model of a paper-000 configuration: the arm scaled by its [model_error]."""
    model_error = config["model_error"]
    return Robot.from_mjcf(models.resolve(config["run"]["robot"])).scaled(model_error["lengths"], model_error["masses"])


def setting(config: dict) -> tuple:
    """(the run's setting, the unit of its RMSE): a crank's nullspace and constraint, or the figure-of-8."""
    case = config["case"]
    if case["plant"] == "figure8":
        return FIGURE8, "mm"
    constrained = case["constrained"]
    return f"crank, {case['nullspace']}-D, {'constrained' if constrained else 'free'}", "N" if constrained else "mm"


def point(config: dict) -> dict:
    """One run's metrics on the true state: ``rmse`` (the crank's radial RMSE [mm] free or its
    normal-force RMSE [N] constrained; the figure-of-8's 3-D RMSE of the true tool point [mm]),
    ``rmse_belief`` (the controller's own, NaN where it has none), the setting, the error's
    label, and the plant's own metrics."""
    name, unit = setting(config)
    labels = {"setting": name, "unit": unit, "plant": config["case"]["plant"], "error": error_label(
        config["model_error"])}
    if config["case"]["plant"] == "figure8":
        return {**labels, "composition": "fic", **figure8_metrics(config)}
    metrics = paper002.point(crank_config(config))
    constrained = config["case"]["constrained"]
    return {**labels, **metrics, "rmse": metrics["normal_force_rmse_n" if constrained else "radial_rmse_mm"],
            "rmse_belief": float("nan") if constrained else metrics["radial_rmse_belief_mm"]}


def figure8_metrics(config: dict) -> dict:
    """One figure-of-8 run planned and controlled with the believed model: the true tool point's
    RMSE per axis and in 3-D [mm] against the planned path over the measured window, the
    belief's 3-D RMSE, and paper 000's stability, torque-rate and energy verdicts."""
    variant = figure8_config(config)
    plan_ = arm_on_path.plan(variant, believed_robot(variant))
    result = arm_on_path.simulate_rule(variant, plan_, variant["run"]["rules"][0])
    measured = arm_on_path.measure(variant, plan_, result)
    task = result.tasks["end_effector"]
    controlled = np.zeros(3) if task.offset is None else np.asarray(task.offset)
    tool = controlled - np.array([0.0, 0.0, config["model_error"]["tool_offset_m"]])
    trace = result.trace
    positions = result.world.frame_poses(task.frame, trace["q"], tool)[0]
    window = plan_.measured[:len(trace)]
    error = plan_.references[task.frame].positions[:len(trace)][window] - positions[window]
    per_axis = np.sqrt(np.mean(error**2, axis=0)) * 1e3
    belief = np.array([measured["ee_rmse_belief_mm"][axis] for axis in "xyz"])
    return {"rmse": float(np.linalg.norm(per_axis)), "rmse_belief": float(np.linalg.norm(belief)),
            **{f"rmse_{axis}_mm": float(value) for axis, value in zip("xyz", per_axis)},
            "stable": measured["stable"], "energy_bounded": measured["energy_bounded"],
            "max_torque_rate_after_ramp_nm_per_s": measured["max_torque_rate_after_ramp_nm_per_s"],
            "finite": bool(np.all(np.isfinite(trace["q"]))), "interrupted": measured["interrupted"]}


def grid(config: dict, quick: bool = False) -> list:
    """The sweep's points as dotted overrides: every crank composition x nullspace x constraint
    x error x trial, then (with ``study.figure8``) the figure-of-8 x error x trial."""
    sweep = config["sweep"]
    compositions = sweep["quick_compositions"] if quick else sweep["compositions"]
    condition = sweep["quick_condition" if quick else "condition"]
    trials = range(sweep["quick_trials"] if quick else sweep["trials"])
    errors = [{f"model_error.{key}": value for key, value in model.items()} for _label, model in error_levels(config)]
    points = [{"case.plant": "crank", "case.composition": composition, "case.nullspace": nullspace,
               "case.condition": condition, "case.constrained": constrained, **error, "case.trial": trial}
              for composition in compositions for nullspace in sweep["nullspaces"]
              for constrained in sweep["constrained"] for error in errors for trial in trials]
    if config["study"]["figure8"]:
        points += [{"case.plant": "figure8", "case.composition": "fic", **error, "case.trial": trial}
                   for error in errors for trial in trials]
    return points


def run(config: dict, out_dir: Path, progress: bool = False, quick: bool = False, workers: int = 2,
        backend: str = "local", address=None) -> RunResult:
    """The sweep, its statistics (:func:`agonist.app.analysis.statistics.model_error_statistics`),
    the figure and the report."""
    from agonist.app.analysis.statistics import model_error_statistics
    from agonist.app.reports import figures

    # every setting but the grid's own travels with each point (command-line overrides reach the workers)
    base = {key: value for key, value in flatten(config).items()
            if not key.startswith(("sweep.", "case.", "model_error."))}
    points = [{**base, **p} for p in grid(config, quick)]
    results = SweepPoint(NAME, "model_error", point).sweep(points, out_dir, workers=workers, backend=backend,
                                                           address=address, progress=progress)
    errors = [label for label, _model in error_levels(config)]
    statistics = model_error_statistics(results, errors)
    write_json(out_dir / "statistics.json", statistics.as_dict(), "not estimable from these trials")
    compositions = list(dict.fromkeys([*config["sweep"]["compositions"], "fic"]))
    files = [out_dir / "results.parquet", out_dir / "statistics.json"]
    files += figures.model_error_figures(out_dir, results, errors, compositions)
    text = report(results, statistics, compositions)
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    summary = {**statistics.summary, "interrupted": bool(results["interrupted"].any())}
    return RunResult({"statistics": summary, "conclusion": statistics.conclusion}, text, files)


def report(results, statistics, compositions: list) -> str:
    """Per setting: the mean RMSE on the true state per error x composition (the belief's in
    parentheses where the controller has one), each composition's sensitivity, the ANOVA of
    composition x error with partial eta squared; then the verdict on paper 002's hypothesis."""
    lines = ["## model-error (paper 002's hypothesis)", "",
             "RMSE on the simulator's true state (the controller's belief in parentheses), mean over trials; one "
             "factor of the controller's model wrong at a time, the references planned with that wrong model. "
             "A tool error of o: the controller believes the tool point o further along the flange's z than it is. "
             "Sensitivity: the mean over the wrong models of |RMSE(error) - RMSE(none)|. The trials differ only by "
             "seeded start perturbations and sensor noise, so the spread within a cell is tiny and every ANOVA's F is "
             "huge and its p tiny: read the effect sizes (eta^2, the share of all the variance).", ""]
    beliefs = results.pivot_table(index=["setting", "error"], columns="composition", values="rmse_belief",
                                  aggfunc="mean")
    for entry in statistics.settings:
        unit, means = entry["unit"], entry["means"]
        names = [c for c in compositions if c in next(iter(means.values()))]
        lines += [f"### {entry['setting']}: RMSE [{unit}]", "", "| model error | " + " | ".join(names) + " |",
                  "|---|" + "---|" * len(names)]
        for error, row in means.items():
            cells = []
            for name in names:
                belief = beliefs.get(name, {}).get((entry["setting"], error), float("nan"))
                cells.append(f"{row[name]:.2f}" + ("" if not np.isfinite(belief) else f" ({belief:.2f})"))
            lines.append(f"| {error} | " + " | ".join(cells) + " |")
        if entry["sensitivity"]:
            lines.append("| **sensitivity** | " + " | ".join(f"**{entry['sensitivity'][n]:.2f}**" for n in names)
                         + " |")
            lines += [f"| sensitivity to {kind} | " + " | ".join(f"{values[n]:.2f}" for n in names) + " |"
                      for kind, values in entry["sensitivity_by_kind"].items()]
        lines.append("")
        if entry["anova"]:
            residual = next((row["df"] for row in entry["anova"] if row["source"] == "Residual"), float("nan"))
            lines += ["| source | F | df | p | eta^2 | partial eta^2 |", "|---|---|---|---|---|---|"]
            lines += [f"| {row['source']} | {row['F']:.3g} | ({row['df']:.0f}, {residual:.0f}) | {row['p']:.3g} | "
                      f"{row['eta_sq']:.3f} | {row['eta_sq_partial']:.3f} |" for row in entry["anova"]
                      if row["source"] != "Residual"]
            lines.append("")
    lines += ["### paper 002's hypothesis", ""] + [f"- {sentence}" for sentence in statistics.conclusion]
    return "\n".join(lines) + "\n"


def _model_error(config: dict, out_dir: Path, progress: bool = False, **options) -> RunResult:
    return run(config, out_dir, progress, **options)


register(NAME, "paper 002's hypothesis: superposition vs projection under the controller's model error, "
         "on the true state", "model_error", point=point)(_model_error)
