"""The fault suite: paper 000's figure-of-8 on the hardware plant with the output stage on, each
fault of ``faults.toml`` run with both convergence rules and both laws, and judged against the
outcome the configuration states before it runs (docs/theory.md, "The output stage"):

- every run: finite torques, |tau| within the torque limits, the command's rate within the rate
  limit;
- ``ride_through``: no fault latched, the true end-effector RMSE within tracking_factor x the
  fault-free run of the same law and rule + tracking_margin_mm, stable, the output stage acting
  on under ``suite.limiter_budget`` of the ticks, and, unless an external input (a push, an
  obstacle, a moved target) acts, the energy balance's excess at most ``suite.energy_budget_j``;
- ``safe_stop``: the output stage latched the named reason within ``within_s`` of the fault.

Each run writes ``<fault>/<law>/<rule>/summary.json``; the report is one table of fault x law x
rule, pass or fail, with the measured reason of every fail.
"""

from __future__ import annotations

import math
import re
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import nullcontext
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from agonist._core import ConfigError, Sigmoid
from agonist.control import Controller, OutputStage
from agonist.experiments import paper000
from agonist.experiments.experiment import RunResult, merge_overrides, register
from agonist.outputs import write_text
from agonist.progress import RUNS, ProgressBar
from agonist.robot import Robot
from agonist.runs import write_run
from agonist.sim import Trace

#: How far from the stretched posture (every joint at zero: a KUKA straight up, singular) the
#: stretched start is, on every joint [rad].
STRETCHED_OFFSET_RAD = 0.02


def stretched_start(robot: Robot) -> np.ndarray:
    """The "stretched" start [rad]: every joint at zero plus the offset, inside the arm's limits
    (an arm whose zero is outside a range, such as the Panda's fourth joint, starts at that limit)."""
    return np.clip(np.zeros(robot.nq) + STRETCHED_OFFSET_RAD, robot.lower_limits, robot.upper_limits)


def faults(config: dict, quick: bool = False) -> list:
    """The fault tables to run (the fault-free one first), checked."""
    found = list(config["faults"])
    names = [fault.get("name") for fault in found]
    if len(set(names)) != len(names):
        raise ConfigError(f"faults: every fault needs its own name, got {names}")
    if "none" not in names:
        raise ConfigError("faults: needs the fault-free run, a fault named \"none\"")
    for fault in found:
        _check_fault(fault)
    if quick:
        unknown = [name for name in config["suite"]["quick"] if name not in names]
        if unknown:
            raise ConfigError(f"suite.quick: unknown faults {unknown}; faults: {', '.join(names)}")
        found = [fault for fault in found if fault["name"] == "none" or fault["name"] in config["suite"]["quick"]]
    return sorted(found, key=lambda fault: fault["name"] != "none")


def _check_fault(fault: dict) -> None:
    name = fault.get("name")
    owner = f"faults[{name!r}]"
    known = {"name", "set", "expect", "tracking_factor", "tracking_margin_mm", "reason", "within_s"}
    unknown = sorted(set(fault) - known)
    if unknown:
        raise ConfigError(f"{owner}: unknown fields {unknown}; fields: {', '.join(sorted(known))}")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"faults: each fault needs a name, got {name!r}")
    expect = fault.get("expect")
    if expect == "ride_through":
        for field, low in (("tracking_factor", 1.0), ("tracking_margin_mm", 0.0)):
            value = fault.get(field, low)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (low <= value < math.inf):
                raise ConfigError(f"{owner}: {field} must be a number >= {low:g}, got {value!r}")
    elif expect == "safe_stop":
        reason, within = fault.get("reason"), fault.get("within_s")
        if not isinstance(reason, str) or not reason:
            raise ConfigError(f"{owner}: a safe stop needs the reason it expects (a FaultReason name)")
        if isinstance(within, bool) or not isinstance(within, (int, float)) or not 0 < within <= 10:
            raise ConfigError(f"{owner}: within_s must be a number in (0, 10] s, got {within!r}")
    else:
        raise ConfigError(f"{owner}: expect must be \"ride_through\" or \"safe_stop\", got {expect!r}")


def cases(config: dict, quick: bool = False) -> list:
    """(fault, law, rule) of every run: --quick runs the quick faults with the first rule only."""
    rules = config["run"]["rules"][:1] if quick else config["run"]["rules"]
    return [(fault, law, rule) for fault in faults(config, quick) for law in config["suite"]["laws"] for rule in rules]


def case_config(config: dict, fault: dict, law: str, rule: str) -> dict:
    """The configuration of one run: the fault's `set`, the law and the rule, checked."""
    base = {key: value for key, value in config.items() if key not in ("faults", "suite")}
    overrides = {**fault.get("set", {}), "law.kind": law, "run.rules": [rule]}
    return merge_overrides(base, overrides, f"faults[{fault['name']!r}].set")


def folder(fault: dict, law: str, rule: str) -> str:
    """``<fault>/<law>/<rule>``, the fault's name made a folder name."""
    slug = re.sub(r"[^a-z0-9.]+", "-", fault["name"].lower()).strip("-")
    return f"{slug}/{law}/{rule}"


def output_stage(config: dict, rate: float) -> OutputStage:
    """The output stage of the ``[output_stage]`` table at ``rate`` [Hz]."""
    table = config["output_stage"]
    stale_ticks = max(10, math.ceil(table["stale_ms"] * 1e-3 * rate - 1e-9))
    return OutputStage(rate_hz=rate, max_torque_rate=table["max_torque_rate_nm_per_s"], stale_ticks=stale_ticks,
                       soft_start=table["soft_start"])


def apply_faults(config: dict, setup: paper000.RuleSetup, plan_: paper000.Plan) -> paper000.RuleSetup:
    """The ``[fault]`` table's faults and the output stage, on a prepared run."""
    fault = config["fault"]
    rate = plan_.rate
    setup.controller = Controller(setup.controller, output_stage=output_stage(config, rate))
    if fault["target_step_m"]:
        ee = setup.targets[0]
        stepped = ee.position.copy()
        stepped[int(round(fault["target_step_s"] * rate)):, 1] += fault["target_step_m"]
        setup.targets[0] = replace(ee, position=stepped)
    if fault["retune_factor"] != 1.0:
        laws = [task.law for task in setup.tasks.values()]
        setup.events.append((fault["retune_s"], lambda: _retune(laws, fault["retune_factor"])))
    frozen = int(round(fault["frozen_s"] * rate)) if fault["frozen_s"] > 0 else None
    burst = (int(round(fault["nan_burst_s"] * rate)), fault["nan_burst_ticks"]) if fault["nan_burst_s"] > 0 else None
    setup.sensors = replace(setup.sensors, frozen_from=frozen, nan_ticks=burst)
    if fault["start"] == "stretched":
        setup.initial_q = stretched_start(Robot.load(plan_.arm.path))
    return setup


def _retune(laws: list, factor: float) -> None:
    """Every axis of every FIC: K_0 and F_max times ``factor`` (the band unchanged)."""
    for law in laws:
        for axis, profile in enumerate(law.profiles):
            law.retune(axis, Sigmoid(profile.stiffness * factor, profile.linear_limit, profile.saturation,
                                     profile.max_force * factor, profile.shape))


def onset_s(config: dict) -> Optional[float]:
    """When the run's fault begins [s] (None for faults present all along)."""
    fault = config["fault"]
    for key, active in (("frozen_s", fault["frozen_s"] > 0), ("nan_burst_s", fault["nan_burst_s"] > 0),
                        ("target_step_s", fault["target_step_m"] != 0), ("retune_s", fault["retune_factor"] != 1.0)):
        if active:
            return float(fault[key])
    return None


def run_case(name: str, config: dict, fault: dict, law: str, rule: str, out_dir: str, free: Optional[dict] = None,
             build: Optional[Callable] = None) -> tuple:
    """One run (a worker's job): plan, prepare, apply the fault, simulate, measure, judge against
    the fault-free run of the same law and rule (``free``; None: this is it), write the summary.
    ``build(config, setup)`` may replace the controller's tree (a test's broken law). Returns
    (fault name, law, rule, metrics)."""
    variant = case_config(config, fault, law, rule)
    variant, plan_ = paper000.plan_arm(variant)
    setup = paper000.prepare_rule(variant, plan_, rule)
    if build is not None:
        setup.controller = build(variant, setup)
    setup = apply_faults(variant, setup, plan_)
    result = paper000.run_setup(setup, plan_)
    metrics = paper000.measure(variant, plan_, result)
    metrics.update(output_metrics(variant, result, setup.controller, plan_.rate))
    metrics.update(fault=fault["name"], expected=_expected(fault))
    passed, verdict = judge(config, fault, metrics, metrics if free is None else free)
    metrics.update(passed=passed, verdict=verdict)
    directory = Path(out_dir) / folder(fault, law, rule)
    write_run(directory, _summary_trace(result.trace), {"experiment": name, **variant, "fault": fault}, metrics)
    return fault["name"], law, rule, metrics


def _summary_trace(trace):
    """The trace a summary keeps beside it: decimated to every 10th tick (figures read the
    full one in memory; this one is for a later look)."""
    return Trace({name: values[::10] for name, values in trace.columns.items()}, trace.meta)


def _expected(fault: dict) -> str:
    if fault["expect"] == "safe_stop":
        return f"safe stop ({fault['reason']} within {fault['within_s']:g} s)"
    margin = fault.get("tracking_margin_mm", 0.0)
    return f"ride through (RMSE <= {fault.get('tracking_factor', 1.0):g} x fault-free" + (
        f" + {margin:g} mm)" if margin else ")")


def output_metrics(config: dict, result, controller, rate: float) -> dict:
    """What the output stage did and what left it: the fault reason and when it latched, the
    per-stage counts, the largest command and its rate."""
    trace = result.trace
    command = trace["torque_command"]
    limits = result.world.torque_limits
    rates = np.abs(np.diff(command, axis=0)) * rate
    safe = trace["output.safe_mode"].astype(bool) if "output.safe_mode" in trace else np.zeros(len(trace), bool)
    first_safe = float(trace["time"][np.argmax(safe)]) if safe.any() else None
    return {"fault_reason": controller.fault_reason.name,
            "safe_stop": bool(safe.any()),
            "safe_mode_from_s": first_safe,
            "fault_onset_s": onset_s(config),
            "output_stage_counts": controller.output_stage_counts,
            "all_torques_finite": bool(np.all(np.isfinite(command))),
            "max_abs_command_nm": float(np.abs(command).max()),
            "command_within_limits": bool(np.all(np.abs(command) <= limits * (1 + 1e-12) + 1e-12)),
            "max_command_rate_nm_per_s": float(rates.max()) if len(rates) else 0.0,
            "external_input": bool(config["pushes"]["enabled"] or config["obstacles"]
                                   or config["fault"]["target_step_m"] or config["fault"]["start"] != "planned")}


def judge(config: dict, fault: dict, metrics: dict, free: Optional[dict]) -> tuple:
    """(passed, verdict text) of one run against its fault's expectation."""
    failures = []
    limit = config["output_stage"]["max_torque_rate_nm_per_s"]
    if not metrics["all_torques_finite"]:
        failures.append("a non-finite torque")
    if not metrics["command_within_limits"]:
        failures.append(f"|tau| {metrics['max_abs_command_nm']:.0f} N m beyond the limits")
    if metrics["max_command_rate_nm_per_s"] > limit * (1 + 1e-9):
        failures.append(f"rate {metrics['max_command_rate_nm_per_s']:.0f} N m/s above {limit:g}")
    if metrics["interrupted"]:
        failures.append("interrupted")
    if fault["expect"] == "safe_stop":
        _judge_safe_stop(fault, metrics, failures)
    else:
        _judge_ride_through(config, fault, metrics, free, failures)
    return (not failures, "pass" if not failures else "; ".join(failures))


def _judge_safe_stop(fault: dict, metrics: dict, failures: list) -> None:
    if not metrics["safe_stop"]:
        failures.append("no safe stop")
        return
    if metrics["fault_reason"] != fault["reason"]:
        failures.append(f"stopped for {metrics['fault_reason']}, not {fault['reason']}")
    onset = metrics["fault_onset_s"] or 0.0
    late = metrics["safe_mode_from_s"] - onset
    if late > fault["within_s"] + 1e-9:
        failures.append(f"stopped {late * 1e3:.1f} ms after the fault (allowed {fault['within_s'] * 1e3:g} ms)")


def _judge_ride_through(config: dict, fault: dict, metrics: dict, free: Optional[dict], failures: list) -> None:
    if metrics["safe_stop"]:
        failures.append(f"safe stop ({metrics['fault_reason']} at {metrics['safe_mode_from_s']:.3f} s)")
    if not metrics["stable"]:
        failures.append(f"unstable (max error {metrics['ee_max_error_mm']:.0f} mm, growth {metrics['error_growth']:g})")
    rmse = _norm(metrics["ee_rmse_mm"])
    if free is not None and fault["name"] != "none":
        bound = fault.get("tracking_factor", 1.0) * _norm(free["ee_rmse_mm"]) + fault.get("tracking_margin_mm", 0.0)
        if not rmse <= bound:
            failures.append(f"RMSE {rmse:.2f} mm above {bound:.2f} mm")
    counts = metrics["output_stage_counts"] or {}
    acted = max(counts.get("saturated", 0), counts.get("rate_limited", 0))
    budget = config["suite"]["limiter_budget"]
    stage = config["output_stage"]
    soft_start = math.ceil(float(np.max(metrics["torque_limits_nm"])) / stage["max_torque_rate_nm_per_s"]
                           * metrics["control_rate_hz"]) if stage["soft_start"] else 0
    if counts.get("ticks") and acted - min(acted, soft_start) > budget * counts["ticks"]:
        failures.append(f"the limiter acted on {100 * acted / counts['ticks']:.1f} % of the ticks")
    budget_j = config["suite"]["energy_budget_j"]
    if not metrics["external_input"] and not metrics["energy_excess_j"] <= budget_j:
        failures.append(f"energy excess {metrics['energy_excess_j']:.2g} J above {budget_j:g} J")


def _norm(rmse: dict) -> float:
    """The 3-D RMSE [mm] of per-axis RMSEs."""
    return float(np.sqrt(sum(value**2 for value in rmse.values())))


def run(name: str, config: dict, out_dir: Path, progress: bool = False, workers: int = 2, quick: bool = False,
        build: Optional[Callable] = None, **_options) -> RunResult:
    """Runs every case on ``workers`` processes, judges each, writes the report. An interrupted
    suite keeps (and reports) the runs that finished."""
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    grid = cases(config, quick)
    results: dict = {}
    interrupted = False
    try:
        with ProgressBar(desc=name, **RUNS) if progress else nullcontext() as bar:
            if workers == 1 or build is not None:
                for fault, law, rule in grid:  # the fault-free runs come first
                    free = None if fault["name"] == "none" else results[("none", law, rule)]
                    _collect(results, run_case(name, config, fault, law, rule, str(out_dir), free, build), bar,
                             len(grid))
            else:
                with ProcessPoolExecutor(max_workers=min(workers, len(grid)), mp_context=get_context("spawn")) as pool:
                    for phase in (True, False):  # the fault-free runs, then every fault judged against them
                        jobs = [pool.submit(run_case, name, config, fault, law, rule, str(out_dir),
                                            None if phase else results[("none", law, rule)])
                                for fault, law, rule in grid if (fault["name"] == "none") == phase]
                        for future in as_completed(jobs):
                            _collect(results, future.result(), bar, len(grid))
    except KeyboardInterrupt:
        interrupted = True
    judged = {}
    for (fault_name, law, rule), metrics in results.items():
        if interrupted:
            metrics["interrupted"] = True
        judged[f"{fault_name}/{law}/{rule}"] = metrics
    text = report(name, config, grid, results, interrupted)
    write_text(out_dir / "report.md", text)
    return RunResult(judged or {"interrupted": {"interrupted": True}}, text, [out_dir / "report.md"])


def _collect(results: dict, outcome: tuple, bar, total: int) -> None:
    """Keeps a run's metrics and moves the progress bar (None: no bar) to its count of ``total``."""
    fault_name, law, rule, metrics = outcome
    results[(fault_name, law, rule)] = metrics
    if bar is not None:
        bar(len(results), total)


def report(name: str, config: dict, grid: list, results: dict, interrupted: bool) -> str:
    """One table: fault x law x rule, the expectation, pass or fail with the measured reason."""
    lines = [f"## {name}", "", *(paper000.arm_lines(config, next(iter(results.values()))) if results else []),
             "The figure-of-8 on the hardware plant with the output stage on; each fault is judged against the "
             "expectation its configuration states. RMSE: the end-effector's on the true state, 3-D. Acted: the "
             "ticks the saturation / rate limiter acted on.", "",
             "| fault | law | rule | expected | RMSE [mm] | max rate [N m/s] | reason | acted (sat. / rate) "
             "| verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    passed = total = 0
    for fault, law, rule in grid:
        metrics = results.get((fault["name"], law, rule))
        if metrics is None:
            continue
        counts = metrics["output_stage_counts"] or {}
        total += 1
        passed += bool(metrics.get("passed"))
        verdict = "pass" if metrics.get("passed") else f"**fail**: {metrics.get('verdict')}"
        lines.append(f"| {fault['name']} | {law} | {rule} | {metrics['expected']} | {_norm(metrics['ee_rmse_mm']):.2f} "
                     f"| {metrics['max_command_rate_nm_per_s']:.0f} | {metrics['fault_reason']} "
                     f"| {counts.get('saturated', 0)} / {counts.get('rate_limited', 0)} | {verdict} |")
    lines += ["", f"**{passed} of {total} runs pass.**"]
    if interrupted:
        lines += ["", "**Interrupted** (Ctrl-C): the table covers only the runs that finished; no check of the "
                      "suite as a whole is a pass."]
    return "\n".join(lines) + "\n"


register("faults", "the fault suite: every fault on the hardware plant, both rules and laws, judged against its "
         "stated expectation", "faults")(
    lambda config, out_dir, progress=False, workers=2, quick=False, **_options: run(
        "faults", config, out_dir, progress, workers, quick))
