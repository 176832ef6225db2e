"""The figure-of-8 of paper 000 on the hardware-faithful plant: both convergence rules x the
papers' law and the sampled-data law x the arm's own gravity compensation on and off, plus the
unsensed obstacle with the compensation on; model-free, Table 1's K_0, x_0, F_max and S. Each
run writes its own folder (trace.parquet, summary.json, figures); the report puts the runs side
by side with the paper's numbers and the goals a real 1 kHz torque interface sets."""

from __future__ import annotations

import copy
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import nullcontext
from multiprocessing import get_context
from pathlib import Path
from typing import Optional

from agonist.app.config import packaged
from agonist.app.experiment import RunResult, register
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import LAW_KINDS, plant_from
from agonist.app.outputs import write_text
from agonist.app.progress import RUNS, ProgressBar
from agonist.app.runs import write_run
from agonist.app.studies import paper000
from agonist.errors import ConfigError

#: What a real arm's torque interface asks (libfranka refuses more than 1000 N m/s).
GOALS = {"max_torque_rate_after_ramp_nm_per_s": 1000.0, "p99_torque_rate_nm_per_s": 300.0}


def cases(config: dict) -> list:
    """(rule, law, robot gravity compensation, obstacle, a_max) of every run of the grid; a_max
    ("auto" or a number) is swept under the sampled-data law only."""
    grid = config["grid"]
    for law in grid["laws"]:
        if law not in LAW_KINDS:
            raise ConfigError(f"grid.laws: each must be one of {LAW_KINDS}, got '{law}'")
    for value in grid["a_max"]:
        if value != "auto" and not (isinstance(value, (int, float)) and value > 0):
            raise ConfigError(f"grid.a_max: each must be \"auto\" or a number > 0, got {value!r}")

    def gains(law):
        return grid["a_max"] if law == "sampled-data" else [config["law"]["a_max"]]

    found = [(rule, law, bool(compensated), False, gain) for compensated in grid["robot_gravity_compensation"]
             for law in grid["laws"] for gain in gains(law) for rule in config["run"]["rules"]]
    if grid["obstacle"] and config["run"]["robot"] == arm_on_path.PAPER_ARM:  # the box sits under the LWR's forearm
        found += [(rule, law, True, True, gain) for law in grid["laws"] for gain in gains(law)
                  for rule in config["run"]["rules"]]
    if not found:
        raise ConfigError("grid: no runs (grid.laws, grid.robot_gravity_compensation and run.rules are empty)")
    return found


def label(case) -> str:
    rule, law, compensated, obstacle, gain = case
    swept = f"-a{gain:g}" if law == "sampled-data" and gain != "auto" else ""
    return f"{rule}-{law}{swept}-{'gcomp' if compensated else 'no-gcomp'}{'-obstacle' if obstacle else ''}"


def case_config(config: dict, case) -> dict:
    """The configuration of one run of the grid."""
    rule, law, compensated, obstacle, gain = case
    variant = copy.deepcopy(config)
    variant["run"]["rules"] = [rule]
    variant["law"]["kind"] = law
    variant["law"]["a_max"] = gain
    variant["plant"]["robot_gravity_compensation"] = compensated
    variant["obstacles"] = packaged("figure8_obstacle")["obstacles"] if obstacle else []
    return variant


#: Frames per second of a grid's videos (half a single run's: a grid renders one per run).
GRID_VIDEO_FPS = 15


def _run_case(name: str, config: dict, plan_, case, out_dir: str, video: bool = False) -> tuple:
    """One run of the grid (a worker's job): simulate, measure, write (with ``video`` its MP4);
    returns (case, metrics, law table or "", files)."""
    from agonist.app.reports import figures

    variant = case_config(config, case)
    result = arm_on_path.simulate_rule(variant, plan_, case[0])
    metrics = arm_on_path.measure(variant, plan_, result)
    directory = Path(out_dir) / label(case)
    files = [write_run(directory, result.trace, {"experiment": name, **variant}, metrics)]
    files += figures.arm_figures(directory, result.trace, plan_, variant)
    if video:
        files.append(arm_on_path.write_video(directory, result, plan_, variant, fps=GRID_VIDEO_FPS))
    law_table = result.law_report.table() if result.law_report is not None else ""
    return case, metrics, law_table, [str(f) for f in files]


def run(name: str, config: dict, out_dir: Path, progress: bool = False, workers: int = 2, video: bool = False,
        **_options) -> RunResult:
    """Plans once, runs the grid on ``workers`` processes (with ``video`` an MP4 of each run),
    writes the report and the torque-rate figure. An interrupted grid keeps the runs that finished."""
    from agonist.app.reports import figures

    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    grid = cases(config)
    config, plan_ = arm_on_path.plan_arm(config)
    refusal = predicted_miss(config, plan_, grid)
    if refusal:
        raise ConfigError(refusal)
    if progress and "sampled-data" in config["grid"]["laws"]:
        first = (config["run"]["rules"][0], "sampled-data", True, False, config["grid"]["a_max"][0])
        sized = case_config(config, first)
        print(arm_on_path.size_law(sized, plan_).table(), flush=True)
    results, law_tables, files = {}, {}, []
    interrupted = False
    context = get_context("spawn")
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(grid)), mp_context=context) as pool, \
                (ProgressBar(desc=name, **RUNS) if progress else nullcontext()) as bar:
            futures = [pool.submit(_run_case, name, config, plan_, case, str(out_dir), video) for case in grid]
            for future in as_completed(futures):
                case, metrics, law_table, written = future.result()
                results[label(case)] = metrics
                files += [Path(f) for f in written]
                if law_table:
                    law_tables.setdefault(case[0], law_table)
                if bar is not None:
                    bar(len(results), len(grid))
    except KeyboardInterrupt:
        interrupted = True
    ordered = {label(case): results[label(case)] for case in grid if label(case) in results}
    if interrupted:
        for metrics in ordered.values():
            metrics["interrupted"] = True
    text = report(name, config, ordered, law_tables)
    if ordered:
        files.append(figures.torque_rate_figure(out_dir / "torque_rates.png", ordered))
    if any(gain != "auto" for gain in config["grid"]["a_max"]):
        files.append(figures.max_gain_curve(out_dir / "a_max_sweep.png", ordered))
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult(ordered or {"interrupted": {"interrupted": True}}, text, files)


def predicted_miss(config: dict, plan_: arm_on_path.Plan, grid: list) -> Optional[str]:
    """Why designed gains cannot track at the paper's RMSE on this arm, from the design's
    quasi-static prediction (docs/theory.md, "What an arm can track"); None where they can, the
    gains are the table's, ``gains.refuse_infeasible`` is false, or no run of the grid is judged
    on its RMSE (every run has the obstacle)."""
    tracking = (plan_.design or {}).get("tracking")
    if not tracking or not config["gains"]["refuse_infeasible"] or all(case[3] for case in grid):
        return None
    paper = paper000.PAPER_RMSE_MM["free"]
    missed = [f"{axis} {tracking['rmse_mm'][i]:.3g} mm (paper {paper[i]:g})" for i, axis in enumerate("xyz")
              if tracking["rmse_mm"][i] > paper[i]]
    if not missed:
        return None
    stiffness = config["end_effector"]["translation"]["stiffness"]
    return (f"gains.design = \"auto\" on {config['run']['robot']}: the designed end-effector (K_0 = {stiffness:.4g} "
            f"N/m) carries the path's inertial load with a predicted RMSE (quasi-static) above the paper's: "
            f"{', '.join(missed)}; the run cannot meet its goal (gains.refuse_infeasible = false runs it anyway)")


def goal_cells(metrics: dict) -> str:
    """Which of the real arm's goals a run meets (with the robot's compensation: tracking at the
    paper's RMSE, max rate <= 1000, p99 <= 300, energy bounded, stable; without: RMSE and max)."""
    paper = paper000.PAPER_RMSE_MM["free"]
    checks = {"max rate": metrics["max_torque_rate_after_ramp_nm_per_s"]
              <= GOALS["max_torque_rate_after_ramp_nm_per_s"], "stable": metrics["stable"]}
    if not metrics["obstacle"]:
        checks["RMSE"] = all(metrics["ee_rmse_mm"][axis] <= paper[i] for i, axis in enumerate("xyz"))
    if metrics["robot_gravity_compensation"] and not metrics["obstacle"]:
        checks["p99"] = metrics["p99_torque_rate_nm_per_s"] <= GOALS["p99_torque_rate_nm_per_s"]
        checks["energy"] = metrics["energy_bounded"]
    failed = [goal for goal, ok in checks.items() if not ok]
    return "all met" if not failed else "misses " + ", ".join(failed)


def report(name: str, config: dict, results: dict, law_tables: dict) -> str:
    """The runs side by side with the paper's numbers and the goals, then the law's sizing."""
    plant = plant_from(config["plant"])
    rate, timestep = plant.timing(config["run"]["rate_hz"])
    paper = paper000.PAPER_RMSE_MM["free"]
    lines = [f"## {name}", "", *(arm_on_path.arm_lines(config, next(iter(results.values()))) if results else []),
             f"Plant: {plant.preset} preset, control at {rate:.6g} Hz (period {1e3 / rate:.6g} ms), physics "
             f"{timestep * 1e3:g} ms, delay {plant.delay_ticks} tick(s), noise {plant.position_noise:g} rad / "
             f"{plant.velocity_noise:g} rad/s, torque saturation at the actuators; model-free controller. Torque rates "
             f"are the command's, after the {config['run']['ramp_s']:g} s ramp; refused = ticks above "
             f"{plant.refused_torque_rate:g} N m/s (counted, not limited).", "",
             f"| rule | law | a_max | arm's g comp. | obstacle | EE RMSE x / y / z [mm] (paper {paper[0]} / "
             f"{paper[1]} / {paper[2]}) | max rate [N m/s] | p99 rate [N m/s] | refused ticks | torques within "
             f"limits | energy bounded | stable | goals |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for metrics in results.values():
        if "ee_rmse_mm" not in metrics:
            continue
        rmse = " / ".join(f"{metrics['ee_rmse_mm'][axis]:.2f}" for axis in "xyz")
        gain = metrics["tables"]["law"]["a_max"] if metrics["law"] == "sampled-data" else "-"
        compensated = "on" if metrics["robot_gravity_compensation"] else "off"
        lines.append(f"| {metrics['rule']} | {metrics['law']} | {gain} | {compensated} "
                     f"| {'yes' if metrics['obstacle'] else 'no'} | {rmse} "
                     f"| {metrics['max_torque_rate_after_ramp_nm_per_s']:.0f} "
                     f"| {metrics['p99_torque_rate_nm_per_s']:.0f} "
                     f"| {metrics['refused_ticks_after_ramp']} "
                     f"| {arm_on_path.verdict(metrics, 'torque_within_limits')} "
                     f"| {arm_on_path.verdict(metrics, 'energy_bounded')} ({metrics['energy_excess_j']:.2g} J) "
                     f"| {arm_on_path.verdict(metrics, 'stable')} | {goal_cells(metrics)} |")
    lines += ["", "Goals: with the arm's compensation, RMSE at or below the paper's, max rate <= 1000 and p99 <= 300 "
              "N m/s, energy bounded, stable (the obstacle: max rate and stable); without it, RMSE and max rate.", "",
              "Phase switches after the ramp, per axis (end-effector x y z rx ry rz; elbow x y z): switches per "
              "second, the largest K_c converged with [N/m; N m/rad], and the storage the switches back to divergence "
              "created in the controller's own accounting, summed over the convergences from beyond x_0 [mJ].", "",
              "| run | EE switches/s | elbow switches/s | EE max K_c (x y z) | EE exit energy above x_0 [mJ] |",
              "|---|---|---|---|---|"]
    for name, metrics in results.items():
        if "phases" not in metrics:
            continue
        ee, elbow = metrics["phases"]["end_effector"], metrics["phases"].get("elbow")
        lines.append(f"| {name} | {' '.join(f'{v:.0f}' for v in ee['switches_per_s'])} "
                     f"| {' '.join(f'{v:.0f}' for v in elbow['switches_per_s']) if elbow else 'no elbow task'} "
                     f"| {' '.join(f'{v:.3g}' for v in ee['convergence_stiffness_max'][:3])} "
                     f"| {sum(ee['exit_energy_above_x0_j']) * 1e3:.3g} |")
    lines.append("")
    for rule, table in sorted(law_tables.items()):
        lines += [f"### The sampled-data law, rule = {rule}", "", table]
    return "\n".join(lines) + "\n" + arm_on_path.interruption_note(results)


register("figure8-hardware", "paper 000's figure-of-8 on the hardware-faithful plant: rules x laws x the arm's "
         "gravity compensation, and the obstacle", "figure8_hardware", videos=True)(
    lambda config, out_dir, progress=False, workers=2, video=False, **_options: run(
        "figure8-hardware", config, out_dir, progress, workers, video))
