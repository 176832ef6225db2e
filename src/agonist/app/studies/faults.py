"""The fault suite: paper 000's figure-of-8 on the hardware plant with the output stage on, each
fault of ``faults.toml`` run with each controller of its ``[[controllers]]`` (the FIC under the
new law and under earlier laws, and linear baselines behind the same output stage), and judged
against the outcome the configuration states before it runs (docs/theory.md, "The output stage";
docs/results/faults.md derives the expectations):

- every run: finite torques, |tau| within the torque limits, the command's rate within the rate
  limit;
- ``ride_through``: no fault latched, the true end-effector RMSE outside the fault's own recovery
  windows within tracking_factor x the fault-free run of the same controller + tracking_margin_mm,
  stable there, the output stage acting on under ``suite.limiter_budget`` of the ticks, and,
  unless an external input (a push, an obstacle, a moved target) acts, the energy balance's
  excess at most ``suite.energy_budget_j``;
- ``safe_stop``: the output stage latched the named reason within ``within_s`` of the fault;
- ``hold``: as ``safe_stop``, and the safe mode held the arm: the flange stayed within the bound
  of agonist.design.stop_distance (derived before the run, evaluated at the arm's state at the
  fault) plus HOLD_MARGIN_MM, and moved at most HOLD_MARGIN_MM over the run's last HOLD_DRIFT_S
  (no sag).

Each run writes ``<fault>/<controller>/summary.json``; the report opens with the fault x
controller matrix (a figure too), then a row per run with the measured reason of every fail and
what first made the output stage act.
"""

from __future__ import annotations

import math
import re
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import nullcontext
from dataclasses import dataclass, replace
from multiprocessing import get_context
from pathlib import Path
from typing import Callable, Optional

import mujoco
import numpy as np

from agonist._core import LinearImpedance, Sigmoid
from agonist.app.analysis import first_limiter_event
from agonist.app.experiment import RunResult, merge_overrides, register
from agonist.app.harness import arm_on_path, baselines
from agonist.app.harness.plant_law import output_stage_from, plant_from
from agonist.app.outputs import write_text
from agonist.app.progress import RUNS, ProgressBar
from agonist.app.reports import figures
from agonist.app.runs import write_run
from agonist.arm.robot import Robot
from agonist.control import Controller, OutputStage
from agonist.design.sampled_data import apply_sampled_data_law
from agonist.design.stop_distance import StopBound, stop_bound
from agonist.errors import ConfigError, UnreachableTargetError
from agonist.sim import Obstacle, Trace, World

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
    known = {"name", "set", "expect", "tracking_factor", "tracking_margin_mm", "reason", "within_s", "derivation"}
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
    elif expect in ("safe_stop", "hold"):
        reason, within = fault.get("reason"), fault.get("within_s")
        if not isinstance(reason, str) or not reason:
            raise ConfigError(f"{owner}: a safe stop needs the reason it expects (a FaultReason name)")
        if isinstance(within, bool) or not isinstance(within, (int, float)) or not 0 < within <= 10:
            raise ConfigError(f"{owner}: within_s must be a number in (0, 10] s, got {within!r}")
    else:
        raise ConfigError(f"{owner}: expect must be \"ride_through\", \"safe_stop\" or \"hold\", got {expect!r}")


#: The fields of a ``[[controllers]]`` table, by composition (the FIC's come from its ``set``).
CONTROLLER_FIELDS = {"fic": (),
                     "franka": ("translation_stiffness", "rotation_stiffness", "damping_ratio", "nullspace_stiffness",
                                "pseudo_inverse_damping"),
                     "joint_impedance": ("joint_stiffness", "damping_ratio")}


def controllers(config: dict, quick: bool = False) -> list:
    """The ``[[controllers]]`` tables ``suite.controllers`` names, in that order, checked (--quick:
    the first only)."""
    tables = {table.get("name"): table for table in config["controllers"]}
    chosen = []
    for name in config["suite"]["controllers"][:1] if quick else config["suite"]["controllers"]:
        if name not in tables:
            raise ConfigError(f"suite.controllers: unknown controller {name!r}; controllers: "
                              f"{', '.join(map(str, tables))}")
        table = tables[name]
        composition = table.get("composition")
        if composition not in CONTROLLER_FIELDS:
            raise ConfigError(f"controllers[{name!r}]: composition must be one of {tuple(CONTROLLER_FIELDS)}, got "
                              f"{composition!r}")
        known = {"name", "composition", "set", "label", "match", *CONTROLLER_FIELDS[composition]}
        missing = sorted(set(CONTROLLER_FIELDS[composition]) - set(table))
        unknown = sorted(set(table) - known)
        if missing or unknown:
            raise ConfigError(f"controllers[{name!r}]: " + "; ".join(
                part for part in (f"missing fields {missing}" if missing else "",
                                  f"unknown fields {unknown}" if unknown else "") if part))
        chosen.append(table)
    return chosen


def cases(config: dict, quick: bool = False) -> list:
    """(fault, controller table) of every run: --quick runs the quick faults with the first controller."""
    return [(fault, controller) for fault in faults(config, quick) for controller in controllers(config, quick)]


def case_config(config: dict, fault: dict, controller: dict) -> dict:
    """The configuration of one run: the controller's `set`, then the fault's, checked."""
    base = {key: value for key, value in config.items() if key not in ("faults", "suite", "controllers")}
    variant = merge_overrides(base, controller.get("set", {}), f"controllers[{controller['name']!r}].set")
    return merge_overrides(variant, fault.get("set", {}), f"faults[{fault['name']!r}].set")


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9.]+", "-", name.lower()).strip("-")


def folder(fault: dict, controller: dict) -> str:
    """``<fault>/<controller>``, the names made folder names."""
    return f"{_slug(fault['name'])}/{_slug(controller['name'])}"


def apply_faults(config: dict, setup: arm_on_path.RuleSetup, plan_: arm_on_path.Plan) -> arm_on_path.RuleSetup:
    """The ``[fault]`` table's faults and the output stage, on a prepared run."""
    fault = config["fault"]
    rate = plan_.rate
    stage = output_stage_from(config["output_stage"], rate, plant_from(config["plant"]))
    setup.controller = Controller(setup.controller, output_stage=stage)
    if fault["stop_s"] > 0:
        setup.events.append((fault["stop_s"], setup.controller.stop))
    if fault["retune_factor"] != 1.0:
        laws = [task.law for task in setup.tasks.values()]
        tree, report = setup.controller.root, setup.law_report
        postures = plan_.track.q[::arm_on_path.LAW_POSTURE_STRIDE]

        def retune() -> None:
            _retune(laws, fault["retune_factor"])
            if report is not None:  # the sampled-data law sizes a retune as it sizes a configuration
                apply_sampled_data_law(tree, report.law, postures)

        setup.events.append((fault["retune_s"], retune))
    frozen = int(round(fault["frozen_s"] * rate)) if fault["frozen_s"] > 0 else None
    burst = (int(round(fault["nan_burst_s"] * rate)), fault["nan_burst_ticks"]) if fault["nan_burst_s"] > 0 else None
    setup.sensors = replace(setup.sensors, frozen_from=frozen, nan_ticks=burst)
    if fault["start"] == "stretched":
        setup.initial_q = stretched_start(Robot.load(plan_.arm.path))
    return setup


def _retune(laws: list, factor: float) -> None:
    """Every axis of every FIC: K_0 and F_max times ``factor`` (the band unchanged); every linear
    impedance: K times ``factor`` and D times its square root (the same damping ratio)."""
    for law in laws:
        if isinstance(law, LinearImpedance):
            law.retune(law.stiffness * factor, law.damping * np.sqrt(factor))
            continue
        for axis, profile in enumerate(law.profiles):
            law.retune(axis, Sigmoid._sized(profile.stiffness * factor, profile.linear_limit, profile.saturation,
                                            profile.max_force * factor, profile.shape))


#: A fault that takes the arm off its path on purpose must have it back within this long [s] after
#: the disturbance ends: a push within 1 s of its end, a target step and the stretched start within
#: their release time plus this (docs/results/faults.md).
RECOVERY_S = 1.0


def release_speeds(law_report) -> Optional[np.ndarray]:
    """The end-effector translations' governor speeds v_gov [m/s] (x, y, z), None without a governor."""
    if law_report is None:
        return None
    speeds = [row.governor_speed for row in law_report.axes if row.task == "end_effector" and row.kind == "translation"]
    return np.array(speeds) if speeds and np.all(np.isfinite(speeds)) else None


def recovery_windows(config: dict, pushes: list, law_report, start_offset, replan_speed=None) -> list:
    """The intervals [(start, end, what)] [s] a fault's own disturbance may keep the arm off its
    path: each push from its start to RECOVERY_S after its end; a target step from the step for the
    step's release time plus RECOVERY_S (the slower of the governor's release, the y axis's, and
    the re-planned references' ``replan_speed`` [m/s]; each 0 when absent); a start away from the
    path from 0 for its offset (``start_offset``, per axis [m]) over the release speeds plus
    RECOVERY_S."""
    fault = config["fault"]
    speeds = release_speeds(law_report)
    windows = [(push.start, push.start + push.duration + RECOVERY_S, "push") for push in pushes]
    if fault["target_step_m"]:
        step = abs(fault["target_step_m"])
        release = max(0.0 if speeds is None else step / speeds[1], 0.0 if not replan_speed else step / replan_speed)
        windows.append((fault["target_step_s"], fault["target_step_s"] + release + RECOVERY_S, "target step"))
    if fault["start"] != "planned":
        release = 0.0 if speeds is None else float(np.max(np.abs(start_offset) / speeds))
        windows.append((0.0, release + RECOVERY_S, "start"))
    return windows


def recovered_metrics(config: dict, plan_: arm_on_path.Plan, trace, windows: list) -> dict:
    """The end-effector's tracking outside the fault's windows, on the true state: the 3-D RMSE
    [mm] over the measured ticks and the largest error [mm] after the ramp, and the windows."""
    times = np.asarray(trace["time"])
    ticks = len(times)
    reference = plan_.references[config["end_effector"]["frame"]].positions[:ticks]
    error = np.linalg.norm(reference - np.asarray(trace["truth.end_effector.position"]), axis=1)
    inside = np.zeros(ticks, bool)
    for start, end, _ in windows:
        inside |= (times >= start) & (times < end)
    measured = plan_.measured[:ticks] & ~inside
    after_ramp = (times >= config["run"]["ramp_s"]) & ~inside
    nan = float("nan")
    return {"recovery_windows": [{"from_s": round(start, 4), "to_s": round(end, 4), "what": what}
                                 for start, end, what in windows],
            "recovered_rmse_mm": float(np.sqrt(np.mean(error[measured] ** 2)) * 1e3) if measured.any() else nan,
            "recovered_max_error_mm": float(error[after_ramp].max() * 1e3) if after_ramp.any() else nan}


def onset_s(config: dict) -> Optional[float]:
    """When the run's fault begins [s] (None for faults present all along)."""
    fault = config["fault"]
    for key, active in (("frozen_s", fault["frozen_s"] > 0), ("nan_burst_s", fault["nan_burst_s"] > 0),
                        ("stop_s", fault["stop_s"] > 0),
                        ("target_step_s", fault["target_step_m"] != 0), ("retune_s", fault["retune_factor"] != 1.0)):
        if active:
            return float(fault[key])
    return None


#: The stiffness fields a matched baseline scales together, by composition.
STIFFNESS_FIELDS = {"franka": ("translation_stiffness", "rotation_stiffness"), "joint_impedance": ("joint_stiffness",)}


def matched_controllers(config: dict, chosen: list) -> list:
    """``chosen`` with each baseline that has ``match`` (the name of another controller) given the
    stiffness at which its fault-free RMSE meets that controller's: its stiffness fields, scaled
    together by ``baselines.matched_scale``; the table records ``matched`` (the target, the scale
    and the RMSE reached)."""
    none = next(fault for fault in config["faults"] if fault["name"] == "none")
    tables = {table["name"]: table for table in config["controllers"]}
    resolved = []
    for table in chosen:
        if "match" not in table:
            resolved.append(table)
            continue
        if table["match"] not in tables:
            raise ConfigError(f"controllers[{table['name']!r}].match: unknown controller {table['match']!r}")
        target = _norm(simulate_case(config, none, tables[table["match"]])[2]["ee_rmse_mm"])
        fields = STIFFNESS_FIELDS[table["composition"]]

        def scaled(scale: float, table=table, fields=fields) -> dict:
            return {**table, **{name: (np.asarray(table[name], float) * scale).tolist() for name in fields}}

        def evaluate(scale: float, scaled=scaled) -> tuple:
            metrics = simulate_case(config, none, scaled(scale))[2]
            counts = metrics["output_stage_counts"] or {}
            acted = max(counts.get("saturated", 0), counts.get("rate_limited", 0)) - _soft_start_ticks(config, metrics)
            clean = not metrics["safe_stop"] and acted <= config["suite"]["limiter_budget"] * counts.get("ticks", 1)
            return _norm(metrics["ee_rmse_mm"]), clean

        scale, rmse = baselines.matched_scale(target, evaluate)
        resolved.append({**scaled(scale), "matched": {"to": table["match"], "target_rmse_mm": round(target, 3),
                                                      "scale": round(scale, 4), "rmse_mm": round(rmse, 3)}})
    return resolved


@dataclass(frozen=True)
class ReleasedStep:
    """A path whose positions move by ``offset`` [m] from ``at`` [s] on, released at ``speed``
    [m/s]: what the posture optimizer plans the whole arm for when the end-effector's target
    steps (every task's reference comes from the optimizer's q_ref of the end-effector target)."""

    path: object
    at: float
    offset: np.ndarray
    speed: float

    @property
    def rotation(self):
        return self.path.rotation

    @property
    def period(self) -> float:
        return self.path.period

    def sample(self, times) -> tuple:
        positions, velocities = self.path.sample(times)
        distance = float(np.linalg.norm(self.offset))
        share = np.clip((np.asarray(times, float) - self.at) * self.speed / distance, 0.0, 1.0)
        moving = (share > 0.0) & (share < 1.0)
        return (positions + share[:, None] * self.offset,
                velocities + moving[:, None] * (self.speed / distance) * self.offset)


#: A target step the arm cannot reach is shrunk by this factor until the stepped path is reachable ...
STEP_SHRINK = 0.8
#: ... at most this many times (down to about 1 cm from 0.3 m).
STEP_TRIES = 16


def stepped_plan(config: dict, plan_: arm_on_path.Plan) -> tuple:
    """The plan of a target step (``fault.target_step_m`` along +y at ``fault.target_step_s``): the
    end-effector's commanded target steps at once (the controller's governor, if any, releases it),
    and the arm's other references are planned again for the stepped path released at the path's
    own peak speed, as a posture optimizer in the loop would (the elbow does not hold the posture
    of the old target). Tracking is measured against the commanded step. A step that takes the path
    out of the arm's reach (the posture optimizer cannot reach a sample) is tried along -y too, and
    shrunk by STEP_SHRINK until it fits: on the LWR 4+ a 0.3 m step puts the figure-of-8's upper end 0.82 m from the
    shoulder, beyond the arm's 0.79 m. Returns (the plan, the release speed of the re-planned
    references [m/s], the step [m] the arm can follow)."""
    fault, frame = config["fault"], config["end_effector"]["frame"]
    robot = Robot.load(plan_.arm.path)
    reference = plan_.references[frame]
    speed = float(np.max(np.linalg.norm(reference.velocities[:, :3], axis=1)))
    path, _ = arm_on_path.placed_path(config, robot)
    size = float(fault["target_step_m"])
    replanned = None
    for _ in range(STEP_TRIES):
        for step in (size, -size):  # along +y, else along -y
            offset = np.array([0.0, step, 0.0])
            try:
                replanned = arm_on_path.plan(config, robot, ReleasedStep(path, fault["target_step_s"], offset, speed))
                break
            except UnreachableTargetError:
                continue
        if replanned is not None:
            break
        size *= STEP_SHRINK
    else:
        raise ConfigError(f"fault.target_step_m = {fault['target_step_m']:g}: no step along +-y down to "
                          f"{size / STEP_SHRINK:.3g} m keeps the path within the arm's reach")
    replanned.placement, replanned.design = plan_.placement, plan_.design
    stepped = reference.positions + (plan_.times >= fault["target_step_s"])[:, None] * offset
    replanned.references[frame] = reference._replace(positions=stepped)
    return replanned, speed, step


#: The unsensed obstacle on any arm: a box under the forearm where the end-effector's path is lowest,
#: at this share of the way from the elbow to the flange ...
FOREARM_SHARE = 0.375
#: ... with these half-sizes [m]: along x (the path's depth), across (y), and in height ...
FOREARM_BOX = (0.06, 0.2, 0.1)
#: ... and reaching this deep into the arm there [m] (its smallest signed distance to the arm's
#: geometry is minus this): on the LWR 4+, figure8-obstacle's box (centre (0.39, 0, 0.31)) reaches
#: 19 mm into link 5, and the rule puts it within 4 mm of that box.
FOREARM_PENETRATION = 0.019
#: Bisections of the box's height.
FOREARM_BISECTIONS = 30


def _penetration(world: World, name: str, centre) -> float:
    """How deep the obstacle geom ``name`` of ``world``, moved to ``centre`` [m], reaches into the
    arm's geometry at the world's posture [m] (the negative of their smallest signed distance;
    negative when they do not touch)."""
    model, data = world.model, world.data
    obstacle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    model.geom_pos[obstacle] = centre
    mujoco.mj_kinematics(model, data)
    distances = [mujoco.mj_geomDistance(model, data, obstacle, geom, 1.0, np.zeros(6)) for geom in range(model.ngeom)
                 if geom != obstacle and model.geom_bodyid[geom] != 0]
    return -float(min(distances))


def forearm_box(config: dict, plan_: arm_on_path.Plan) -> dict:
    """An ``[[obstacles]]`` table for the planned arm (see FOREARM_SHARE): the box the forearm
    slides over where the end-effector's path is lowest, under the line from the elbow to the
    flange there and as deep into the arm as figure8-obstacle's box reaches into the LWR 4+'s."""
    elbow = arm_on_path.elbow_frame(config)
    if elbow is None:
        raise ConfigError("fault.obstacle = \"forearm\" needs an elbow task (the forearm runs from the elbow)")
    flange = plan_.references[config["end_effector"]["frame"]].positions
    lowest = int(np.argmin(flange[:, 2]))
    start = plan_.references[elbow].positions[lowest]
    point = start + FOREARM_SHARE * (flange[lowest] - start)

    def box(top: float) -> dict:
        centre = [point[0], point[1], top - FOREARM_BOX[2]]
        return {"shape": "box", "size": list(FOREARM_BOX), "position": np.round(centre, 4).tolist(), "name": "box"}

    low, high = point[2] - 0.5, point[2]  # the top: clear of the arm, then through the forearm's axis
    world = World(plan_.arm.path, obstacles=[Obstacle(**box(low))])  # compiled once; the box moves in it
    world.reset(plan_.track.q[lowest])
    for _ in range(FOREARM_BISECTIONS):
        middle = 0.5 * (low + high)
        deeper = _penetration(world, "box", box(middle)["position"]) > FOREARM_PENETRATION
        low, high = (low, middle) if deeper else (middle, high)
    return box(low)


def simulate_case(config: dict, fault: dict, controller: dict, build: Optional[Callable] = None) -> tuple:
    """Plans, prepares, applies the fault, simulates and measures one case; returns (the
    configuration as run, the trace, the metrics) (the judge's facts included, not its verdict)."""
    variant = case_config(config, fault, controller)
    variant, plan_ = arm_on_path.plan_arm(variant)
    replan_speed = None
    if variant["fault"]["target_step_m"]:
        plan_, replan_speed, variant["fault"]["target_step_m"] = stepped_plan(variant, plan_)
    if variant["fault"]["obstacle"] == "forearm":
        variant["obstacles"] = [forearm_box(variant, plan_)]
    rule = variant["run"]["rules"][0]
    setup = arm_on_path.prepare_rule(variant, plan_, rule)
    if controller["composition"] != "fic":
        setup = baselines.baseline_setup(variant, plan_, setup, controller)
    if build is not None:
        setup.controller = build(variant, setup)
    setup = apply_faults(variant, setup, plan_)
    result = arm_on_path.run_setup(setup, plan_)
    metrics = arm_on_path.measure(variant, plan_, result)
    metrics.update(output_metrics(variant, result, setup.controller, plan_.rate))
    start_offset = (plan_.references[variant["end_effector"]["frame"]].positions[0]
                    - result.trace["truth.end_effector.position"][0])
    metrics.update(recovered_metrics(variant, plan_, result.trace,
                                     recovery_windows(variant, setup.pushes, setup.law_report, start_offset,
                                                      replan_speed)))
    if fault["expect"] == "hold":
        bound = hold_bound(variant, plan_, result.trace, setup.controller.output_stage)
        metrics.update(hold_bound=bound.as_dict(), **hold_metrics(result.trace, onset_s(variant)))
    expected = _expected(fault)
    if replan_speed is not None:
        step = variant["fault"]["target_step_m"]
        expected += f"; the step, {step:.3g} m, the largest within the arm's reach"
        metrics["target_step_m"] = step
    metrics.update(fault=fault["name"], controller=controller["name"], composition=controller["composition"],
                   rule=rule if controller["composition"] == "fic" else None, expected=expected)
    return variant, result.trace, metrics


def run_case(name: str, config: dict, fault: dict, controller: dict, out_dir: str, free: Optional[dict] = None,
             build: Optional[Callable] = None) -> tuple:
    """One run (a worker's job): ``simulate_case``, then the judge against the fault-free run of the
    same controller (``free``; None: this is it), and the summary. ``build(config, setup)`` may
    replace the controller's tree (a test's broken law). Returns (fault name, controller name,
    metrics)."""
    variant, trace, metrics = simulate_case(config, fault, controller, build)
    passed, verdict = judge(config, fault, metrics, metrics if free is None else free)
    metrics.update(passed=passed, verdict=verdict)
    directory = Path(out_dir) / folder(fault, controller)
    summary = {"experiment": name, **variant, "fault": fault, "controller": controller}
    write_run(directory, _summary_trace(trace), summary, metrics)
    return fault["name"], controller["name"], metrics


def _summary_trace(trace):
    """The trace a summary keeps beside it: decimated to every 10th tick (figures read the
    full one in memory; this one is for a later look)."""
    return Trace({name: values[::10] for name, values in trace.columns.items()}, trace.meta)


def _expected(fault: dict) -> str:
    if fault["expect"] == "safe_stop":
        return f"safe stop ({fault['reason']} within {fault['within_s']:g} s)"
    if fault["expect"] == "hold":
        return (f"hold ({fault['reason']} within {fault['within_s']:g} s; the flange within its bound + "
                f"{HOLD_MARGIN_MM:g} mm, no sag)")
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
    soft_start_s = (float(np.max(limits)) / config["output_stage"]["max_torque_rate_nm_per_s"]
                    if config["output_stage"]["soft_start"] else 0.0)
    rest_band = 1e-2 if config["law"]["rest_band"] == "auto" else float(config["law"]["rest_band"])
    return {"first_limiter_event": first_limiter_event(trace, limits, soft_start_s, rest_band),
            "fault_reason": controller.fault_reason.name,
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
    if fault["expect"] in ("safe_stop", "hold"):
        _judge_safe_stop(fault, metrics, failures)
    if fault["expect"] == "hold":
        _judge_hold(metrics, failures)
    if fault["expect"] == "ride_through":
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


def _judge_hold(metrics: dict, failures: list) -> None:
    bound = metrics["hold_bound"]["bound_m"] * 1e3 + HOLD_MARGIN_MM
    if not metrics["hold_motion_mm"] <= bound:
        failures.append(f"the flange moved {metrics['hold_motion_mm']:.1f} mm, above its bound {bound:.1f} mm")
    if not metrics["hold_drift_mm"] <= HOLD_MARGIN_MM:
        failures.append(f"sagged {metrics['hold_drift_mm']:.1f} mm in the last {HOLD_DRIFT_S:g} s")


#: A hold's allowance [mm] beyond its derived bound, and the most it may drift at the end (sag) ...
HOLD_MARGIN_MM = 2.0
#: ... over the run's last this long [s].
HOLD_DRIFT_S = 1.0


def hold_bound(config: dict, plan_: arm_on_path.Plan, trace, output_stage: OutputStage) -> StopBound:
    """The bound on the flange's motion after a stop or a frozen state (agonist.design.stop_distance,
    whose formula is fixed before the run) behind the run's ``output_stage``, at the arm's true
    state at the fault's onset in ``trace`` (q, dq, and ddq by central differences): released to
    the brakes when no state arrives (a frozen one), else held."""
    fault = config["fault"]
    onset = onset_s(config)
    if onset is None or not (fault["stop_s"] > 0 or fault["frozen_s"] > 0):
        raise ConfigError("expect = \"hold\" needs a stop (fault.stop_s) or a frozen state (fault.frozen_s)")
    robot = Robot.load(plan_.arm.path)
    stage = output_stage.build(robot)
    q, dq, k = np.asarray(trace["q"]), np.asarray(trace["dq"]), int(round(onset * plan_.rate))
    ddq = (dq[k + 1] - dq[k - 1]) * plan_.rate / 2.0
    frozen = fault["frozen_s"] > 0
    return stop_bound(robot, stage, config["end_effector"]["frame"], q[k], dq[k], ddq,
                      stage.stale_ticks / plan_.rate if frozen else 0.0, released=frozen)


def hold_metrics(trace, onset: float) -> dict:
    """The flange's largest distance [mm] from where it was at ``onset`` [s], on the true state, and
    how far it moved over the last HOLD_DRIFT_S."""
    times = np.asarray(trace["time"])
    position = np.asarray(trace["truth.end_effector.position"])
    start, last = int(np.searchsorted(times, onset)), int(np.searchsorted(times, times[-1] - HOLD_DRIFT_S))
    return {"hold_motion_mm": float(np.max(np.linalg.norm(position[start:] - position[start], axis=1)) * 1e3),
            "hold_drift_mm": float(np.linalg.norm(position[-1] - position[last]) * 1e3)}


def _judge_ride_through(config: dict, fault: dict, metrics: dict, free: Optional[dict], failures: list) -> None:
    """Tracking is judged outside the fault's own recovery windows (``recovery_windows``): the
    largest error after the ramp against stability.max_error_m, the RMSE against the fault-free run."""
    if metrics["safe_stop"]:
        failures.append(f"safe stop ({metrics['fault_reason']} at {metrics['safe_mode_from_s']:.3f} s)")
    largest = metrics["recovered_max_error_mm"]
    if not metrics["recovery_windows"]:
        if not metrics["stable"]:
            failures.append(f"unstable (max error {metrics['ee_max_error_mm']:.0f} mm, "
                            f"growth {metrics['error_growth']:g})")
    elif not (metrics["all_torques_finite"] and largest <= config["stability"]["max_error_m"] * 1e3):
        failures.append(f"unstable (max error {largest:.0f} mm outside the fault's windows)")
    rmse = metrics["recovered_rmse_mm"]
    if free is not None and fault["name"] != "none":
        bound = fault.get("tracking_factor", 1.0) * _norm(free["ee_rmse_mm"]) + fault.get("tracking_margin_mm", 0.0)
        if not rmse <= bound:
            failures.append(f"RMSE {rmse:.2f} mm above {bound:.2f} mm")
    counts = metrics["output_stage_counts"] or {}
    acted = max(counts.get("saturated", 0), counts.get("rate_limited", 0))
    budget = config["suite"]["limiter_budget"]
    soft_start = _soft_start_ticks(config, metrics)
    if counts.get("ticks") and acted - min(acted, soft_start) > budget * counts["ticks"]:
        failures.append(f"the limiter acted on {100 * acted / counts['ticks']:.1f} % of the ticks")
    budget_j = config["suite"]["energy_budget_j"]
    if not metrics["external_input"] and not metrics["energy_excess_j"] <= budget_j:
        failures.append(f"energy excess {metrics['energy_excess_j']:.2g} J above {budget_j:g} J")


def _soft_start_ticks(config: dict, metrics: dict) -> int:
    """The ticks the soft start's ramp may take (the limiter's acts in them do not count)."""
    stage = config["output_stage"]
    return math.ceil(float(np.max(metrics["torque_limits_nm"])) / stage["max_torque_rate_nm_per_s"]
                     * metrics["control_rate_hz"]) if stage["soft_start"] else 0


def _norm(rmse: dict) -> float:
    """The 3-D RMSE [mm] of per-axis RMSEs."""
    return float(np.sqrt(sum(value**2 for value in rmse.values())))


def run(name: str, config: dict, out_dir: Path, progress: bool = False, workers: int = 2, quick: bool = False,
        build: Optional[Callable] = None, **_options) -> RunResult:
    """Runs every case on ``workers`` processes, judges each, writes the report. An interrupted
    suite keeps (and reports) the runs that finished."""
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    chosen = matched_controllers(config, controllers(config, quick))
    grid = [(fault, controller) for fault in faults(config, quick) for controller in chosen]
    results: dict = {}
    interrupted = False
    try:
        with ProgressBar(desc=name, **RUNS) if progress else nullcontext() as bar:
            if workers == 1 or build is not None:
                for fault, controller in grid:  # the fault-free runs come first
                    free = None if fault["name"] == "none" else results[("none", controller["name"])]
                    _collect(results, run_case(name, config, fault, controller, str(out_dir), free, build), bar,
                             len(grid))
            else:
                with ProcessPoolExecutor(max_workers=min(workers, len(grid)), mp_context=get_context("spawn")) as pool:
                    for phase in (True, False):  # the fault-free runs, then every fault judged against them
                        jobs = [pool.submit(run_case, name, config, fault, controller, str(out_dir),
                                            None if phase else results[("none", controller["name"])])
                                for fault, controller in grid if (fault["name"] == "none") == phase]
                        for future in as_completed(jobs):
                            _collect(results, future.result(), bar, len(grid))
    except KeyboardInterrupt:
        interrupted = True
    judged = {}
    for (fault_name, controller_name), metrics in results.items():
        if interrupted:
            metrics["interrupted"] = True
        judged[f"{fault_name}/{controller_name}"] = metrics
    files = [out_dir / "report.md"]
    if results:
        files.append(figures.fault_matrix(out_dir / "fault_matrix.png", _matrix(grid, results)))
    text = report(name, config, grid, results, interrupted)
    write_text(out_dir / "report.md", text)
    return RunResult(judged or {"interrupted": {"interrupted": True}}, text, files)


def _collect(results: dict, outcome: tuple, bar, total: int) -> None:
    """Keeps a run's metrics and moves the progress bar (None: no bar) to its count of ``total``."""
    fault_name, controller_name, metrics = outcome
    results[(fault_name, controller_name)] = metrics
    if bar is not None:
        bar(len(results), total)


def _matrix(grid: list, results: dict) -> dict:
    """{"faults": [...], "controllers": [...], "cells": {(fault, controller): (passed, short reason)}}."""
    fault_names = list(dict.fromkeys(fault["name"] for fault, _ in grid))
    controller_names = list(dict.fromkeys(controller.get("label", controller["name"]) for _, controller in grid))
    cells = {}
    for fault, controller in grid:
        metrics = results.get((fault["name"], controller["name"]))
        if metrics is not None:
            cells[(fault["name"], controller.get("label", controller["name"]))] = (
                bool(metrics.get("passed")), "pass" if metrics.get("passed") else short_reason(metrics["verdict"]))
    return {"faults": fault_names, "controllers": controller_names, "cells": cells}


def describe(controller: dict) -> str:
    """A controller of the suite in one line: its composition, its settings and, for a matched
    baseline, the stiffness it was given and the RMSE it reached."""
    text = f"**{controller.get('label', controller['name'])}** ({controller['composition']})"
    if controller.get("set"):
        text += ": " + ", ".join(f"{key} = {value}" for key, value in controller["set"].items())
    def shown(value) -> str:
        if isinstance(value, list):
            return "[" + ", ".join(shown(item) for item in value) + "]"
        return f"{value:.4g}" if isinstance(value, float) else str(value)

    fields = [f"{name} = {shown(controller[name])}" for name in CONTROLLER_FIELDS[controller["composition"]]
              if name in controller]
    if fields:
        text += ": " + ", ".join(fields)
    matched = controller.get("matched")
    if matched:
        short = matched["rmse_mm"] > matched["target_rmse_mm"]
        text += (f"; stiffness x {matched['scale']:g} of its table's, where its fault-free RMSE is "
                 f"{matched['rmse_mm']:g} mm against {matched['to']}'s {matched['target_rmse_mm']:g} mm"
                 + (" (the closest a run the interface holds comes)" if short else ""))
    return text


def short_reason(verdict: str) -> str:
    """The first failure of a verdict in a word or two (for the matrix)."""
    first = verdict.split(";")[0].strip()
    for prefix, word in (("safe stop (", "stop: "), ("stopped for ", "stop: "), ("unstable", "unstable"),
                         ("RMSE", "RMSE"), ("the limiter", "limiter"), ("energy", "energy"), ("rate", "rate"),
                         ("|tau|", "torque"), ("the flange moved", "moved"), ("sagged", "sag")):
        if first.startswith(prefix):
            return word + (first[len(prefix):].split(" ")[0].rstrip(",") if word.startswith("stop") else "")
    return first[:20]


def report(name: str, config: dict, grid: list, results: dict, interrupted: bool) -> str:
    """The fault x controller matrix (pass, or the first failure), the pass counts per controller,
    then a row per run with the expectation, the measured reason and what first made the output
    stage act."""
    matrix = _matrix(grid, results)
    columns = matrix["controllers"]
    lines = [f"## {name}", "", *(arm_on_path.arm_lines(config, next(iter(results.values()))) if results else []),
             "The figure-of-8 on the hardware plant with the output stage on; each fault is judged against the "
             "expectation its configuration states. RMSE: the end-effector's on the true state, 3-D, outside the "
             f"fault's own recovery windows (a push until {RECOVERY_S:g} s after it ends, a target step or a start "
             f"away from the path for their release time plus {RECOVERY_S:g} s). Acted: the ticks the saturation / "
             "rate limiter acted on; first event: what first made it act (docs/results/faults.md). The matrix "
             "is also a figure (fault_matrix.png).", "",
             "| fault | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for fault_name in matrix["faults"]:
        cells = [matrix["cells"].get((fault_name, column)) for column in columns]
        lines.append(f"| {fault_name} | " + " | ".join(
            "" if cell is None else ("pass" if cell[0] else f"**{cell[1]}**") for cell in cells) + " |")
    passes = {column: [cell[0] for (_, c), cell in matrix["cells"].items() if c == column] for column in columns}
    lines.append("| **passed** | " + " | ".join(f"**{sum(passes[c])} of {len(passes[c])}**" for c in columns) + " |")
    lines += ["", "Controllers:", ""] + [f"- {describe(controller)}" for controller in
                                         dict((c["name"], c) for _, c in grid).values()]
    lines += ["", "| fault | controller | expected | RMSE [mm] | max rate [N m/s] | reason | acted (sat. / rate) "
              "| first event | verdict |", "|---|---|---|---|---|---|---|---|---|"]
    passed = total = 0
    for fault, controller in grid:
        metrics = results.get((fault["name"], controller["name"]))
        if metrics is None:
            continue
        counts_ = metrics["output_stage_counts"] or {}
        total += 1
        passed += bool(metrics.get("passed"))
        verdict = "pass" if metrics.get("passed") else f"**fail**: {metrics.get('verdict')}"
        event = metrics.get("first_limiter_event")
        first = "none" if event is None else f"{event['kind']} at {event['time_s']:.3f} s" + (
            f" ({event['task']} {event['axis']})" if event.get("task") else "")
        lines.append(f"| {fault['name']} | {controller.get('label', controller['name'])} | {metrics['expected']} "
                     f"| {metrics['recovered_rmse_mm']:.2f} | {metrics['max_command_rate_nm_per_s']:.0f} "
                     f"| {metrics['fault_reason']} | {counts_.get('saturated', 0)} / {counts_.get('rate_limited', 0)} "
                     f"| {first} | {verdict} |")
    lines += ["", f"**{passed} of {total} runs pass.**"]
    if interrupted:
        lines += ["", "**Interrupted** (Ctrl-C): the table covers only the runs that finished; no check of the "
                      "suite as a whole is a pass."]
    return "\n".join(lines) + "\n"


register("faults", "the fault suite: every fault on the hardware plant, with the FIC's laws and linear baselines "
         "side by side, judged against its stated expectation", "faults")(
    lambda config, out_dir, progress=False, workers=2, quick=False, **_options: run(
        "faults", config, out_dir, progress, workers, quick))
