"""Paper 000 in simulation: an arm (the LWR 4+ of the paper, or any arm from a URDF or MJCF)
tracking a figure-of-8 or a straight line with an end-effector 6-D FIC and an elbow 3-D FIC
superimposed (no elbow task on an arm without a nullspace), model-free, free, against an unsensed
obstacle, or pushed at the elbow, on the plant and with the law of the ``[plant]`` and ``[law]``
tables. On another arm the path is placed from the arm's own reach and a found nominal posture,
and the gains may be designed for it (``gains.design = "auto"``). One runner serves every
configuration; each run is made once per convergence rule so that the two can be compared.
Tracking metrics read the simulator's true state."""

from __future__ import annotations

import copy
import math
import warnings
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from agonist._core import Admittance, FractalImpedance, Sigmoid, orientation_error
from agonist.app.analysis import energy_balance, fic_state, fic_storage, phase_statistics, rmse, torque_rate_summary
from agonist.app.harness import zones as zone_config
from agonist.app.harness.plant_law import chosen_rate, papers_options, plant_from, sampled_data_law, tables_as_run
from agonist.app.progress import TICKS, ProgressBar
from agonist.arm import models
from agonist.arm.description import ArmDescription, UnknownFrame, describe_arm
from agonist.arm.robot import Robot
from agonist.control import FrameTask, JointTask, Superposition
from agonist.design.gain_design import design_gains, profile_parameters
from agonist.design.sampled_data import apply_sampled_data_law
from agonist.design.tracking import TaskAxes, TrackingPrediction, joint_friction, predict_tracking
from agonist.errors import ConfigError, UnreachableTargetError
from agonist.planning import (
    LWR4_FIGURE_EIGHT_POSTURE,
    LWR4_FIGURE_EIGHT_ROTATION,
    FigureEight,
    Line,
    PosturalOptimizer,
    task_references,
)
from agonist.planning.placement import find_nominal_postures, place
from agonist.sim import Obstacle, TargetSchedule, World, random_pushes, simulate, tick_times


@dataclass
class Plan:
    """The references every rule's run shares: times, the posture track and task references."""

    times: np.ndarray
    track: object
    references: dict
    measured: np.ndarray  # mask of the measured ticks (after the ramp and the first period)
    rate: float  # the control rate the plan is sampled at [Hz] (the plant's, snapped)
    period: float  # the trajectory's period [s]
    arm: ArmDescription  # the file the world and the controller load, the frames, the locked joints
    placement: dict  # where the path went: centre [m], scale, rotation (the paper's on the LWR 4+)
    design: Optional[dict] = None  # the GainDesign's as_dict() and its TOML under gains.design = "auto", else None


@dataclass
class RuleRun:
    """One simulated run: its trace, the world (the truth), the tasks and the law's report."""

    trace: object
    world: World
    tasks: dict  # {"end_effector": FrameTask, "elbow": FrameTask}
    law_report: object  # LawReport, or None under the papers' law
    tables: dict  # the [plant] and [law] tables as run


def _sigmoid(config: dict, table: dict, field: str) -> Sigmoid:
    """The profile of a configuration's table ``field``. One whose linear region ends above its
    max_force warns, naming the field, unless the gains are designed (the design may do that)."""
    designed = config.get("gains", {}).get("design") == "auto"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            profile = (Sigmoid._sized if designed else Sigmoid)(**table)
    except TypeError as error:
        raise ConfigError(f"{field}: {error}") from error
    for warning in caught:
        warnings.warn(f"{field}: {warning.message}", UserWarning, stacklevel=3)
    return profile


#: The arm of paper 000, on which "auto" placements and postures are the paper's own.
PAPER_ARM = "kuka_lwr4"
#: How many found nominal postures planning tries, best first, before it gives up.
NOMINAL_TRIES = 5
#: An arm of at most this many joints has no redundancy: nothing but its end-effector's tasks holds
#: its posture branch, and where its path nears a singular posture the tasks are soft along the lost
#: direction and the arm can slip to another branch (the UR5's elbow through stretched). Of its
#: found postures whose plan reaches the whole path, planning keeps the one whose tasks are
#: predicted to track best (agonist.design.tracking); a redundant arm, whose elbow task and posture
#: keeper hold the branch, keeps the first that reaches.
NONREDUNDANT_JOINTS = 6


def arm(config: dict) -> ArmDescription:
    """The configured arm (``run.robot``: a packaged model, a short arm name or a file) with its
    end-effector frame and its elbow frame (``"none"``: no elbow task; ``"auto"``: found)."""
    try:
        source = models.resolve(config["run"]["robot"])
    except ValueError as error:
        raise ConfigError(f"run.robot: {error}") from None
    end_effector, elbow = config["end_effector"]["frame"], config["elbow"]["frame"]
    try:
        return describe_arm(source, None if end_effector == "auto" else end_effector,
                            None if elbow == "none" else elbow)
    except UnknownFrame as error:
        raise ConfigError(f"{error.parameter}.frame: {error}") from None


def _on_paper_arm(config: dict) -> bool:
    """True when the path and the posture are paper 000's own (the LWR 4+, nothing placed by hand)."""
    trajectory = config["trajectory"]
    return (config["run"]["robot"] == PAPER_ARM and config["run"]["nominal_posture"] == "auto"
            and trajectory["centre"] == "auto" and trajectory["scale"] == "auto")


def _nominal(config: dict, robot: Robot) -> np.ndarray:
    posture = config["run"]["nominal_posture"]
    if posture == "auto":
        if config["run"]["robot"] == PAPER_ARM:
            return np.array(LWR4_FIGURE_EIGHT_POSTURE)
        raise ConfigError("run.nominal_posture = \"auto\" on another arm than the LWR 4+ is found by plan_arm(config); "
                          "plan(config, robot) needs it given")
    if len(posture) != robot.nq:
        raise ConfigError(f"run.nominal_posture: needs {robot.nq} values [rad] (joints "
                          f"{', '.join(robot.joint_names)}), got {len(posture)}")
    return np.array(posture, dtype=float)


def _trajectory(config: dict, robot: Robot, nominal: np.ndarray):
    """The path and where it was put: paper 000's on the LWR 4+, else placed from the arm's reach
    at the nominal posture (or at the configured centre and scale)."""
    trajectory, ramp = config["trajectory"], config["run"]["ramp_s"]
    kind = trajectory["kind"]
    if kind not in ("figure8", "line"):
        raise ConfigError(f"trajectory.kind must be 'figure8' or 'line', got '{kind}'")
    if _on_paper_arm(config):
        placement = {"centre_m": "paper", "scale": 1.0, "rotation": np.round(LWR4_FIGURE_EIGHT_ROTATION, 6).tolist()}
        if kind == "figure8":
            return FigureEight(speed=trajectory["speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION, ramp=ramp), placement
        return Line(peak_speed=trajectory["peak_speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION, ramp=ramp), placement
    placed = place(robot, config["end_effector"]["frame"], nominal,
                   None if trajectory["centre"] == "auto" else np.array(trajectory["centre"], dtype=float),
                   None if trajectory["scale"] == "auto" else trajectory["scale"])
    path = (placed.figure_eight(trajectory["speed"], ramp) if kind == "figure8"
            else placed.line(trajectory["peak_speed"], ramp))
    return path, placed.as_dict()


def placed_path(config: dict, robot: Robot):
    """The configured path as :func:`plan` puts it on the arm (its nominal posture given), and
    where it was put: (trajectory, placement)."""
    return _trajectory(config, robot, _nominal(config, robot))


def elbow_frame(config: dict):
    """The elbow task's frame, or None when there is none."""
    frame = config["elbow"]["frame"]
    return None if frame == "none" else frame


def control_rate(config: dict) -> float:
    """The control rate the plant runs for ``run.rate_hz`` [Hz] (snapped to whole physics steps)."""
    return plant_from(config["plant"]).timing(config["run"]["rate_hz"])[0]


def plan(config: dict, robot: Robot, trajectory=None) -> Plan:
    """q_ref(t) by postural optimisation on ``robot`` (the model the references are planned with),
    and the flange's and elbow's references by FK; the end-effector follows ``trajectory``
    (default the configured path, placed on the arm). Frames and the nominal posture must be given
    (:func:`plan_arm` finds them on another arm)."""
    run = config["run"]
    if run["periods"] < 2:
        raise ConfigError(f"run.periods must be >= 2 (the first is not measured), got {run['periods']}")
    nominal = _nominal(config, robot)
    if trajectory is None:
        trajectory, placement = _trajectory(config, robot, nominal)
    else:
        placement = {"centre_m": "the experiment's own path", "scale": 1.0, "rotation": None}
    rate = control_rate(config)
    full = run["ramp_s"] + run["periods"] * trajectory.period
    duration = full if run["duration_s"] == "full" else run["duration_s"]
    times = tick_times(duration, rate)
    optimizer = PosturalOptimizer(robot, config["end_effector"]["frame"], nominal=nominal)
    track = optimizer.track(trajectory, times, q_start=nominal)
    frames = [config["end_effector"]["frame"]] + ([elbow_frame(config)] if elbow_frame(config) else [])
    references = task_references(robot, track, frames)
    measured = times >= run["ramp_s"] + trajectory.period
    if not measured.any():  # a short run: measure everything after the ramp
        measured = times >= min(run["ramp_s"], times[-1])
    return Plan(times, track, references, measured, rate, trajectory.period, arm(config), placement)


def plan_arm(config: dict) -> tuple:
    """The configuration as it runs on its arm, and its plan: frames found where "auto", the
    nominal posture found where "auto" (the first of the found postures whose plan reaches the
    whole path; on an arm without redundancy, of those, the one whose tasks are predicted to track
    best: :data:`NONREDUNDANT_JOINTS`), the path's placement recorded, and the gains designed where
    ``gains.design = "auto"`` (with the model's gravity compensation in the controller on a plant
    whose arm has none: :data:`DESIGNED_GRAVITY_NOTE`). Designed gains that the tracking
    prediction says cannot follow the path are refused (``gains.refuse_infeasible``). Returns
    (config as run, Plan)."""
    description = arm(config)
    robot = Robot.load(description.path)
    config = copy.deepcopy(config)
    config["end_effector"]["frame"] = description.end_effector
    config["elbow"]["frame"] = description.elbow or "none"
    if config["run"]["nominal_posture"] == "auto" and config["run"]["robot"] != PAPER_ARM:
        plans = _reaching_plans(config, robot, description.end_effector)
        options = [_with_gains({**config, "run": {**config["run"], "nominal_posture": posture}}, robot, found,
                               predict=len(plans) > 1) for posture, found in plans]
        config, plan_, tracking = min(options, key=lambda option: _tracking_rank(option[2]))
    else:
        config, plan_, tracking = _with_gains(config, robot, plan(config, robot), predict=False)
    if config["gains"]["design"] != "auto":
        return config, plan_
    if config["gains"]["refuse_infeasible"] and not tracking.can_follow:
        raise ConfigError(f"gains.design = \"auto\" on {config['run']['robot']}: {tracking.reason()} "
                          f"(gains.refuse_infeasible = false runs it anyway)")
    plan_.design["notes"] = [*plan_.design["notes"], tracking.note()]
    if not (config["run"]["gravity_compensation"] or plant_from(config["plant"]).robot_gravity_compensation):
        config["run"]["gravity_compensation"] = True
        plan_.design["notes"] = [*plan_.design["notes"], DESIGNED_GRAVITY_NOTE]
    return config, plan_


def _reaching_plans(config: dict, robot: Robot, frame: str) -> list:
    """[(nominal posture, plan)] of the found postures whose plan reaches the whole path: the first
    only on a redundant arm, every one on an arm without redundancy."""
    failures, plans = [], []
    for candidate in find_nominal_postures(robot, frame, count=NOMINAL_TRIES):
        posture = np.round(candidate.q, 6).tolist()
        try:
            plans.append((posture, plan({**config, "run": {**config["run"], "nominal_posture": posture}}, robot)))
        except UnreachableTargetError as error:
            failures.append(str(error))
            continue
        if robot.nv > NONREDUNDANT_JOINTS:
            break
    if not plans:
        raise ConfigError(f"run.nominal_posture = \"auto\": none of the {NOMINAL_TRIES} best postures found on "
                          f"{config['run']['robot']} reaches the whole path (last: {failures[-1]}); give "
                          f"run.nominal_posture or a smaller trajectory.scale")
    return plans


def _with_gains(config: dict, robot: Robot, plan_: Plan, predict: bool) -> tuple:
    """(config, plan, tracking prediction or None) with the gains the run will have: designed for
    this plan where ``gains.design = "auto"`` (recorded in ``plan.design``, with the prediction),
    else the tables' (predicted only where ``predict``, to choose among postures)."""
    config = copy.deepcopy(config)
    tracking = None
    if config["gains"]["design"] == "auto":
        design = design_gains_for(config, robot, plan_)
        config.update(_designed_tables(config, design))
        tracking = predicted_tracking(config, robot, plan_)
        plan_.design = {**design.as_dict(), "toml": design.as_toml(), "tracking": tracking.as_dict()}
    elif predict:
        tracking = predicted_tracking(config, robot, plan_)
    return config, plan_, tracking


def _tracking_rank(tracking: Optional[TrackingPrediction]) -> tuple:
    """Which prediction tracks best: one that can follow the path, then the fewest samples its
    load moves beyond the band, then the smallest RMSE (None: a single option)."""
    if tracking is None:
        return (False, 0, 0.0)
    rmse = float(np.linalg.norm(tracking.rmse_m))
    return (not tracking.can_follow, tracking.unreached, rmse if math.isfinite(rmse) else math.inf)


#: What designed gains do on a plant whose arm does not compensate its own gravity.
DESIGNED_GRAVITY_NOTE = ("the plant's arm does not compensate its own gravity, and designed forces leave the "
                         "weight out (they share the torque limits with it): the controller adds its model's g(q) "
                         "(run.gravity_compensation = true)")


def design_gains_for(config: dict, robot: Robot, plan_: Plan):
    """The gains designed for the configured arm, its planned postures and the plant's rate,
    delay and noise, and the ``[law]`` table's rate bound (``[gains]``; docs/guide/gains.md)."""
    table, plant = config["gains"], plant_from(config["plant"])
    bandwidth = None if table["bandwidth_hz"] == "auto" else table["bandwidth_hz"]
    return design_gains(robot, config["end_effector"]["frame"], elbow_frame(config),
                        plan_.track.q[::LAW_POSTURE_STRIDE], plan_.rate, torque_share=table["torque_share"],
                        bandwidth_hz=bandwidth, rule=config["run"]["rules"][0], delay_ticks=plant.delay_ticks,
                        position_noise=plant.position_noise, velocity_noise=plant.velocity_noise,
                        max_torque_rate=chosen_rate(config["law"]), rate_share=config["law"]["rate_share"])


#: The path's samples the tracking prediction balances the load at: every this many.
TRACKING_STRIDE = 50


def predicted_tracking(config: dict, robot: Robot, plan_: Plan) -> TrackingPrediction:
    """The quasi-static tracking of the configuration's end-effector and elbow profiles along the
    measured part of the plan, with the joints' friction of the arm's file
    (agonist.design.tracking). The plant's ``friction`` is left out: the design knows the arm's
    model, and the fault suite adds friction as a fault."""
    frame, elbow = config["end_effector"]["frame"], elbow_frame(config)
    axes = [TaskAxes(f"end_effector.{kind}", frame, rows,
                     _sigmoid(config, config["end_effector"][kind], f"end_effector.{kind}"))
            for kind, rows in (("translation", slice(0, 3)), ("rotation", slice(3, 6)))]
    if elbow is not None:
        axes.append(TaskAxes("elbow.translation", elbow, slice(0, 3),
                             _sigmoid(config, config["elbow"]["translation"], "elbow.translation")))
    friction = joint_friction(plan_.arm.path, robot.joint_names)
    return predict_tracking(robot.copy(), axes, plan_.track.q[plan_.measured], plan_.track.dq[plan_.measured],
                            1.0 / plan_.rate, friction, stride=TRACKING_STRIDE)


def _designed_tables(config: dict, design) -> dict:
    """The ``[end_effector]`` and ``[elbow]`` tables with the designed profiles in place of the table's."""
    tables = {"end_effector": {**config["end_effector"],
                               "translation": profile_parameters(design.end_effector_translation),
                               "rotation": profile_parameters(design.end_effector_rotation)}}
    if design.elbow_translation is not None:
        tables["elbow"] = {**config["elbow"], "translation": profile_parameters(design.elbow_translation)}
    return tables


#: Postures the sampled-data law sizes over: every this many planned samples.
LAW_POSTURE_STRIDE = 50


#: The posture keeper's profile (``[posture] enabled``): per joint, almost no force within 0.8 rad of
#: the planned posture, then up to 10 N m by 1.5 rad. A push that would flip the arm onto another
#: branch of its inverse kinematics (joints 3 and 5 turned by about pi, the end-effector and the
#: elbow on their targets) meets it; the compliance of the two tasks within that range does not.
POSTURE_KEEPER = {"stiffness": 0.5, "linear_limit": 0.8, "saturation": 1.5, "max_force": 10.0, "shape": 20.0}


def posture_keeper(config: dict, robot: Robot, rule: str) -> Optional[JointTask]:
    """The joint FIC that keeps a redundant arm on its planned posture branch (see POSTURE_KEEPER),
    when the configuration's ``[posture]`` table enables it (paper 000 has none). An arm of six
    joints or fewer gets none: its posture is its end-effector's, and a keeper would only fight a
    soft orientation task (on the UR5 it pulled joint 3 back from 0.87 rad and tripled the RMSE)."""
    if not config.get("posture", {}).get("enabled", False) or robot.nv <= 6:
        return None
    law = FractalImpedance([Sigmoid(**POSTURE_KEEPER)] * robot.nv, rule=rule,
                           **papers_options(config["law"], ["rotation"] * robot.nv))
    return JointTask(robot, law, name="posture")


def build_controller(config: dict, robot: Robot, rule: str, plan_: Plan, plant):
    """The end-effector and elbow FICs superimposed (and the posture keeper where enabled, and the
    zones' barrier with both targets projected out of the zones where the configuration has
    zones, refused if they hold the start posture), with the papers' law or sized by the
    sampled-data law over the planned postures; returns (ee, elbow or None, controller, law
    report, posture keeper or None)."""
    law_table = config["law"]
    ee_config, elbow_config = config["end_effector"], config["elbow"]
    ee = FrameTask(robot, ee_config["frame"], FractalImpedance.pose(
        _sigmoid(config, ee_config["translation"], "end_effector.translation"),
        _sigmoid(config, ee_config["rotation"], "end_effector.rotation"), rule=rule,
        **papers_options(law_table, ["translation"] * 3 + ["rotation"] * 3)),
        orientation=ee_config["orientation"], name="end_effector")
    elbow = None
    if elbow_frame(config):
        elbow = FrameTask(robot, elbow_config["frame"], FractalImpedance.position(
            _sigmoid(config, elbow_config["translation"], "elbow.translation"), rule=rule,
            **papers_options(law_table, ["translation"] * 3)), name="elbow")
    posture = posture_keeper(config, robot, rule)
    guide_by_hand(config, ee, 1.0 / plan_.rate)
    barrier = zone_config.zone_barrier(config, robot, plan_.arm.path)
    zone_config.check_start(barrier, robot, plan_.track.q[0])
    for task in (ee, elbow):
        if task is not None:
            zone_config.project_targets(config, task, barrier)
    controller = Superposition([task for task in (ee, elbow, posture, barrier) if task is not None],
                               gravity_compensation=config["run"]["gravity_compensation"])
    law = sampled_data_law(law_table, plant, 1.0 / plan_.rate)
    report = None if law is None else apply_sampled_data_law(controller, law, plan_.track.q[::LAW_POSTURE_STRIDE])
    return ee, elbow, controller, report, posture


def guide_by_hand(config: dict, task: FrameTask, period: float) -> None:
    """The ``[hand_guiding]`` table's admittance on ``task`` (the end-effector) where it is
    enabled (docs/theory.md, "Hand guiding"); the force it reads is set by the run (the
    controller's force observer, or an arm's own estimate)."""
    table = config.get("hand_guiding", {})
    if not table.get("enabled", False):
        return
    task.set_admittance(Admittance(mass=table["mass_kg"], damping=table["damping_n_s_per_m"],
                                   stiffness=table["stiffness_n_per_m"], engage_force=table["engage_force_n"],
                                   release_force=table["release_force_n"], max_speed=table["max_speed_m_per_s"],
                                   max_offset=table["max_offset_m"], period=period))


def size_law(config: dict, plan_: Plan):
    """The sampled-data law's report for this configuration's controller (what a run prints at
    start); None under the papers' law."""
    robot = Robot.load(plan_.arm.path)
    return build_controller(config, robot, config["run"]["rules"][0], plan_, plant_from(config["plant"]))[3]


def has_obstacle(config: dict) -> bool:
    """Whether the configuration has an obstacle the arm meets (a marker, ``collides = false``, is none)."""
    return any(entry.get("collides", True) for entry in config["obstacles"])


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
    tasks: dict  # {"end_effector": FrameTask, "elbow": FrameTask (when there is an elbow task)}
    controller: object
    law_report: object
    targets: list  # TargetSchedule per task
    pushes: list
    sensors: object  # SensorModel
    initial_q: np.ndarray
    tables: dict
    events: list = field(default_factory=list)  # (time [s], callable)


def rule_targets(config: dict, plan_: Plan, ee, elbow, posture) -> tuple:
    """The tasks of :func:`build_controller` by name and their targets along the plan (a
    TargetSchedule each): (targets, tasks)."""
    ee_reference = plan_.references[config["end_effector"]["frame"]]
    targets = [TargetSchedule(ee, ee_reference.positions, plan_.track.rotation, ee_reference.velocities[:, :3],
                              ee_reference.velocities[:, 3:])]
    tasks = {"end_effector": ee}
    if elbow is not None:
        elbow_reference = plan_.references[config["elbow"]["frame"]]
        targets.append(TargetSchedule(elbow, elbow_reference.positions, velocity=elbow_reference.velocities[:, :3]))
        tasks["elbow"] = elbow
    if posture is not None:
        targets.append(TargetSchedule(posture, plan_.track.q, velocity=plan_.track.dq))
        tasks["posture"] = posture
    return targets, tasks


def push_direction(pushes: dict):
    """The ``[pushes]`` table's fixed direction (a world-frame vector), None for random ones
    (``direction = "random"``, or a table without the field)."""
    direction = pushes.get("direction", "random")
    return None if direction == "random" else direction


def prepare_rule(config: dict, plan_: Plan, rule: str) -> RuleSetup:
    """The world, the controller, the targets along the plan, the pushes and the sensors of one
    run of the configured experiment with one convergence rule."""
    run = config["run"]
    plant = plant_from(config["plant"])
    path = plan_.arm.path
    believed = Robot.load(path).scaled(config["model_error"]["lengths"], config["model_error"]["masses"])
    ee, elbow, controller, law_report, posture = build_controller(config, believed, rule, plan_, plant)
    world = plant.world(path, plan_.rate, obstacles=_obstacles(config))
    targets, tasks = rule_targets(config, plan_, ee, elbow, posture)
    tables = tables_as_run(plant, run["rate_hz"], config["law"], law_report)
    return RuleSetup(world, tasks, controller, law_report, targets, pushes_from(config, plan_),
                     plant.sensors(run["seed"]), plan_.track.q[0], tables)


def pushes_from(config: dict, plan_: Plan) -> list:
    """The ``[pushes]`` table's pushes over the plan after the ramp (none when it is off)."""
    p, run = config["pushes"], config["run"]
    if not p["enabled"]:
        return []
    body = pushed_body(config)
    return random_pushes(body, plan_.times[-1], seed=run["seed"], mean_interval=p["mean_interval_s"],
                         magnitude=tuple(p["magnitude_n"]), push_duration=tuple(p["duration_s"]),
                         start=run["ramp_s"], direction=push_direction(p))


def pushed_body(config: dict) -> str:
    """The body the pushes act on: ``pushes.body``, "auto" the elbow task's (else the end-effector's)."""
    body = config["pushes"]["body"]
    return (elbow_frame(config) or config["end_effector"]["frame"]) if body == "auto" else body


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
    """Each frame task's error e = x_d - x per axis on the simulator's true state (positions [m],
    then orientation [rad] for the end-effector), N x axes; a joint task's q_ref - q [rad]; and
    the end-effector's even when no task drives it (a joint-space controller). The true positions
    are added to the trace as ``truth.<task>.position``."""
    trace, world = result.trace, result.world
    ticks = len(trace)
    ee = config["end_effector"]
    frames = {"end_effector": (ee["frame"], None, 6, ee["orientation"])}
    for name, task in result.tasks.items():
        if hasattr(task, "frame"):
            frames[name] = (task.frame, task.offset, task.rows, task.orientation)
    errors = {name: plan_.track.q[:ticks] - trace["q"] for name, task in result.tasks.items()
              if not hasattr(task, "frame")}
    for name, (frame, offset, rows, orientation) in frames.items():
        positions, rotations = world.frame_poses(frame, trace["q"], offset)
        trace.columns[f"truth.{name}.position"] = positions
        error = plan_.references[frame].positions[:ticks] - positions
        if rows == 6:
            rotation_error = np.array([orientation_error(plan_.track.rotation, rotation, orientation)
                                       for rotation in rotations])
            error = np.hstack([error, rotation_error])
        errors[name] = error
    return errors


def law_errors(errors: dict, trace) -> dict:
    """The true errors of :func:`true_errors` against the targets the laws saw: a frame task's
    position rows against the target its telemetry records as governed (projected out of the
    zones, held back by the governor), e = x_g - x; the other rows and tasks as they are."""
    seen = {}
    for name, error in errors.items():
        governed, truth = f"task.{name}.governed_position", f"truth.{name}.position"
        if governed in trace and truth in trace:
            error = error.copy()
            error[:, :3] = trace[governed] - trace[truth]
        seen[name] = error
    return seen


def task_storage(task, error: np.ndarray, trace, name: str) -> np.ndarray:
    """A task's storage [J per tick] at ``error`` (its true error): an FIC's storage function with
    the controller's state, a linear impedance's 0.5 e^T K e."""
    if isinstance(task.law, FractalImpedance):
        return fic_storage(task.law.profiles, error, fic_state(trace, name))
    stiffness = np.asarray(task.law.stiffness)
    return 0.5 * np.einsum("ti,ij,tj->t", error, stiffness, error)


def fic_phases(tasks: dict, trace, rate: float, window) -> dict:
    """Each FIC task's phase statistics over the ticks in ``window`` (its telemetry in ``trace``),
    by task name (agonist.app.analysis.phase_statistics)."""
    return {name: phase_statistics(task.law.profiles, trace[f"task.{name}.error"], fic_state(trace, name), rate,
                                   window)
            for name, task in tasks.items() if isinstance(task.law, FractalImpedance)}


#: The trace column of the zones' barrier's stored energy [J].
BARRIER_ENERGY = "task.zones.energy"


def measure(config: dict, plan_: Plan, result: RuleRun) -> dict:
    """The metrics of one run: tracking on the true state (the controller's belief beside it),
    torque rates of the command, torques, energy from the true error, stability."""
    trace, world = result.trace, result.world
    ticks = len(trace)
    window = plan_.measured[:ticks]
    errors = true_errors(config, plan_, result)
    ee_error = errors["end_effector"][:, :3]
    ee_rmse = np.sqrt(np.mean(ee_error[window] ** 2, axis=0)) * 1e3
    elbow_rmse = np.sqrt(np.mean(errors["elbow"][window] ** 2, axis=0)) * 1e3 if "elbow" in errors else None
    ee_reference = plan_.references[config["end_effector"]["frame"]].positions[:ticks]
    believed = "task.end_effector.position"  # the controller's own view, where a task drives the end-effector
    belief_rmse = (rmse(ee_reference, trace[believed], window) * 1e3 if believed in trace
                   else np.full(3, np.nan))
    torque = trace["torque_joint"]
    limits = world.torque_limits
    rate = plan_.rate
    period_ticks = int(round(plan_.period * rate))
    measured_ticks = np.flatnonzero(window)
    first = np.linalg.norm(ee_error[measured_ticks[:period_ticks]], axis=1)
    last = np.linalg.norm(ee_error[measured_ticks[-period_ticks:]], axis=1)
    enough = len(measured_ticks) >= 2 * period_ticks  # growth needs two measured periods
    growth = float(np.sqrt(np.mean(last**2)) / max(np.sqrt(np.mean(first**2)), 1e-12)) if enough else float("nan")
    max_error = float(np.linalg.norm(ee_error, axis=1).max())
    finite = bool(np.all(np.isfinite(trace["q"])))
    stability = config["stability"]
    compensated = config["run"]["gravity_compensation"] or world.robot_gravity_compensation
    seen = law_errors(errors, trace)
    storage = sum((task_storage(task, seen[name], trace, name) for name, task in result.tasks.items()),
                  np.zeros(ticks))
    if BARRIER_ENERGY in trace:  # the zones' barrier stores V(d) of the clearances (as the controller saw them)
        storage = storage + trace[BARRIER_ENERGY]
    balance = energy_balance(trace, gravity_compensated=compensated, storage=storage)
    belief = energy_balance(trace, gravity_compensated=compensated)
    rates = torque_rate_summary(trace["torque_command"], trace["time"], rate, config["run"]["ramp_s"],
                                result.tables["plant"]["refused_torque_rate"])
    phases = fic_phases(result.tasks, trace, rate, trace["time"] >= config["run"]["ramp_s"])
    return {
        "law": config["law"]["kind"],
        "rule": getattr(result.tasks["end_effector"].law, "rule", None) if "end_effector" in result.tasks else None,
        "robot_gravity_compensation": world.robot_gravity_compensation,
        "obstacle": has_obstacle(config),
        "control_rate_hz": round(rate, 4),
        "ee_rmse_mm": dict(zip("xyz", ee_rmse.round(3).tolist())),
        "ee_rmse_belief_mm": dict(zip("xyz", belief_rmse.round(3).tolist())),
        "ee_max_error_mm": round(max_error * 1e3, 3),
        "elbow_rmse_mm": None if elbow_rmse is None else dict(zip("xyz", elbow_rmse.round(3).tolist())),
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
        **arm_metrics(plan_),
    }


def arm_metrics(plan_: Plan) -> dict:
    """What a summary records of the arm: its description, the nominal posture, where the path
    went and the gain design (its TOML fragment too, to paste into a configuration)."""
    return {"arm": plan_.arm.as_dict(), "nominal_posture": np.round(plan_.track.q[0], 6).tolist(),
            "placement": plan_.placement, "gain_design": plan_.design}


def arm_lines(config: dict, metrics: dict) -> list:
    """The report's lines on the arm: what ran, where the path went, where the gains came from
    (and the designed fragment), on any arm but the paper's own."""
    arm_, placement, design = metrics["arm"], metrics["placement"], metrics["gain_design"]
    if config["run"]["robot"] == PAPER_ARM and design is None and placement["centre_m"] == "paper":
        return []
    locked = ", ".join(f"{name} at {value:g}" for name, value in arm_["locked"].items()) or "none"
    lines = [f"Arm: **{config['run']['robot']}** ({len(arm_['arm_joints'])} joints; end-effector "
             f"`{arm_['end_effector']}`, elbow `{arm_['elbow'] or 'none'}`; locked: {locked}; torque limits "
             f"{' / '.join(f'{v:g}' for v in arm_['torque_limits_nm'])} N m). Path: "
             f"{config['trajectory']['kind']} centred at {placement['centre_m']} m, x{placement['scale']:g} paper "
             f"000's size; nominal posture {metrics['nominal_posture']} rad. The paper's column is the LWR 4+'s.", ""]
    lines += [f"Note: {note}." for note in arm_["notes"]] + [""]
    if design is None:
        lines += ["Gains: the configuration's profiles (Table 1's, the LWR 4+'s); `--gains auto` designs them for this "
                  "arm.", ""]
    else:
        lines += ["Gains designed for this arm and rate (paste into a configuration):", "", "```toml",
                  design["toml"].rstrip(), "```", ""]
        lines += [f"- {note}" for note in design["notes"]] + [""]
    return lines


def write_video(directory: Path, result: RuleRun, plan_: Plan, config: dict, **options) -> Path:
    """``directory/video.mp4`` of a run: the arm, the end-effector's planned path and its trail
    (``options`` are :func:`agonist.app.reports.video.write_video`'s: fps, width, height, camera)."""
    from agonist.app.reports.video import write_run_video

    frame = config["end_effector"]["frame"]
    return write_run_video(Path(directory) / "video.mp4", result.world, result.trace,
                           plan_.references[frame].positions, trail=frame, **options)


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
