"""The singularity study (beyond the papers): the end-effector reference runs along a straight
line outward from the shoulder until the elbow is nearly straight (the arm's boundary) and back
(``line``); ``stretched`` starts at that boundary with the elbow 0.02 rad from straight and runs
the line inward and back; ``upright`` starts 0.02 rad from the arm straight up on every joint
(the fault suite's stretched start) with the outward line. Superposition of the end-effector and
elbow FICs (J^T h, no inversion), the end-effector FIC alone, nullspace projection (the elbow's
FIC projected, W = I and W = M) and Franka's Cartesian impedance example (damped pseudo-inverse
nullspace) run on the hardware plant behind an output stage, with and without its torque-rate
limit; its ``stalled`` status counts the time an error stays above a bound while the arm stays
still. This tests the papers' claim that superposition is robust at singularities because it
inverts nothing, and whether any composition stalls there."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agonist.app.analysis import energy_balance, torque_rate_summary
from agonist.app.experiment import RunResult, register
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import output_stage_from, plant_from, tables_as_run
from agonist.app.outputs import write_text
from agonist.app.runs import write_run
from agonist.app.studies.faults import STRETCHED_OFFSET_RAD
from agonist.app.studies.faults import _summary_trace as decimated
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.control import (
    CartesianImpedance,
    Controller,
    NullspaceProjection,
    Superposition,
    critical_damping,
)
from agonist.planning import LWR4_FIGURE_EIGHT_POSTURE, LWR4_FIGURE_EIGHT_ROTATION, Line
from agonist.sim import TargetSchedule, simulate

#: The compositions' labels in the report, in the order of the configuration's list.
LABELS = {"superposition": "superposition (EE + elbow)", "end_effector": "EE alone",
          "projection_identity": "projection W = I", "projection_mass": "projection W = M",
          "franka_example": "Franka example (K 200 / 10)", "franka_table1": "Franka, Table 1 K"}
#: The frames the line is laid out with: the shoulder (joint 2), the elbow (joint 4) and the
#: wrist (joint 6) of the LWR 4+, whose shoulder-to-wrist distance depends on the elbow alone.
SHOULDER, ELBOW, WRIST = "link2", "link4", "link6"
#: The elbow joint (joint 4, index 3): the arm is stretched when it is 0.
ELBOW_JOINT = 3


def boundary_line(config: dict, robot: Robot, from_boundary: bool = False) -> Line:
    """The line between the figure-of-8's centre (the flange at LWR4_FIGURE_EIGHT_POSTURE) and,
    along the shoulder-to-wrist direction, the point where the elbow joint's angle is
    ``trajectory.elbow_angle_rad`` (0 is fully stretched): out and back from the centre, or
    (``from_boundary``) in and back out from the boundary; at ``trajectory.peak_speed`` with
    the figure-of-8's constant orientation (the wrist keeps its offset from the flange, so it
    moves along the same line)."""
    frame = config["end_effector"]["frame"]
    robot = robot.copy()
    robot.update(np.zeros(robot.nq))
    shoulder = robot.frame_position(SHOULDER)
    upper = np.linalg.norm(robot.frame_position(ELBOW) - shoulder)
    fore = np.linalg.norm(robot.frame_position(WRIST) - robot.frame_position(ELBOW))
    robot.update(LWR4_FIGURE_EIGHT_POSTURE)
    start, wrist = robot.frame_position(frame), robot.frame_position(WRIST)
    direction = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    angle = config["trajectory"]["elbow_angle_rad"]
    reach = np.sqrt(upper**2 + fore**2 + 2 * upper * fore * np.cos(angle))
    stroke = reach - np.linalg.norm(wrist - shoulder)
    return Line(centre=start + direction * stroke / 2, direction=-direction if from_boundary else direction,
                stroke=stroke, peak_speed=config["trajectory"]["peak_speed"], rotation=LWR4_FIGURE_EIGHT_ROTATION,
                ramp=config["run"]["ramp_s"])


def initial_posture(plan_: arm_on_path.Plan, case: str) -> np.ndarray:
    """The run's start: the planned one on the line; for ``stretched`` the planned start at the
    boundary with the elbow joint STRETCHED_OFFSET_RAD from straight (the stretched posture); for
    ``upright`` the fault suite's stretched start, every joint STRETCHED_OFFSET_RAD from the arm
    straight up (far from the line's start)."""
    if case == "upright":
        return np.full(len(plan_.track.q[0]), STRETCHED_OFFSET_RAD)  # every joint at zero is straight up
    q = plan_.track.q[0].copy()
    if case == "stretched":
        q[ELBOW_JOINT] = np.copysign(STRETCHED_OFFSET_RAD, q[ELBOW_JOINT])
    return q


@dataclass
class Composed:
    """One composition of one run: the controller (behind its output stage) and its tasks."""

    controller: Controller
    tasks: dict  # name -> FrameTask, the tasks whose true error is measured
    posture: object  # the Franka baseline's posture JointTask, or None


#: The output stage's r_max for a limit of "none" [N m/s]: no command of an arm changes this fast.
UNLIMITED_RATE = 1e12


@dataclass(frozen=True)
class RunSpec:
    """One run of the study: the start case, the output stage's torque-rate limit (a number
    [N m/s], or "none"), the FIC law, the composition and the FIC rule ("none" for Franka's)."""

    case: str
    limit: object
    law: str
    composition: str
    rule: str

    @property
    def key(self) -> str:
        """``case/limit/law/composition/rule``, the run's folder."""
        limit = self.limit if self.limit == "none" else f"{self.limit:g}"
        return f"{self.case}/rate-{limit}/{self.law}/{self.composition}/{self.rule}"

    @property
    def max_torque_rate(self) -> float:
        return UNLIMITED_RATE if self.limit == "none" else float(self.limit)

    def configured(self, config: dict) -> dict:
        """``config`` with this run's law and rate limit."""
        return {**config, "law": {**config["law"], "kind": self.law if self.law != "none" else config["law"]["kind"]},
                "output_stage": {**config["output_stage"], "max_torque_rate_nm_per_s": self.max_torque_rate}}


def compose(config: dict, name: str, rule: str, robot: Robot, plan_: arm_on_path.Plan, plant) -> Composed:
    """The controller ``name`` of the study (see LABELS) on ``robot``, behind the output stage."""
    table = config["output_stage"]
    stage = output_stage_from(table, plan_.rate, plant, stall_error=table["stall_error"],
                              stall_speed=table["stall_speed"], stall_time=table["stall_time"],
                              sustained_limit_share=table["sustained_limit_share"])
    if name.startswith("franka"):
        root = franka(config, name, robot, plan_)
        return Composed(Controller(root, output_stage=stage), {"end_effector": root.task}, root.posture)
    ee, elbow, _, _, _ = arm_on_path.build_controller(config, robot, rule, plan_, plant)
    gravity = config["run"]["gravity_compensation"]
    roots = {"superposition": lambda: Superposition([ee, elbow], gravity),
             "end_effector": lambda: Superposition([ee], gravity),
             "projection_identity": lambda: NullspaceProjection(ee, elbow, "identity", gravity),
             "projection_mass": lambda: NullspaceProjection(ee, elbow, "mass", gravity)}
    tasks = {"end_effector": ee} if name == "end_effector" else {"end_effector": ee, "elbow": elbow}
    return Composed(Controller(roots[name](), output_stage=stage), tasks, None)


def franka(config: dict, name: str, robot: Robot, plan_: arm_on_path.Plan) -> CartesianImpedance:
    """Franka's example at its own gains (``franka_example``: D = 2 sqrt(K)) or at Table 1's
    stiffness K_0 with D = 2 zeta sqrt(K m_eff) (``franka_table1``), m_eff the smallest along the
    plan; the nullspace posture is the planned start."""
    table, ee = config["franka"], config["end_effector"]
    options = dict(nullspace_stiffness=table["nullspace_stiffness"], coriolis=True,
                   pseudo_inverse_damping=table["pseudo_inverse_damping"], orientation=ee["orientation"])
    posture = plan_.track.q[0]
    if name == "franka_example":
        return CartesianImpedance.franka_example(robot, ee["frame"], posture, table["translation_stiffness"],
                                                 table["rotation_stiffness"], **options)
    k_translation, k_rotation = ee["translation"]["stiffness"], ee["rotation"]["stiffness"]
    stiffness = np.array([k_translation] * 3 + [k_rotation] * 3)
    probe = CartesianImpedance.franka_example(robot, ee["frame"], posture, k_translation, k_rotation, **options)
    damping = critical_damping(probe.task, stiffness, plan_.track.q[::arm_on_path.LAW_POSTURE_STRIDE],
                               table["damping_ratio"])
    return CartesianImpedance.franka_example(robot, ee["frame"], posture, k_translation, k_rotation, damping,
                                             **options)


def simulate_case(config: dict, plan_: arm_on_path.Plan, spec: RunSpec, duration: float):
    """One run (``config`` already ``spec.configured``): (trace, world, Composed, tables)."""
    run = config["run"]
    plant = plant_from(config["plant"])
    path = models.resolve(run["robot"])
    believed = Robot.from_mjcf(path).scaled(config["model_error"]["lengths"], config["model_error"]["masses"])
    composed = compose(config, spec.composition, spec.rule, believed, plan_, plant)
    world = plant.world(path, plan_.rate)
    ee_reference = plan_.references[config["end_effector"]["frame"]]
    elbow_reference = plan_.references[config["elbow"]["frame"]]
    targets = [TargetSchedule(composed.tasks["end_effector"], ee_reference.positions, plan_.track.rotation,
                              ee_reference.velocities[:, :3], ee_reference.velocities[:, 3:])]
    if "elbow" in composed.tasks:
        targets.append(TargetSchedule(composed.tasks["elbow"], elbow_reference.positions,
                                      velocity=elbow_reference.velocities[:, :3]))
    trace = simulate(world, composed.controller, plan_.rate, duration, initial_posture(plan_, spec.case),
                     sensors=plant.sensors(run["seed"]), targets=targets)
    return trace, world, composed, tables_as_run(plant, run["rate_hz"], config["law"])


def conditioning(robot: Robot, frame: str, q: np.ndarray, stride: int) -> np.ndarray:
    """kappa(J M^-1 J^T) = sigma_max / sigma_min of the end-effector's 6-D task at every
    ``stride``-th configuration of ``q`` (N x nq [rad]), on the controller's model; >= 1, and
    large towards the stretched posture."""
    values = []
    for configuration in q[::stride]:
        robot.update(configuration)
        jacobian = robot.frame_jacobian(frame)
        values.append(np.linalg.cond(jacobian @ np.linalg.solve(robot.mass_matrix(), jacobian.T)))
    return np.array(values)


def storage(composed: Composed, errors: dict, trace) -> np.ndarray:
    """The laws' storage [J per tick] from the true errors: each FIC's storage function, or a
    linear impedance's 0.5 e^T K e (and the Franka posture's 0.5 (q_d - q)^T K_ns (q_d - q))."""
    total = sum((arm_on_path.task_storage(task, errors[name], trace, name) for name, task in composed.tasks.items()),
                np.zeros(len(trace)))
    if composed.posture is not None:
        offset = composed.posture.target - trace["q"]
        total += 0.5 * np.einsum("ti,ij,tj->t", offset, composed.posture.law.stiffness, offset)
    return total


def measure(config: dict, plan_: arm_on_path.Plan, spec: RunSpec, outcome) -> tuple:
    """The metrics of one run (tracking on the true state, stalls by the output stage's counter,
    torques and their rate, energy from the true error, the conditioning of J M^-1 J^T) and the
    series its figure draws: {"time", "error" [m], "conditioning_time", "conditioning"}."""
    trace, world, composed, tables = outcome
    result = arm_on_path.RuleRun(trace, world, composed.tasks, None, tables)
    errors = arm_on_path.true_errors(config, plan_, result)
    rate, ramp = plan_.rate, config["run"]["ramp_s"]
    distance = np.linalg.norm(errors["end_effector"][:, :3], axis=1)
    after = trace["time"] >= min(ramp, trace["time"][-1])  # a run shorter than the ramp: its last tick
    last = trace["time"] >= trace["time"][-1] - 0.5
    counts = composed.controller.output_stage_counts
    flagged = int(np.count_nonzero(trace["output.stalled"]))
    compensated = config["run"]["gravity_compensation"] or world.robot_gravity_compensation
    balance = energy_balance(trace, gravity_compensated=compensated, storage=storage(composed, errors, trace))
    stride = config["singularity"]["conditioning_stride"]
    kappa = conditioning(composed.tasks["end_effector"].robot.copy(), config["end_effector"]["frame"], trace["q"],
                         stride)
    torque = trace["torque_command"]
    rates = torque_rate_summary(torque, trace["time"], rate, ramp, tables["plant"]["refused_torque_rate"])
    series = {"time": trace["time"], "error": distance, "conditioning_time": trace["time"][::stride],
              "conditioning": kappa}
    return {
        "case": spec.case, "torque_rate_limit": spec.limit, "law": spec.law, "composition": spec.composition,
        "rule": spec.rule,
        "ee_rmse_mm": round(float(np.sqrt(np.mean(distance[after] ** 2))) * 1e3, 3),
        "ee_max_error_after_ramp_mm": round(float(distance[after].max()) * 1e3, 3),
        "ee_final_error_mm": round(float(distance[last].mean()) * 1e3, 3),
        "stalled_s": round(counts["stalled"] / rate, 4),
        "stalled_ticks": int(counts["stalled"]),
        "stalled_flag_ticks": flagged,
        "fault_reason": composed.controller.fault_reason.name,
        "output_stage_counts": counts,
        "max_abs_torque_nm": float(np.abs(torque).max()),
        "max_abs_torque_per_joint_nm": np.abs(torque).max(axis=0).round(2).tolist(),
        "torque_within_limits": bool(np.all(np.abs(torque) <= world.torque_limits * (1 + 1e-12) + 1e-12)),
        **rates,
        "energy_bounded": balance.bounded,
        "energy_excess_j": round(balance.excess, 6),
        "energy_tolerance_j": round(balance.tolerance, 6),
        "conditioning_max": float(kappa.max()),
        "conditioning_median": float(np.median(kappa)),
        "min_abs_elbow_rad": float(np.abs(trace["q"][:, ELBOW_JOINT]).min()),
        "interrupted": trace.meta["interrupted"],
        "tables": tables,
    }, series


def runs(config: dict, quick: bool) -> list:
    """Every RunSpec: each case and rate limit; each FIC composition with each law and rule (the
    first law and rule only under --quick), the Franka baselines (no FIC law, no rule) once."""
    study = config["singularity"]
    rules = config["run"]["rules"][:1] if quick else config["run"]["rules"]
    laws = study["laws"][:1] if quick else study["laws"]
    specs = []
    for case in study["cases"]:
        for limit in study["torque_rate_limits"]:
            for name in study["compositions"]:
                pairs = [("none", "none")] if name.startswith("franka") else [(law, rule) for law in laws
                                                                               for rule in rules]
                specs += [RunSpec(case, limit, law, name, rule) for law, rule in pairs]
    return specs


#: The report's columns: (heading, cell of a run's metrics).
COLUMNS = [("RMSE [mm]", lambda m: f"{m['ee_rmse_mm']:.1f}"),
           ("max [mm]", lambda m: f"{m['ee_max_error_after_ramp_mm']:.1f}"),
           ("final [mm]", lambda m: f"{m['ee_final_error_mm']:.1f}"),
           ("stalled [s]", lambda m: f"{m['stalled_s']:.2f}"),
           ("fault", lambda m: m["fault_reason"]),
           ("max abs tau [N m]", lambda m: f"{m['max_abs_torque_nm']:.1f}"),
           ("torque rate max / p99 [N m/s]",
            lambda m: f"{m['max_torque_rate_after_ramp_nm_per_s']:.0f} / {m['p99_torque_rate_nm_per_s']:.0f}"),
           ("rate-limited ticks", lambda m: str(m["output_stage_counts"]["rate_limited"])),
           ("energy bounded (excess [J])",
            lambda m: f"{arm_on_path.verdict(m, 'energy_bounded')} ({m['energy_excess_j']:.3g})"),
           ("cond(J M^-1 J^T) max / median", lambda m: f"{m['conditioning_max']:.3g} / {m['conditioning_median']:.3g}")]


def _limit_text(limit) -> str:
    return "no torque-rate limit" if limit == "none" else f"torque rate limited to {limit:g} N m/s"


def report(name: str, config: dict, results: dict) -> str:
    """One table per case and rate limit: a row per run, a column per metric."""
    output = config["output_stage"]
    lines = [f"## {name}", "",
             f"The line runs {config['trajectory']['peak_speed']:g} m/s out to an elbow angle of "
             f"{config['trajectory']['elbow_angle_rad']:g} rad and back (`line`); `stretched` starts there with the "
             f"elbow {STRETCHED_OFFSET_RAD:g} rad from straight and runs the line in and back out; `upright` starts "
             f"{STRETCHED_OFFSET_RAD:g} rad from the arm straight up on every joint (the fault suite's stretched "
             f"start) with the `line` reference. Hardware plant, an output stage after every composition; errors "
             f"of the end-effector's position on the true state after the {config['run']['ramp_s']:g} s ramp (final: "
             f"the last 0.5 s); stalled: the output stage's `stalled` status (the largest task error above "
             f"{output['stall_error']:g} with every |dq| below {output['stall_speed']:g} rad/s for "
             f"{output['stall_time']:g} s).", ""]
    heading = "| run | " + " | ".join(title for title, _ in COLUMNS) + " |"
    for case in config["singularity"]["cases"]:
        for limit in config["singularity"]["torque_rate_limits"]:
            chosen = [m for m in results.values() if m.get("case") == case and m.get("torque_rate_limit") == limit]
            if not chosen:
                continue
            lines += [f"### {case}, {_limit_text(limit)}", "", heading, "|---|" + "---|" * len(COLUMNS)]
            for m in chosen:
                label = LABELS[m["composition"]] + ("" if m["rule"] == "none" else f", {m['law']}, {m['rule']}")
                lines.append(f"| {label} | " + " | ".join(cell(m) for _, cell in COLUMNS) + " |")
            lines.append("")
    return "\n".join(lines) + arm_on_path.interruption_note(results)


def run(name: str, config: dict, out_dir: Path, progress: bool = False, quick: bool = False) -> RunResult:
    """Plans each case's line once, runs every RunSpec, writes each run's summary, the error
    figures and the report."""
    from agonist.app.reports import figures

    robot = Robot.from_mjcf(models.resolve(config["run"]["robot"]))
    plans = {case: arm_on_path.plan(config, robot, boundary_line(config, robot, case == "stretched"))
             for case in config["singularity"]["cases"]}
    results, series, files = {}, {}, []
    try:
        for spec in runs(config, quick):
            plan_, variant = plans[spec.case], spec.configured(config)
            full = len(plan_.times) / plan_.rate
            duration = min(config["singularity"]["quick_duration_s"], full) if quick else full
            outcome = simulate_case(variant, plan_, spec, duration)
            results[spec.key], series[spec.key] = measure(variant, plan_, spec, outcome)
            files.append(write_run(out_dir / spec.key, decimated(outcome[0]), {"experiment": name, **variant},
                                   results[spec.key]))
            if outcome[0].meta["interrupted"]:
                break
    except KeyboardInterrupt:
        for metrics in results.values():
            metrics["interrupted"] = True
    files += figures.singularity_figures(out_dir, series, results, LABELS)
    text = report(name, config, results)
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult(results, text, files)


register("singularity", "beyond the papers: the arm stretched to its boundary and started near it; superposition, "
         "projection and Franka's Cartesian impedance on the hardware plant", "singularity")(
    lambda config, out_dir, progress=False, quick=False, **_options: run("singularity", config, out_dir, progress,
                                                                         quick))
