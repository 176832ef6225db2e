"""Paper 000 in simulation: the LWR 4+ tracking a figure-of-8 or a straight line with an
end-effector 6-D FIC and an elbow 3-D FIC superimposed, model-free, free, against an unsensed
obstacle, or pushed at the elbow, on the plant and with the law of the ``[plant]`` and ``[law]``
tables. One runner serves every configuration; each run is made once per convergence rule so that
the two can be compared. Tracking metrics read the simulator's true state."""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agonist import models
from agonist._core import ConfigError, FractalImpedance, Sigmoid, orientation_error
from agonist.analysis import energy_balance, fic_storage, phase_statistics, rmse, torque_rate_summary
from agonist.control import FrameTask, Superposition
from agonist.control.sampled_data import apply_sampled_data_law
from agonist.experiments.experiment import RunResult, register
from agonist.experiments.plant_law import papers_options, plant_from, sampled_data_law, tables_as_run
from agonist.outputs import write_text
from agonist.planning import (
    LWR4_FIGURE_EIGHT_POSTURE,
    LWR4_FIGURE_EIGHT_ROTATION,
    FigureEight,
    Line,
    PosturalOptimizer,
    task_references,
)
from agonist.progress import TICKS, ProgressBar
from agonist.robot import Robot
from agonist.runs import write_run
from agonist.sim import Obstacle, TargetSchedule, World, random_pushes, simulate

#: Paper 000's simulation RMSE [mm] (sec. 4), for the report.
PAPER_RMSE_MM = {"free": (5.6, 4.6, 6.1), "obstacle": (13.2, 4.2, 5.5), "hardware line": (6.1, 4.6, 6.7)}


@dataclass
class Plan:
    """The references every rule's run shares: times, the posture track and task references."""

    times: np.ndarray
    track: object
    references: dict
    measured: np.ndarray  # mask of the measured ticks (after the ramp and the first period)
    rate: float  # the control rate the plan is sampled at [Hz] (the plant's, snapped)
    period: float  # the trajectory's period [s]


@dataclass
class RuleRun:
    """One simulated run: its trace, the world (the truth), the tasks and the law's report."""

    trace: object
    world: World
    tasks: dict  # {"end_effector": FrameTask, "elbow": FrameTask}
    law_report: object  # LawReport, or None under the papers' law
    tables: dict  # the [plant] and [law] tables as run


def _sigmoid(table: dict, field: str) -> Sigmoid:
    try:
        return Sigmoid(**table)
    except TypeError as error:
        raise ConfigError(f"{field}: {error}") from error


def _trajectory(config: dict):
    kind = config["trajectory"]["kind"]
    ramp = config["run"]["ramp_s"]
    if kind == "figure8":
        return FigureEight(speed=config["trajectory"]["speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION, ramp=ramp)
    if kind == "line":
        return Line(peak_speed=config["trajectory"]["peak_speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION, ramp=ramp)
    raise ConfigError(f"trajectory.kind must be 'figure8' or 'line', got '{kind}'")


def control_rate(config: dict) -> float:
    """The control rate the plant runs for ``run.rate_hz`` [Hz] (snapped to whole physics steps)."""
    return plant_from(config["plant"]).timing(config["run"]["rate_hz"])[0]


def plan(config: dict, robot: Robot, trajectory=None) -> Plan:
    """q_ref(t) by postural optimisation, and the flange's and elbow's references by FK; the
    end-effector follows ``trajectory`` (default the configured one)."""
    run = config["run"]
    if run["periods"] < 2:
        raise ConfigError(f"run.periods must be >= 2 (the first is not measured), got {run['periods']}")
    trajectory = _trajectory(config) if trajectory is None else trajectory
    rate = control_rate(config)
    full = run["ramp_s"] + run["periods"] * trajectory.period
    duration = full if run["duration_s"] == "full" else run["duration_s"]
    times = np.arange(int(round(duration * rate))) / rate
    optimizer = PosturalOptimizer(robot, config["end_effector"]["frame"], nominal=LWR4_FIGURE_EIGHT_POSTURE)
    track = optimizer.track(trajectory, times, q_start=LWR4_FIGURE_EIGHT_POSTURE)
    frames = [config["end_effector"]["frame"], config["elbow"]["frame"]]
    references = task_references(robot, track, frames)
    measured = times >= run["ramp_s"] + trajectory.period
    if not measured.any():  # a short run: measure everything after the ramp
        measured = times >= min(run["ramp_s"], times[-1])
    return Plan(times, track, references, measured, rate, trajectory.period)


#: Postures the sampled-data law sizes over: every this many planned samples.
LAW_POSTURE_STRIDE = 50


def build_controller(config: dict, robot: Robot, rule: str, plan_: Plan, plant):
    """The end-effector and elbow FICs superimposed, with the papers' law or sized by the
    sampled-data law over the planned postures; returns (ee, elbow, controller, law report)."""
    law_table = config["law"]
    ee_config, elbow_config = config["end_effector"], config["elbow"]
    ee = FrameTask(robot, ee_config["frame"], FractalImpedance.pose(
        _sigmoid(ee_config["translation"], "end_effector.translation"),
        _sigmoid(ee_config["rotation"], "end_effector.rotation"), rule=rule,
        **papers_options(law_table, ["translation"] * 3 + ["rotation"] * 3)),
        orientation=ee_config["orientation"], name="end_effector")
    elbow = FrameTask(robot, elbow_config["frame"], FractalImpedance.position(
        _sigmoid(elbow_config["translation"], "elbow.translation"), rule=rule,
        **papers_options(law_table, ["translation"] * 3)), name="elbow")
    controller = Superposition([ee, elbow], gravity_compensation=config["run"]["gravity_compensation"])
    law = sampled_data_law(law_table, plant, 1.0 / plan_.rate)
    report = None if law is None else apply_sampled_data_law(controller, law, plan_.track.q[::LAW_POSTURE_STRIDE])
    return ee, elbow, controller, report


def size_law(config: dict, robot: Robot, plan_: Plan):
    """The sampled-data law's report for this configuration's controller (what a run prints at
    start); None under the papers' law."""
    return build_controller(config, robot, config["run"]["rules"][0], plan_, plant_from(config["plant"]))[3]


def _obstacles(config: dict) -> list:
    obstacles = []
    for index, entry in enumerate(config["obstacles"]):
        try:
            obstacles.append(Obstacle(**{"name": f"obstacle{index}", **entry}))
        except TypeError as error:
            raise ConfigError(f"obstacles[{index}]: {error}") from error
    return obstacles


@dataclass
class RuleSetup:
    """One run of one rule before it runs: what ``simulate`` is given (the fault suite changes
    some of it: the controller's output stage, the sensors, the targets, events)."""

    world: World
    tasks: dict  # {"end_effector": FrameTask, "elbow": FrameTask}
    controller: object
    law_report: object
    targets: list  # TargetSchedule per task
    pushes: list
    sensors: object  # SensorModel
    initial_q: np.ndarray
    tables: dict
    events: list = field(default_factory=list)  # (time [s], callable)


def prepare_rule(config: dict, plan_: Plan, rule: str) -> RuleSetup:
    """The world, the controller, the targets along the plan, the pushes and the sensors of one
    run of the configured experiment with one convergence rule."""
    run = config["run"]
    plant = plant_from(config["plant"])
    path = models.path(run["robot"])
    believed = Robot.from_mjcf(path).scaled(config["model_error"]["lengths"], config["model_error"]["masses"])
    ee, elbow, controller, law_report = build_controller(config, believed, rule, plan_, plant)
    world = plant.world(path, plan_.rate, obstacles=_obstacles(config))
    ee_reference = plan_.references[config["end_effector"]["frame"]]
    elbow_reference = plan_.references[config["elbow"]["frame"]]
    targets = [TargetSchedule(ee, ee_reference.positions, plan_.track.rotation, ee_reference.velocities[:, :3],
                              ee_reference.velocities[:, 3:]),
               TargetSchedule(elbow, elbow_reference.positions, velocity=elbow_reference.velocities[:, :3])]
    pushes = []
    if config["pushes"]["enabled"]:
        p = config["pushes"]
        pushes = random_pushes(p["body"], plan_.times[-1], seed=run["seed"], mean_interval=p["mean_interval_s"],
                               magnitude=tuple(p["magnitude_n"]), push_duration=tuple(p["duration_s"]),
                               start=run["ramp_s"])
    tables = tables_as_run(plant, run["rate_hz"], config["law"], law_report)
    return RuleSetup(world, {"end_effector": ee, "elbow": elbow}, controller, law_report, targets, pushes,
                     plant.sensors(run["seed"]), plan_.track.q[0], tables)


def run_setup(setup: RuleSetup, plan_: Plan, progress: bool = False) -> RuleRun:
    """Simulates a prepared run over the plan (with a progress bar of its ticks if ``progress``)."""
    with ProgressBar(**TICKS) if progress else nullcontext() as bar:
        trace = simulate(setup.world, setup.controller, plan_.rate, len(plan_.times) / plan_.rate, setup.initial_q,
                         sensors=setup.sensors, pushes=setup.pushes, targets=setup.targets, events=setup.events,
                         progress=bar)
    return RuleRun(trace, setup.world, setup.tasks, setup.law_report, setup.tables)


def simulate_rule(config: dict, plan_: Plan, rule: str, progress: bool = False) -> RuleRun:
    """One run of the configured experiment with one convergence rule."""
    return run_setup(prepare_rule(config, plan_, rule), plan_, progress)


def true_errors(config: dict, plan_: Plan, result: RuleRun) -> dict:
    """Each task's error e = x_d - x per axis on the simulator's true state (positions [m],
    then orientation [rad] for the end-effector), N x axes. The true positions are added to the
    trace as ``truth.<task>.position``."""
    trace, world = result.trace, result.world
    ticks = len(trace)
    errors = {}
    for task_name, task in result.tasks.items():
        positions, rotations = world.frame_poses(task.frame, trace["q"], task.offset)
        trace.columns[f"truth.{task_name}.position"] = positions
        error = plan_.references[task.frame].positions[:ticks] - positions
        if task.rows == 6:
            rotation_error = np.array([orientation_error(plan_.track.rotation, rotation, task.orientation)
                                       for rotation in rotations])
            error = np.hstack([error, rotation_error])
        errors[task_name] = error
    return errors


def measure(config: dict, plan_: Plan, result: RuleRun) -> dict:
    """The metrics of one run: tracking on the true state (the controller's belief beside it),
    torque rates of the command, torques, energy from the true error, stability."""
    trace, world = result.trace, result.world
    ticks = len(trace)
    window = plan_.measured[:ticks]
    errors = true_errors(config, plan_, result)
    ee_error = errors["end_effector"][:, :3]
    ee_rmse = np.sqrt(np.mean(ee_error[window] ** 2, axis=0)) * 1e3
    elbow_rmse = np.sqrt(np.mean(errors["elbow"][window] ** 2, axis=0)) * 1e3
    ee_reference = plan_.references[config["end_effector"]["frame"]].positions[:ticks]
    belief_rmse = rmse(ee_reference, trace["task.end_effector.position"], window) * 1e3
    torque = trace["torque_joint"]
    limits = world.torque_limits
    rate = plan_.rate
    period_ticks = int(round(_trajectory(config).period * rate))
    measured_ticks = np.flatnonzero(window)
    first = np.linalg.norm(ee_error[measured_ticks[:period_ticks]], axis=1)
    last = np.linalg.norm(ee_error[measured_ticks[-period_ticks:]], axis=1)
    enough = len(measured_ticks) >= 2 * period_ticks  # growth needs two measured periods
    growth = float(np.sqrt(np.mean(last**2)) / max(np.sqrt(np.mean(first**2)), 1e-12)) if enough else float("nan")
    max_error = float(np.linalg.norm(ee_error, axis=1).max())
    finite = bool(np.all(np.isfinite(trace["q"])))
    stability = config["stability"]
    compensated = config["run"]["gravity_compensation"] or world.robot_gravity_compensation
    storage = sum(fic_storage(task.law.profiles, errors[name], trace[f"task.{name}.diverging"],
                              trace[f"task.{name}.peak_error"], trace[f"task.{name}.convergence_stiffness"])
                  for name, task in result.tasks.items())
    balance = energy_balance(trace, gravity_compensated=compensated, storage=storage)
    belief = energy_balance(trace, gravity_compensated=compensated)
    rates = torque_rate_summary(trace["torque_command"], trace["time"], rate, config["run"]["ramp_s"],
                                result.tables["plant"]["refused_torque_rate"])
    after_ramp = trace["time"] >= config["run"]["ramp_s"]
    phases = {name: phase_statistics(task.law.profiles, trace[f"task.{name}.error"],
                                     trace[f"task.{name}.diverging"], trace[f"task.{name}.peak_error"],
                                     trace[f"task.{name}.convergence_stiffness"], rate, after_ramp)
              for name, task in result.tasks.items()}
    return {
        "law": config["law"]["kind"],
        "rule": result.tasks["end_effector"].law.rule,
        "robot_gravity_compensation": world.robot_gravity_compensation,
        "obstacle": bool(config["obstacles"]),
        "control_rate_hz": round(rate, 4),
        "ee_rmse_mm": dict(zip("xyz", ee_rmse.round(3).tolist())),
        "ee_rmse_belief_mm": dict(zip("xyz", belief_rmse.round(3).tolist())),
        "ee_max_error_mm": round(max_error * 1e3, 3),
        "elbow_rmse_mm": dict(zip("xyz", elbow_rmse.round(3).tolist())),
        "max_abs_torque_nm": np.abs(torque).max(axis=0).round(2).tolist(),
        "torque_limits_nm": limits.tolist(),
        "max_abs_torque_command_nm": np.abs(trace["torque_command"]).max(axis=0).round(2).tolist(),
        "torque_within_limits": bool(np.all(np.abs(torque) <= limits + 1e-9)),
        **rates,
        "energy_bounded": balance.bounded,
        "energy_excess_j": round(balance.excess, 6),
        "energy_tolerance_j": round(balance.tolerance, 6),
        "energy_excess_belief_j": round(belief.excess, 6),
        "contact_time_s": round(float(np.count_nonzero(trace["contact_force"] > 0) / rate), 3),
        "max_contact_force_n": round(float(trace["contact_force"].max()), 2),
        "error_growth": round(growth, 3),
        "stable": (finite and bool(np.all(np.isfinite(ee_rmse))) and max_error <= stability["max_error_m"]
                   and not growth > stability["max_growth"] and not trace.meta["interrupted"]),
        "interrupted": trace.meta["interrupted"],
        "phases": phases,
        "tables": result.tables,
    }


def report(name: str, config: dict, results: dict) -> str:
    """The run's table in Markdown: our RMSE per axis next to the paper's, rules side by side."""
    obstacle = bool(config["obstacles"])
    case = "obstacle" if obstacle else "hardware line" if config["trajectory"]["kind"] == "line" else "free"
    paper = PAPER_RMSE_MM[case]
    lines = [f"## {name}", "",
             f"| | paper 000, {case} | " + " | ".join(f"rule = {rule}" for rule in results) + " |",
             "|---|---|" + "---|" * len(results)]
    for i, axis in enumerate("xyz"):
        ours = " | ".join(f"{m['ee_rmse_mm'][axis]:.2f}" for m in results.values())
        lines.append(f"| end-effector RMSE {axis} [mm] | {paper[i]:.1f} | {ours} |")
    rows = [("end-effector max error [mm]", lambda m: f"{m['ee_max_error_mm']:.2f}"),
            ("elbow RMSE x / y / z [mm]", lambda m: " / ".join(f"{m['elbow_rmse_mm'][a]:.1f}" for a in "xyz")),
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


def verdict(metrics: dict, key: str) -> str:
    """A pass/fail cell: "yes" only for a finished run whose check passed; an interrupted run's
    check reads "NO (interrupted)", never as a pass."""
    if metrics.get("interrupted"):
        return "NO (interrupted)"
    return "yes" if metrics[key] is True else "NO"


def interruption_note(results: dict) -> str:
    """The report's line for an interrupted run (empty when every run finished)."""
    if not any(metrics.get("interrupted") for metrics in results.values()):
        return ""
    return ("\n**Interrupted** (Ctrl-C): the runs whose checks read NO (interrupted) did not finish (or were "
            "being written when the interrupt came); their metrics are partial and none of their checks is a pass.\n")


#: The key of RunResult.metrics that marks a run interrupted before any result (or mid-way).
INTERRUPTED = "interrupted"


def run(name: str, config: dict, out_dir: Path, progress: bool = False) -> RunResult:
    """Plans once, runs each rule, writes each run's figures, then its trace and summary, and the
    report. Ctrl-C while a rule runs or its files are written keeps what was written, writes
    that rule's summary marked interrupted, and a report that says so."""
    from agonist.experiments import figures

    robot = Robot.from_mjcf(models.path(config["run"]["robot"]))
    plan_ = plan(config, robot)
    results, files, pending = {}, [], None
    try:
        for rule in config["run"]["rules"]:
            result = simulate_rule(config, plan_, rule, progress)
            metrics = measure(config, plan_, result)
            results[rule] = metrics
            pending = (out_dir / rule, result.trace, {"experiment": name, **config,
                                                      "run": {**config["run"], "rule": rule}}, metrics)
            files += figures.arm_figures(pending[0], result.trace, plan_, config)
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
    register(name, description, config_name)(
        lambda config, out_dir, progress=False, **_options: run(name, config, out_dir, progress))


_registered("figure8", "paper 000: LWR 4+ figure-of-8, end-effector and elbow FICs superimposed, model-free", "figure8")
_registered("figure8-obstacle", "paper 000: the figure-of-8 with an unsensed box under the forearm", "figure8_obstacle")
_registered("line", "paper 000: the straight line along y (0.5 m stroke) with the same controller", "line")
_registered("line-pushes", "paper 000: the straight line with seeded random pushes on the elbow", "line_pushes")
