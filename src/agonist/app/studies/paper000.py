"""Paper 000 in simulation: the LWR 4+ (or any arm) tracking the figure-of-8 or the straight line,
free, against an unsensed obstacle, or pushed at the elbow (``figure8``, ``figure8-obstacle``,
``line``, ``line-pushes``), each rule run on the shared harness
(:mod:`agonist.app.harness.arm_on_path`), the report beside the paper's numbers."""

from __future__ import annotations

from pathlib import Path

from agonist.app.experiment import RunResult, register
from agonist.app.harness.arm_on_path import (
    arm_lines,
    interruption_note,
    measure,
    plan_arm,
    simulate_rule,
    verdict,
    write_video,
)
from agonist.app.outputs import write_text
from agonist.app.runs import write_run

#: Paper 000's simulation RMSE [mm] (sec. 4), for the report.
PAPER_RMSE_MM = {"free": (5.6, 4.6, 6.1), "obstacle": (13.2, 4.2, 5.5), "hardware line": (6.1, 4.6, 6.7)}


def report(name: str, config: dict, results: dict) -> str:
    """The run's table in Markdown: our RMSE per axis next to the paper's, rules side by side."""
    obstacle = bool(config["obstacles"])
    case = "obstacle" if obstacle else "hardware line" if config["trajectory"]["kind"] == "line" else "free"
    paper = PAPER_RMSE_MM[case]
    lines = [f"## {name}", "", *arm_lines(config, next(iter(results.values()))),
             f"| | paper 000, {case} | " + " | ".join(f"rule = {rule}" for rule in results) + " |",
             "|---|---|" + "---|" * len(results)]
    for i, axis in enumerate("xyz"):
        ours = " | ".join(f"{m['ee_rmse_mm'][axis]:.2f}" for m in results.values())
        lines.append(f"| end-effector RMSE {axis} [mm] | {paper[i]:.1f} | {ours} |")
    rows = [("end-effector max error [mm]", lambda m: f"{m['ee_max_error_mm']:.2f}"),
            ("elbow RMSE x / y / z [mm]", lambda m: " / ".join(f"{m['elbow_rmse_mm'][a]:.1f}" for a in "xyz")
             if m["elbow_rmse_mm"] else "no elbow task"),
            ("max torque rate [N m/s]", lambda m: f"{m['max_torque_rate_nm_per_s']:.0f}"),
            ("max / p99 torque rate after the ramp [N m/s]",
             lambda m: f"{m['max_torque_rate_after_ramp_nm_per_s']:.0f} / {m['p99_torque_rate_nm_per_s']:.0f}"),
            ("torques within limits", lambda m: verdict(m, "torque_within_limits")),
            ("energy bounded (excess [J])", lambda m: f"{verdict(m, 'energy_bounded')} ({m['energy_excess_j']:.3g})"),
            ("stable", lambda m: verdict(m, "stable"))]
    if obstacle:
        rows.append(("contact time [s] (max force [N])",
                     lambda m: f"{m['contact_time_s']:.2f} ({m['max_contact_force_n']:.0f})"))
    for label, cell in rows:
        lines.append(f"| {label} | | " + " | ".join(cell(m) for m in results.values()) + " |")
    return "\n".join(lines) + "\n" + interruption_note(results)


#: The key of RunResult.metrics that marks a run interrupted before any result (or mid-way).
INTERRUPTED = "interrupted"


def run(name: str, config: dict, out_dir: Path, progress: bool = False, video: bool = False) -> RunResult:
    """Plans once, runs each rule, writes each run's figures (and with ``video`` its MP4, the
    end-effector's reference path drawn), then its trace and summary, and the report. Ctrl-C
    while a rule runs or its files are written keeps what was written, writes that rule's summary
    marked interrupted, and a report that says so."""
    from agonist.app.reports import figures

    config, plan_ = plan_arm(config)
    results, files, pending = {}, [], None
    try:
        for rule in config["run"]["rules"]:
            result = simulate_rule(config, plan_, rule, progress)
            metrics = measure(config, plan_, result)
            results[rule] = metrics
            pending = (out_dir / rule, result.trace, {"experiment": name, **config,
                                                      "run": {**config["run"], "rule": rule}}, metrics)
            files += figures.arm_figures(pending[0], result.trace, plan_, config)
            if video:
                files.append(write_video(pending[0], result, plan_, config))
            files.append(write_run(*pending))
            pending = None
            if result.trace.meta["interrupted"]:
                break
    except KeyboardInterrupt:
        for metrics in results.values():
            metrics["interrupted"] = True
        if pending is not None:
            pending[1].meta["interrupted"] = True
            files.append(write_run(*pending))
        results = results or {INTERRUPTED: {INTERRUPTED: True}}
    text = report(name, config, results) if INTERRUPTED not in results else f"## {name}\n" + interruption_note(results)
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult(results, text, files)


def _registered(name: str, description: str, config_name: str):
    register(name, description, config_name, videos=True)(
        lambda config, out_dir, progress=False, video=False, **_options: run(name, config, out_dir, progress, video))


_registered("figure8", "paper 000: LWR 4+ figure-of-8, end-effector and elbow FICs superimposed, model-free", "figure8")
_registered("figure8-obstacle", "paper 000: the figure-of-8 with an unsensed box under the forearm", "figure8_obstacle")
_registered("line", "paper 000: the straight line along y (0.5 m stroke) with the same controller", "line")
_registered("line-pushes", "paper 000: the straight line with seeded random pushes on the elbow", "line_pushes")
