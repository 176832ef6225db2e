"""Paper 002 in simulation: crank turning on the iiwa 7 with impedance
superposition against nullspace projection (five weightings, 1-D vs 4-D nullspace, three
conditions, constraint off and on, seeded trials) and its two-way ANOVAs; and the planar 3-link
arm of Appendix B (0-D vs 1-D nullspace)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Union

import numpy as np

from agonist._core import FractalImpedance, LinearImpedance, Sigmoid
from agonist.app.analysis import rmse
from agonist.app.config import flatten
from agonist.app.experiment import RunResult, SweepPoint, register
from agonist.app.harness.plant_law import LAW_KINDS
from agonist.app.outputs import write_json, write_text
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.control import CartesianImpedance, FrameTask, JointTask, NullspaceProjection, Superposition
from agonist.design.sampled_data import SampledDataLaw, apply_sampled_data_law
from agonist.errors import ConfigError
from agonist.sim import RadialSpringDamper, SensorModel, TargetSchedule, Trace, World, simulate, tick_times

COMPOSITIONS = ("superposition", "identity", "mass", "damping", "stiffness", "fic", "franka")
WEIGHTINGS = {"superposition": "none", "identity": "identity", "mass": "mass", "damping": "damping",
              "stiffness": "stiffness"}
CONDITIONS = ("standard", "fast", "low_stiffness")


def _check_case(case: dict) -> None:
    if case["composition"] not in COMPOSITIONS:
        raise ConfigError(f"case.composition must be one of {COMPOSITIONS}, got '{case['composition']}'")
    if case["nullspace"] not in (1, 4):
        raise ConfigError(f"case.nullspace must be 1 or 4, got {case['nullspace']}")
    if case["condition"] not in CONDITIONS:
        raise ConfigError(f"case.condition must be one of {CONDITIONS}, got '{case['condition']}'")


def _tool_point(robot: Robot, config: dict) -> np.ndarray:
    """The true U-joint centre in link 7's frame: the flange frame's origin plus the tool offset."""
    flange = robot.frame_in_joint("flange")
    return flange.translation + flange.rotation @ true_tool_offset(config)


def true_tool_offset(config: dict) -> np.ndarray:
    """The true U-joint centre in the flange's axes [m]: ``run.tool_offset_m`` along its z."""
    return np.array([0.0, 0.0, config["run"]["tool_offset_m"]])


def believed_tool_offset(config: dict) -> np.ndarray:
    """The U-joint centre the controller believes, in the flange's axes [m]: the true one moved
    ``model_error.tool_offset_m`` further along the flange's z (a tool-calibration error)."""
    return true_tool_offset(config) + np.array([0.0, 0.0, config["model_error"]["tool_offset_m"]])


class CrankSetup(NamedTuple):
    """One crank run as :func:`crank_setup` builds it, ready to simulate."""

    world: World
    controller: Union[Superposition, NullspaceProjection]
    rate: float  #: the control rate [Hz]
    duration: float  #: [s]
    start: np.ndarray  #: q at t = 0 [rad]
    sensors: SensorModel
    circle: TargetSchedule  #: the end effector's zero-force point along the run
    origin: np.ndarray  #: the crank's true centre [m]
    planned_origin: np.ndarray  #: where the controller's model puts it [m]
    period: float  #: [s] per revolution

    def simulate(self) -> Trace:
        return simulate(self.world, self.controller, self.rate, self.duration, self.start, sensors=self.sensors,
                        targets=[self.circle])


def crank_run(config: dict):
    """One run of the [case] table; returns (trace, crank origin, ticks of the measured window).
    The trace gains the true hand's position, ``truth.end_effector.position`` [m] (the
    simulator's flange site at the true tool offset, for each recorded q): the metrics read it,
    not the belief."""
    setup = crank_setup(config)
    trace = setup.simulate()
    trace.columns["truth.end_effector.position"] = setup.world.frame_poses("flange", trace["q"],
                                                                           true_tool_offset(config))[0]
    trace.meta["planned_crank_origin_m"] = setup.planned_origin.tolist()
    return trace, setup.origin, trace["time"] >= setup.period


def crank_setup(config: dict) -> CrankSetup:
    """The world, controller, sensors and targets of one run of the [case] table.

    The crank is where the real hand (the true U-joint centre) is at q0; the controller plans
    its zero-force circle about where its model (``[model_error]``: lengths, masses, tool
    offset) puts the hand at q0, as a real robot would (``planned_origin``)."""
    run, case = config["run"], config["case"]
    _check_case(case)
    path = models.resolve(run["robot"])
    truth = Robot.from_mjcf(path)
    q0 = np.deg2rad(run["q0_deg"])
    truth.update(q0)
    origin = truth.frame_position("flange", true_tool_offset(config))  # the crank is where the real hand is at q0
    robot = truth.scaled(config["model_error"]["lengths"], config["model_error"]["masses"])  # the belief
    robot.update(q0)
    offset = believed_tool_offset(config)
    planned_origin = robot.frame_position("flange", offset)  # where the belief puts the hand at q0
    rotation = robot.frame_rotation("flange")
    rows = 6 if case["nullspace"] == 1 else 3
    axes = ("x", "y", "z", "rx", "ry", "rz")[:rows]
    task = config["task"]
    if case["composition"] == "fic":
        fic = config["fic"]
        law = FractalImpedance.position(Sigmoid(**fic["translation"]), rule="antagonist", rest_band=fic["rest_band"],
                                        damping=fic["translation_damping"])
        end_effector = FrameTask(robot, "flange", law, offset=offset, name="end_effector")
    else:
        law = LinearImpedance((task["translation_stiffness"] + task["rotation_stiffness"])[:rows],
                              (task["translation_damping"] + task["rotation_damping"])[:rows])
        end_effector = FrameTask(robot, "flange", law, axes=axes, offset=offset, name="end_effector")
    end_effector.set_target(planned_origin, rotation)
    factor = 1.0
    if case["condition"] == "low_stiffness":
        factor = config["joints"]["low_stiffness_factor_1d" if rows == 6 else "low_stiffness_factor_4d"]
    joints = JointTask(robot, LinearImpedance(np.array(config["joints"]["stiffness"]) * factor,
                                              np.array(config["joints"]["damping"]) * math.sqrt(factor)), target=q0)
    gravity = run["gravity_compensation"]
    if case["composition"] == "fic":
        tasks = [end_effector, joints]
        if rows == 6:
            fic = config["fic"]
            orientation = FrameTask(robot, "flange", FractalImpedance([Sigmoid(**fic["rotation"])] * 3,
                                    rule="antagonist", rest_band=fic["rest_band"], damping=fic["rotation_damping"]),
                                    axes=("rx", "ry", "rz"), name="end_effector_rotation")
            orientation.set_target(rotation=rotation)
            tasks.append(orientation)
        controller = Superposition(tasks, gravity_compensation=gravity)
        fic_law = config["fic"]["law"]
        if fic_law not in LAW_KINDS:
            raise ConfigError(f"fic.law must be one of {LAW_KINDS}, got '{fic_law}'")
        if fic_law == "sampled-data":
            law = SampledDataLaw(period=1.0 / run["rate_hz"], position_noise=run["position_noise_rad"],
                                 velocity_noise=run["velocity_noise_rad_s"], rest_band=fic["rest_band"],
                                 damping_translation=fic["translation_damping"],
                                 damping_rotation=fic["rotation_damping"])
            apply_sampled_data_law(controller, law, [q0])
    elif case["composition"] == "franka":  # Franka's example: the damped pseudo-inverse nullspace, with g(q) here
        controller = Superposition([CartesianImpedance(end_effector, joints)], gravity_compensation=gravity)
    else:
        controller = NullspaceProjection(end_effector, joints, WEIGHTINGS[case["composition"]],
                                         gravity_compensation=gravity)
    environments = []
    if case["constrained"]:
        c = config["constraint"]
        environments.append(RadialSpringDamper("link7", origin, c["radius_m"], c["stiffness"], c["damping"],
                                               offset=_tool_point(truth, config)))
    rate = run["rate_hz"]
    world = World(path, environments=environments, timestep=1.0 / (rate * run["physics_steps"]))
    period = config["conditions"]["fast_s" if case["condition"] == "fast" else "standard_s"]
    duration = run["revolutions"] * period
    circle = crank_path(end_effector, planned_origin, task["radius_m"], period, run["ramp_s"],
                        tick_times(duration, rate))
    rng = np.random.default_rng(case["trial"])
    start = q0 + rng.normal(0.0, run["initial_perturbation_rad"], size=q0.size)
    sensors = SensorModel(position_noise=run["position_noise_rad"], velocity_noise=run["velocity_noise_rad_s"],
                          seed=case["trial"])
    return CrankSetup(world, controller, rate, duration, start, sensors, circle, origin, planned_origin, period)


def crank_path(task: FrameTask, centre: np.ndarray, radius: float, period: float, ramp: float,
               times: np.ndarray) -> TargetSchedule:
    """The end effector's zero-force point on the crank's horizontal circle of ``radius`` [m]
    about ``centre``, one turn per ``period`` [s], with its velocity; the radius grows smoothly
    from 0 over ``ramp`` [s] (a half cosine); row k is the target at ``times[k]`` [s]."""
    ramping = times < ramp
    grow = np.where(ramping, 0.5 - 0.5 * np.cos(np.pi * times / ramp), 1.0)
    grow_rate = np.where(ramping, 0.5 * np.pi / ramp * np.sin(np.pi * times / ramp), 0.0)
    angle, speed = 2 * np.pi * times / period, 2 * np.pi / period
    zero = np.zeros_like(times)
    direction = np.stack([np.cos(angle), np.sin(angle), zero], axis=1)
    tangent = np.stack([-np.sin(angle), np.cos(angle), zero], axis=1)
    return TargetSchedule(task, centre + radius * grow[:, None] * direction,
                          velocity=radius * (grow_rate[:, None] * direction + (grow * speed)[:, None] * tangent))


def point(config: dict) -> dict:
    """One crank run's metrics, over the revolutions after the first, on the true state: the
    true hand's radius r_n about the crank, its mean_radius_mm and radial_rmse_mm
    (unconstrained, dx = 0.1 - r_n), and normal_force_rmse_n (constrained, df = 20.93 - f_n,
    the simulated handle's force). The controller's belief (its model's hand about its planned
    centre) is beside them as mean_radius_belief_mm and radial_rmse_belief_mm."""
    trace, origin, measured = crank_run(config)
    case = config["case"]
    target = config["task"]["radius_m"]
    radius = _radius(trace["truth.end_effector.position"], origin)
    belief = _radius(trace["task.end_effector.position"], np.array(trace.meta["planned_crank_origin_m"]))
    metrics = {"composition": case["composition"], "nullspace": case["nullspace"], "condition": case["condition"],
               "constrained": case["constrained"], "trial": case["trial"],
               "mean_radius_mm": float(radius[measured].mean() * 1e3),
               "radial_rmse_mm": float(rmse(target, radius, measured) * 1e3),
               "mean_radius_belief_mm": float(belief[measured].mean() * 1e3),
               "radial_rmse_belief_mm": float(rmse(target, belief, measured) * 1e3),
               "finite": bool(np.all(np.isfinite(trace["q"]))), "interrupted": trace.meta["interrupted"]}
    if case["constrained"]:
        force = trace["force_reading"]
        metrics["normal_force_rmse_n"] = float(rmse(config["run"]["expected_normal_force_n"], force, measured))
        metrics["mean_normal_force_n"] = float(force[measured].mean())
    return metrics


def _radius(positions: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The horizontal distance [m] of each position (N x 3) from ``centre``."""
    return np.hypot(positions[:, 0] - centre[0], positions[:, 1] - centre[1])


def grid(config: dict, quick: bool = False) -> list:
    """The sweep's points as dotted overrides of the [case] table."""
    from agonist.app.sweep import expand

    sweep = config["sweep"]
    conditions = ["fast"] if quick else sweep["conditions"]
    trials = sweep["quick_trials"] if quick else sweep["trials"]
    return expand({"case.composition": sweep["compositions"], "case.nullspace": sweep["nullspaces"],
                   "case.condition": conditions, "case.constrained": sweep["constrained"],
                   "case.trial": list(range(trials))})


def run_crank(config: dict, out_dir: Path, progress: bool = False, quick: bool = False, workers: int = 2,
              backend: str = "local", address=None) -> RunResult:
    """The sweep, its statistics, the figures and the report."""
    from agonist.app.analysis.statistics import crank_anovas
    from agonist.app.reports import figures

    # every setting but the grid's own travels with each point, so that command-line overrides
    # (e.g. --set model_error.masses=1.2) reach the workers
    base = {key: value for key, value in flatten(config).items() if not key.startswith(("sweep.", "case."))}
    points = [{**base, **p} for p in grid(config, quick)]
    results = SweepPoint("crank", "crank", point).sweep(points, out_dir, workers=workers, backend=backend,
                                                        address=address, progress=progress)
    statistics = crank_anovas(results)
    write_json(out_dir / "anova.json", statistics.as_dict(), "not estimable from these trials")
    files = [out_dir / "results.parquet", out_dir / "anova.json"]
    representative = {(composition, constrained): crank_run({**config, "case": {
        **config["case"], "composition": composition, "nullspace": 1, "condition": "standard",
        "constrained": constrained, "trial": 0}}) for composition in ("superposition", "identity")
        for constrained in (False, True)}
    files += figures.crank_figures(out_dir, config, results, representative, COMPOSITIONS)
    text = crank_report(results, statistics)
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult({"results": results.to_dict(orient="records"), "statistics": statistics.summary}, text, files)


def crank_report(results, statistics) -> str:
    """Mean RMSE per composition x nullspace x condition, constraint off (mm) and on (N), next to
    paper 002's claims, then the ANOVA tables."""
    lines = ["## crank (paper 002)", ""]
    for constrained, metric in ((False, "radial_rmse_mm"), (True, "normal_force_rmse_n")):
        subset = results[results["case.constrained"] == constrained]
        if subset.empty:
            continue
        table = subset.pivot_table(index=["case.nullspace", "case.condition"], columns="case.composition",
                                   values=metric, aggfunc="mean")
        columns = [c for c in COMPOSITIONS if c in table.columns]
        lines += [f"### {'constrained: normal-force RMSE [N]' if constrained else 'unconstrained: radial RMSE [mm]'}",
                  "", "| nullspace | condition | " + " | ".join(columns) + " |", "|---|---|" + "---|" * len(columns)]
        for (dimension, condition), row in table.iterrows():
            lines.append(f"| {dimension}-D | {condition} | " + " | ".join(f"{row[c]:.2f}" for c in columns) + " |")
        lines.append("")
    lines += ["### paper 002's claims", ""] + statistics.claims + ["", "### two-way ANOVAs (002 sec. II-E)", "",
                                                                  statistics.tables_markdown()]
    return "\n".join(lines) + "\n"


def _crank(config: dict, out_dir: Path, progress: bool = False, **options) -> RunResult:
    """run_crank with the command line's sweep options."""
    return run_crank(config, out_dir, progress, **options)


register("crank", "paper 002: crank turning, superposition vs nullspace projection, with ANOVA", "crank",
         point=point)(_crank)


# --- Appendix B: the planar 3-link arm ----------------------------------------------------


def planar_point(config: dict) -> dict:
    """One Appendix B run: x, y, theta RMSE [mm, mm, mrad] over the 35 s cycle."""
    run, case = config["run"], config["case"]
    if case["nullspace"] not in (0, 1):
        raise ConfigError(f"case.nullspace must be 0 or 1, got {case['nullspace']}")
    path = models.path("planar_3link")
    robot = Robot.from_mjcf(path)
    q0 = np.deg2rad(run["q0_deg"])
    gains = config["gains"]
    axes = ("x", "y", "rz") if case["nullspace"] == 0 else ("x", "y")
    stiffness = gains["translation_stiffness"] + [gains["rotation_stiffness"]]
    law = LinearImpedance(np.array(stiffness[:len(axes)]),
                          gains["damping_ratio"] * np.array(stiffness[:len(axes)]))
    tip = FrameTask(robot, "tip", law, axes=axes, name="tip")
    joints = JointTask(robot, LinearImpedance(np.array(gains["joint_stiffness"]),
                                              gains["damping_ratio"] * np.array(gains["joint_stiffness"])), target=q0)
    tip.set_target(np.array([run["x_m"], run["amplitude_m"], 0.0]), np.eye(3))
    controller = Superposition([tip, joints])
    period = run["period_s"]
    world = World(path, timestep=1.0 / (run["rate_hz"] * run["physics_steps"]))

    angle = 2 * np.pi * tick_times(period, run["rate_hz"]) / period
    zero = np.zeros_like(angle)
    path = TargetSchedule(tip, np.stack([np.full_like(angle, run["x_m"]), run["amplitude_m"] * np.cos(angle), zero], 1),
                          velocity=np.stack([zero, -run["amplitude_m"] * 2 * np.pi / period * np.sin(angle), zero], 1))
    trace = simulate(world, controller, run["rate_hz"], period, q0, targets=[path])
    reference = trace["task.tip.target_position"]
    position = trace["task.tip.position"]
    angle = np.array([math.atan2(r[1, 0], r[0, 0]) for r in _tip_rotations(robot, trace["q"])])
    return {"nullspace": case["nullspace"],
            "x_rmse_mm": float(rmse(reference[:, 0], position[:, 0]) * 1e3),
            "y_rmse_mm": float(rmse(reference[:, 1], position[:, 1]) * 1e3),
            "theta_rmse_mrad": float(rmse(0.0, angle) * 1e3),
            "finite": bool(np.all(np.isfinite(trace["q"])))}, trace


def planar_metrics(config: dict) -> dict:
    """The metrics of :func:`planar_point` (the sweeps' point function)."""
    return planar_point(config)[0]


def _tip_rotations(robot: Robot, configurations) -> list:
    rotations = []
    for q in configurations:
        robot.update(q)
        rotations.append(robot.frame_rotation("tip"))
    return rotations


def _planar(config: dict, out_dir: Path, progress: bool = False, **_options) -> RunResult:
    from agonist.app.reports import figures

    results, traces = [], {}
    for dimension in (0, 1):
        metrics, trace = planar_point({**config, "case": {"nullspace": dimension}})
        results.append(metrics)
        traces[dimension] = trace
    lines = ["## planar (paper 002, Appendix B)", "",
             "| nullspace | x RMSE [mm] | y RMSE [mm] | theta RMSE [mrad] |", "|---|---|---|---|"]
    lines += [f"| {m['nullspace']}-D | {m['x_rmse_mm']:.2f} | {m['y_rmse_mm']:.2f} | {m['theta_rmse_mrad']:.2f} |"
              for m in results]
    ratio = results[0]["x_rmse_mm"] / max(results[1]["x_rmse_mm"], 1e-12)
    holds = ratio > 2.0
    lines += ["", f"Paper 002's claim, x-RMSE much larger with a 0-D than a 1-D nullspace: "
                  f"{'holds' if holds else 'does not hold'} (ratio {ratio:.1f})."]
    text = "\n".join(lines) + "\n"
    write_text(out_dir / "report.md", text)
    files = [out_dir / "report.md"] + figures.planar_figures(out_dir, traces, results)
    return RunResult({f"{m['nullspace']}-D": m for m in results}, text, files)


register("planar", "paper 002 Appendix B: planar 3-link arm, 0-D vs 1-D nullspace", "planar",
         point=planar_metrics)(_planar)
