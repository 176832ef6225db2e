"""Any arm: the new law on every arm of ``any_arm.toml`` (packaged models, example-robot-data's
arms, or files), with gains designed for each: ``figure8-hardware`` with the arm's own gravity
compensation, judged by the goals of a real 1 kHz torque interface, and the quick fault suite
behind the output stage. One row per arm; an arm the design or the path cannot be made for is
refused with the reason, and the other arms go on."""

from __future__ import annotations

from pathlib import Path

from agonist.app.experiment import RunResult, register, registered
from agonist.app.outputs import write_text
from agonist.app.studies import faults, hardware
from agonist.errors import ConfigError, UnreachableTargetError

#: figure8-hardware's grid for every arm: the sampled-data law, the arm's compensation on, no obstacle.
FIGURE8 = {"grid.laws": ["sampled-data"], "grid.robot_gravity_compensation": [True], "grid.obstacle": False}


def overrides(config: dict, arm: dict) -> dict:
    """The dotted overrides of one arm: the arm, its frames found, its scale, the new law."""
    law = config["new_law"]
    changes = {"run.robot": arm["name"], "end_effector.frame": "auto", "elbow.frame": "auto",
               "run.rules": [law["rule"]], "law.kind": "sampled-data",
               "law.max_torque_rate_nm_per_s": law["max_torque_rate_nm_per_s"],
               "law.passivity_damping": law["passivity_damping"],
               "gains.design": law["gains"],
               "run.duration_s": law["duration_s"]}
    if arm["scale"] != "auto":
        changes["trajectory.scale"] = arm["scale"]
    return changes


def run_arm(config: dict, arm: dict, out_dir: Path, workers: int) -> dict:
    """Both experiments on one arm; {"arm", "figure8" (its metrics), "faults" (passed, total,
    fails)} or {"arm", "refused": reason}."""
    experiments = registered()
    changes = overrides(config, arm)
    try:
        figure8 = experiments["figure8-hardware"].resolve({**changes, **FIGURE8}, f"arms[{arm['name']!r}]")
        f8 = hardware.run("figure8-hardware", figure8, out_dir / arm["name"] / "figure8-hardware", workers=workers)
        suite = experiments["faults"].resolve(changes, f"arms[{arm['name']!r}]")
        quick = faults.run("faults", suite, out_dir / arm["name"] / "faults", workers=workers, quick=True)
    except (ConfigError, UnreachableTargetError) as error:
        return {"arm": arm["name"], "refused": str(error)}
    metrics = next(iter(f8.metrics.values()))
    runs = list(quick.metrics.values())
    return {"arm": arm["name"], "figure8": metrics,
            "faults": {"passed": sum(bool(run.get("passed")) for run in runs), "total": len(runs),
                       "fails": {run["fault"]: run["verdict"] for run in runs if not run.get("passed")}}}


def run(name: str, config: dict, out_dir: Path, progress: bool = False, workers: int = 2, **_options) -> RunResult:
    """Every arm in turn (each experiment on ``workers`` processes); an interrupted run keeps the
    arms that finished."""
    rows, interrupted = [], False
    try:
        for arm in config["arms"]:
            rows.append(run_arm(config, arm, Path(out_dir), workers))
            if progress:
                print(f"{arm['name']}: done", flush=True)
    except KeyboardInterrupt:
        interrupted = True
    text = report(name, rows, interrupted)
    write_text(Path(out_dir) / "report.md", text)
    return RunResult({row["arm"]: row for row in rows} or {"interrupted": {"interrupted": True}}, text,
                     [Path(out_dir) / "report.md"])


def report(name: str, rows: list, interrupted: bool) -> str:
    """One row per arm: figure8-hardware's RMSE, torque rates, energy and goals, and the quick
    fault suite's passes."""
    lines = [f"## {name}", "",
             "The new law (the continuous rule, the rate bound at 1000 N m/s, the reference governor, gains designed "
             "for each arm) on each arm: figure8-hardware with the arm's own gravity compensation, and the quick "
             "fault suite behind the output stage (the fault-free run, the frozen state, the NaN burst, the target "
             "step, 3 ticks of delay). Goals: RMSE at or below paper 000's 5.6 / 4.6 / 6.1 mm, max rate <= 1000 and "
             "p99 <= 300 N m/s after the ramp, energy bounded, stable. Predicted: the design's quasi-static RMSE "
             "(docs/theory.md, \"What an arm can track\"); an arm it says cannot meet the goals is refused before "
             "the run, with the reason.", "",
             "| arm | EE RMSE x / y / z [mm] | predicted [mm] | max rate [N m/s] | p99 rate [N m/s] "
             "| energy excess [J] | stable | goals | quick faults passed | fails |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if "refused" in row:
            lines.append(f"| {row['arm']} | refused: {row['refused']} | | | | | | | | |")
            continue
        m, suite = row["figure8"], row["faults"]
        rmse = " / ".join(f"{m['ee_rmse_mm'][axis]:.2f}" for axis in "xyz")
        tracking = (m.get("gain_design") or {}).get("tracking")
        predicted = " / ".join(f"{value:.2f}" for value in tracking["rmse_mm"]) if tracking else "-"
        fails = "; ".join(f"{fault}: {faults.short_reason(verdict)}" for fault, verdict in suite["fails"].items())
        lines.append(f"| {row['arm']} | {rmse} | {predicted} | {m['max_torque_rate_after_ramp_nm_per_s']:.0f} "
                     f"| {m['p99_torque_rate_nm_per_s']:.0f} | {m['energy_excess_j']:.2g} "
                     f"| {'yes' if m['stable'] else 'NO'} | {hardware.goal_cells(m)} "
                     f"| {suite['passed']} of {suite['total']} | {fails or '-'} |")
    if interrupted:
        lines += ["", "**Interrupted** (Ctrl-C): the table covers only the arms that finished."]
    return "\n".join(lines) + "\n"


register("any-arm", "the new law with designed gains on every arm: figure8-hardware and the quick fault suite",
         "any_arm")(lambda config, out_dir, progress=False, workers=2, **_options: run(
             "any-arm", config, out_dir, progress, workers))
