"""Paper 000's figure-of-8 on a Franka FR3 through libfranka at 1 kHz (``pip install
".[experiments,franka]"``): gains designed for the arm and the rate, the continuous rule under the
sampled-data law with the rate bound at 1000 N m/s, and Franka's output stage, run by
:class:`agonist.robots.FrankaLoop`. Without ``franka.robot_ip`` it starts franky-sim on a free
loopback address and stops it afterwards, also on an error.

Before the first command it checks what a lab checks: the plan's joint speeds against the FR3's
position-based velocity limits, the collision thresholds from the design (printed), the payload
the robot reports and its own model against the controller's. Then it moves the arm to the plan's
first posture and runs the path (a dry run moves nothing: it computes every command on the
robot's state and sends zero torque). Tracking is measured on the state libfranka reports, the torque
rate on the commands sent and on those the robot echoes (tau_J_d), and the loop's compute time."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agonist.app.analysis import torque_rate_summary, torque_rates
from agonist.app.experiment import RunResult, register
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import plant_from, tables_as_run
from agonist.app.outputs import write_text
from agonist.app.runs import write_run
from agonist.app.studies import paper000
from agonist.arm.robot import Robot
from agonist.control import Controller
from agonist.errors import ConfigError
from agonist.planning.posture import TaskReference
from agonist.robots import FrankaLoop, FrankaRun, FrankySim, franka_output_stage
from agonist.robots.franka_checks import PAYLOAD_TOLERANCE_KG, VelocityLimits, collision_thresholds, model_mismatch
from agonist.sim.trace import Trace

#: What the run must meet on the robot (libfranka refuses more than 1000 N m/s).
GOALS = {"max_torque_rate_after_ramp_nm_per_s": 1000.0, "limited_ticks_after_ramp": 0}
#: About what libfranka leaves the user's code of a 1 ms cycle [s]: a compute time above it is late.
COMPUTE_BUDGET_S = 500e-6
#: A step of the robot's time above this [s] is a lost cycle (the robot's clock ticks 1 ms).
LOST_CYCLE_S = 1.5e-3


@dataclass
class Setup:
    """What the run commands: the controller (with Franka's output stage), its tasks by name and
    their targets along the plan, and what the checks found before connecting."""

    controller: Controller
    tasks: dict
    targets: list
    law_report: object
    collision_torque_nm: np.ndarray
    collision_force_n: np.ndarray
    velocity_usage: float  # the plan's largest |dq| over the position-based limit
    velocity_where: str


def prepare(config: dict, plan_: arm_on_path.Plan) -> Setup:
    """The controller, its targets and the checks that need no robot: the plan within the FR3's
    velocity limits (``franka.velocity_margin``), the collision thresholds from the design."""
    robot = Robot.load(plan_.arm.path)
    rule = config["run"]["rules"][0]
    ee, elbow, root, law_report, posture = arm_on_path.build_controller(config, robot, rule, plan_,
                                                                    plant_from(config["plant"]))
    controller = Controller(root, output_stage=franka_output_stage(robot))
    targets, tasks = arm_on_path.rule_targets(config, plan_, ee, elbow, posture)
    franka = config["franka"]
    limits = VelocityLimits.from_urdf(plan_.arm.path, plan_.arm.arm_joints)
    usage = limits.usage(plan_.track.q, plan_.track.dq)
    tick, joint = np.unravel_index(int(np.argmax(usage)), usage.shape)
    where = f"joint {joint + 1} at t = {plan_.times[tick]:.3f} s ({plan_.track.dq[tick, joint]:.3f} rad/s)"
    if usage[tick, joint] > franka["velocity_margin"]:
        raise ConfigError(f"franka.velocity_margin: the plan moves {where}, {usage[tick, joint]:.2f} x the FR3's "
                          f"position-based velocity limit there (allowed {franka['velocity_margin']:g}); slow the "
                          f"path (trajectory.speed) or move it (trajectory.centre)")
    torque, force = collision_thresholds(controller, plan_.track.q[::arm_on_path.LAW_POSTURE_STRIDE],
                                         franka["collision_margin"])
    return Setup(controller, tasks, targets, law_report, torque, force, float(usage[tick, joint]), where)


def threshold_lines(setup: Setup, margin: float) -> list:
    """The collision thresholds as the run prints them before it starts."""
    return [f"Collision thresholds ({margin:g} x the tasks' peak torque and force): joints "
            f"{' / '.join(f'{value:.1f}' for value in setup.collision_torque_nm)} N m; end-effector "
            f"{' / '.join(f'{value:.1f}' for value in setup.collision_force_n[:3])} N, "
            f"{' / '.join(f'{value:.1f}' for value in setup.collision_force_n[3:])} N m. Set them on a real arm before "
            f"the first run; libfranka's examples use 20-25 N."]


def connected_checks(loop: FrankaLoop, frame: str) -> dict:
    """The checks on the robot before the first command: its payload (the controller's model
    carries none) and its own model against the controller's; a ConfigError when either fails."""
    state = loop.state()
    if state.m_load > PAYLOAD_TOLERANCE_KG:
        raise ConfigError(f"the robot reports a payload of {state.m_load:.3g} kg, which the controller's model "
                          f"does not carry (tolerance {PAYLOAD_TOLERANCE_KG:g} kg): remove it, or add it to the model")
    differences = loop.model_differences(frame)
    mismatch = model_mismatch(differences)
    if mismatch:
        raise ConfigError(f"the robot's model (load_model) is not the controller's: {'; '.join(mismatch)}; "
                          f"give run.robot the arm's own description")
    return {"payload_kg": round(float(state.m_load), 4), "end_effector_mass_kg": round(float(state.m_ee), 4),
            "model_differences": {part: None if value is None else float(f"{value:.3g}")
                                  for part, value in differences.items()}}


@contextlib.contextmanager
def robot_address(franka: dict):
    """The robot's address, or franky-sim's on a free loopback address (stopped on leaving)."""
    if franka["robot_ip"] != "simulator":
        yield franka["robot_ip"]
        return
    with FrankySim() as simulator:
        yield simulator.address


def realtime(franka: dict) -> str:
    """libfranka's RealtimeConfig for ``franka.realtime`` ("auto": ignore for the simulator)."""
    if franka["realtime"] != "auto":
        return franka["realtime"]
    return "ignore" if franka["robot_ip"] == "simulator" else "enforce"


def follow(setup: Setup, plan_: arm_on_path.Plan, ramp_s: float, counts: dict):
    """before_tick for FrankaLoop.run: the targets of the plan's tick at the robot's time, and the
    output stage's counts kept in ``counts["at_ramp"]`` when the ramp ends."""
    last = len(plan_.times) - 1

    def before_tick(elapsed: float) -> None:
        tick = min(int(round(elapsed * plan_.rate)), last)
        for schedule in setup.targets:
            schedule(tick)
        if "at_ramp" not in counts and elapsed >= ramp_s:
            counts["at_ramp"] = setup.controller.output_stage_counts

    return before_tick


def as_trace(record: FrankaRun, robot: Robot, frames: dict, meta: dict) -> Trace:
    """The record as a trace: its columns and the controller's telemetry (the simulation's
    columns), the torque sent as ``torque_command`` and ``torque_applied``, and each task frame's
    position by the controller's forward kinematics of the q libfranka reported
    (``truth.<task>.position``)."""
    columns = record.columns()
    columns["torque_command"] = columns["torque_applied"] = columns["torque"]
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    positions = {name: [] for name in frames}
    for q in columns["q"]:
        robot.update(q)
        for name, frame in frames.items():
            positions[name].append(robot.frame_position(frame).copy())
    robot.update(q_before, dq_before)
    for name in frames:
        columns[f"truth.{name}.position"] = np.array(positions[name]).reshape(-1, 3)
    return Trace(columns, meta)


def plan_ticks(plan_: arm_on_path.Plan, time: np.ndarray) -> np.ndarray:
    """The plan's tick at each of the robot's times [s] (the path's last beyond its end)."""
    return np.minimum(np.round(np.asarray(time) * plan_.rate).astype(int), len(plan_.times) - 1)


#: How far the robot's tau_J_d may differ from the command it echoes [N m] (libfranka sends float32).
ECHO_TOLERANCE_NM = 1e-3


def late_commands(sent: np.ndarray, echoed: np.ndarray) -> np.ndarray:
    """Per state (from the second): True where the robot's tau_J_d is not the command sent the
    tick before, i.e. that command reached the robot after its cycle (it then echoes an older
    one, and the next state two commands' change at once); the first state is False."""
    late = np.zeros(len(sent), bool)
    if len(sent) > 1:
        late[1:] = np.abs(np.asarray(echoed)[1:] - np.asarray(sent)[:-1]).max(axis=1) > ECHO_TOLERANCE_NM
    return late


def measure(config: dict, plan_: arm_on_path.Plan, setup: Setup, trace: Trace, counts: dict) -> dict:
    """Tracking on the reported state against the plan's tick at the robot's time, the torque
    rates (sent, and echoed over the states whose command came in its cycle; with the late ones
    apart), the limiter after the ramp, the loop's timing."""
    time = trace["time"]
    ticks = plan_ticks(plan_, time)
    window = plan_.measured[ticks] if len(ticks) else np.zeros(0, bool)
    ee_frame = config["end_effector"]["frame"]
    error = plan_.references[ee_frame].positions[ticks] - trace["truth.end_effector.position"]
    measured = bool(window.any())
    ee_rmse = np.sqrt(np.mean(error[window] ** 2, axis=0)) * 1e3 if measured else np.full(3, np.nan)
    ramp, limit = config["run"]["ramp_s"], GOALS["max_torque_rate_after_ramp_nm_per_s"]
    sent = torque_rate_summary(trace["torque"], time, plan_.rate, ramp, limit)
    echoed = torque_rate_summary(trace["echoed"], time, plan_.rate, ramp, limit)
    late = late_commands(trace["torque"], trace["echoed"])
    on_time = ~late[:-1] & ~late[1:]  # pairs of states that each echo the command of the tick before
    echoed_rates = torque_rates(trace["echoed"], plan_.rate).max(axis=1) if len(time) > 1 else np.zeros(0)
    after = time[1:] >= ramp
    final = setup.controller.output_stage_counts
    at_ramp = counts.get("at_ramp", final)
    compute = trace["compute_s"] * 1e6
    steps = np.diff(time)
    torque_limits = setup.controller.robot.torque_limits
    max_error = float(np.linalg.norm(error, axis=1).max()) if len(error) else float("nan")
    stability = config["stability"]
    return {
        "rule": config["run"]["rules"][0],
        "dry_run": config["franka"]["dry_run"],
        "ticks": int(len(time)),
        "ee_rmse_mm": dict(zip("xyz", np.round(ee_rmse, 3).tolist())),
        "ee_max_error_mm": round(max_error * 1e3, 3),
        **sent,
        "echoed_max_torque_rate_after_ramp_nm_per_s": round(float(echoed_rates[on_time & after].max(initial=0.0)), 1),
        "echoed_max_torque_rate_with_late_commands_nm_per_s": echoed["max_torque_rate_after_ramp_nm_per_s"],
        "late_commands": int(np.count_nonzero(late[1:])),
        "echoed_p99_torque_rate_nm_per_s": echoed["p99_torque_rate_nm_per_s"],
        "limited_ticks_after_ramp": int(final["rate_limited"] - at_ramp["rate_limited"]),
        "saturated_ticks_after_ramp": int(final["saturated"] - at_ramp["saturated"]),
        "output_stage_counts": final,
        "fault_reason": setup.controller.fault_reason.name,
        "max_abs_torque_nm": np.abs(trace["torque"]).max(axis=0).round(2).tolist() if len(time) else [],
        "torque_within_limits": bool(np.all(np.abs(trace["torque"]) <= torque_limits + 1e-9)),
        "compute_us": {"p50": round(float(np.percentile(compute, 50)), 1),
                       "p99": round(float(np.percentile(compute, 99)), 1), "max": round(float(compute.max()), 1)}
        if len(time) else {},
        "late_cycles": int(np.count_nonzero(trace["compute_s"] > COMPUTE_BUDGET_S)),
        "lost_cycles": int(np.count_nonzero(steps > LOST_CYCLE_S)),
        "min_success_rate": round(float(trace["success_rate"].min()), 4) if len(time) else None,
        "stable": bool(measured and np.all(np.isfinite(ee_rmse)) and max_error <= stability["max_error_m"]
                       and not trace.meta["interrupted"]),
        "interrupted": trace.meta["interrupted"],
        "error": trace.meta["error"],
        "phases": arm_on_path.fic_phases(setup.tasks, trace, plan_.rate, time >= ramp),
        "velocity_usage": round(setup.velocity_usage, 3),
        "velocity_usage_at": setup.velocity_where,
        "collision_torque_nm": setup.collision_torque_nm.round(2).tolist(),
        "collision_force_n": setup.collision_force_n.round(2).tolist(),
        **arm_on_path.arm_metrics(plan_),
    }


def goal_cells(metrics: dict) -> str:
    """Which goals the run meets: the paper's RMSE, max rate <= 1000 N m/s, no limiter after the
    ramp, torques within limits, no libfranka error (none in a dry run, which commands nothing)."""
    if metrics["dry_run"]:
        return "dry run: nothing commanded"
    paper = paper000.PAPER_RMSE_MM["free"]
    checks = {"RMSE": all(metrics["ee_rmse_mm"][axis] <= paper[i] for i, axis in enumerate("xyz")),
              "max rate": (metrics["max_torque_rate_after_ramp_nm_per_s"]
                           <= GOALS["max_torque_rate_after_ramp_nm_per_s"]),
              "limiter": metrics["limited_ticks_after_ramp"] <= GOALS["limited_ticks_after_ramp"],
              "limits": metrics["torque_within_limits"], "libfranka": metrics["error"] is None}
    failed = [goal for goal, ok in checks.items() if not ok]
    return "all met" if not failed else "misses " + ", ".join(failed)


def report(name: str, config: dict, metrics: dict, setup: Setup, address: str) -> str:
    """The run beside the paper's numbers and the goals, the checks and the loop's timing."""
    paper = paper000.PAPER_RMSE_MM["free"]
    franka = config["franka"]
    robot = "franky-sim (a MuJoCo FR3 behind libfranka's protocol)" if franka["robot_ip"] == "simulator" else \
        f"the Franka at {franka['robot_ip']}"
    checks = metrics["checks"]
    rmse_cells = " / ".join(f"{metrics['ee_rmse_mm'][axis]:.2f}" for axis in "xyz")
    if franka["dry_run"]:  # the arm stood still while the targets moved: no tracking to speak of
        rmse_cells = f"not tracked (dry run: the arm held still; RMSE to the moving targets {rmse_cells})"
    compute = metrics["compute_us"]
    differences = checks.get("model_differences", {})
    gravity = differences.get("gravity")
    lines = [f"## {name}", "", *arm_on_path.arm_lines(config, metrics),
             f"Robot: {robot}, through pylibfranka at {address} (RealtimeConfig {realtime(franka)}), "
             f"{'**dry run**: every command computed, zero torque sent' if franka['dry_run'] else 'torque control'}. "
             f"Rule {metrics['rule']}, sampled-data law with the rate bound at "
             f"{config['law']['max_torque_rate_nm_per_s']:g} N m/s, Franka's output stage (soft start, 1000 N m/s, "
             f"the arm's torque limits); the arm compensates its own gravity. Tracking on the q libfranka reported; "
             f"rates after the {config['run']['ramp_s']:g} s ramp.", "",
             f"| EE RMSE x / y / z [mm] (paper {paper[0]} / {paper[1]} / {paper[2]}) | max rate sent / echoed "
             f"[N m/s] | p99 rate [N m/s] | limiter ticks after the ramp | torques within limits | libfranka error "
             f"| stable | goals |",
             "|---|---|---|---|---|---|---|---|",
             f"| {rmse_cells} | {metrics['max_torque_rate_after_ramp_nm_per_s']:.0f} / "
             f"{metrics['echoed_max_torque_rate_after_ramp_nm_per_s']:.0f} | {metrics['p99_torque_rate_nm_per_s']:.0f} "
             f"| {metrics['limited_ticks_after_ramp']} | {'yes' if metrics['torque_within_limits'] else 'no'} "
             f"| {metrics['error'] or 'none'} | {'yes' if metrics['stable'] else 'no'} | {goal_cells(metrics)} |", "",
             f"Loop: {metrics['ticks']} cycles; compute (readOnce returned to writeOnce) p50 {compute.get('p50')} us, "
             f"p99 {compute.get('p99')} us, max {compute.get('max')} us; {metrics['late_cycles']} cycles over "
             f"{COMPUTE_BUDGET_S * 1e6:.0f} us, {metrics['lost_cycles']} lost (the robot's clock stepped more than "
             f"1 ms), lowest control_command_success_rate {metrics['min_success_rate']}; "
             f"{metrics['late_commands']} commands reached the robot after their cycle (the echoed rate above leaves "
             f"their ticks out; with them {metrics['echoed_max_torque_rate_with_late_commands_nm_per_s']:.0f} N m/s).",
             "",
             "Checks before the first command: the plan's joint speeds reach "
             f"{metrics['velocity_usage']:.2f} x the FR3's position-based limit ({metrics['velocity_usage_at']}; "
             f"allowed {franka['velocity_margin']:g}); the robot's payload {checks.get('payload_kg')} kg; its model "
             f"against the controller's: mass matrix {differences.get('mass_matrix')}, Jacobian "
             f"{differences.get('jacobian')}, gravity "
             f"{'not served (all zero)' if gravity is None else gravity}; the arm started "
             f"{checks['start_distance_rad']} rad from the path's first posture, "
             f"{'and a dry run does not move it' if franka['dry_run'] else 'and the move there ended '}"
             f"{'' if franka['dry_run'] else str(checks['move_error_rad']) + ' rad from it'}.", "",
             *threshold_lines(setup, franka["collision_margin"])]
    if metrics["interrupted"]:
        lines += ["", f"**Interrupted**: {metrics['error'] or 'Ctrl-C'}. The record up to there is kept."]
    if setup.law_report is not None:
        lines += ["", "### The sampled-data law's sizing", "", setup.law_report.table()]
    return "\n".join(lines) + "\n"


def run(name: str, config: dict, out_dir: Path, progress: bool = False, **_options) -> RunResult:
    """Plans and designs for the arm, checks, connects (franky-sim unless ``franka.robot_ip``),
    checks the robot, moves to the first posture, runs the path, then measures and writes the run
    folder and the report. A libfranka error or Ctrl-C keeps what was recorded, marked interrupted;
    the error is the result's ``error``."""
    from agonist.app.reports import figures

    config, plan_ = arm_on_path.plan_arm(config)
    setup = prepare(config, plan_)
    franka = config["franka"]
    print("\n".join(threshold_lines(setup, franka["collision_margin"])), flush=True)
    counts: dict = {}
    with robot_address(franka) as address:
        loop = FrankaLoop(setup.controller, address, realtime(franka), setup.collision_torque_nm,
                          setup.collision_force_n)
        checks = connected_checks(loop, config["end_effector"]["frame"])
        checks["start_distance_rad"] = round(float(np.abs(np.array(loop.state().q) - plan_.track.q[0]).max()), 4)
        if not franka["dry_run"]:
            move = loop.move_to(plan_.track.q[0], franka["move_speed_rad_s"])
            if move.error or move.interrupted or not move.q:
                raise ConfigError(f"figure8-franka: the move to the path's first posture ended early: "
                                  f"{move.error or 'Ctrl-C'}")
            checks["move_error_rad"] = round(float(np.abs(move.q[-1] - plan_.track.q[0]).max()), 4)
        record = loop.run(len(plan_.times) / plan_.rate, follow(setup, plan_, config["run"]["ramp_s"], counts),
                          dry_run=franka["dry_run"])
    robot = setup.controller.robot
    frames = {name: task.frame for name, task in setup.tasks.items() if hasattr(task, "frame")}
    error = record.error
    meta = {"rate_hz": plan_.rate, "ticks_completed": len(record.time), "interrupted": record.interrupted
            or error is not None, "error": error, "robot": franka["robot_ip"]}
    trace = as_trace(record, robot, frames, meta)
    if len(trace) == 0:
        raise ConfigError(f"figure8-franka: the robot stopped before the path started: {error or 'Ctrl-C'}")
    metrics = measure(config, plan_, setup, trace, counts)
    metrics["checks"] = checks
    metrics["tables"] = tables_as_run(plant_from(config["plant"]), config["run"]["rate_hz"], config["law"],
                                      setup.law_report)
    directory = out_dir / "run"
    files = [write_run(directory, trace, {"experiment": name, **config}, metrics)]
    ticks = plan_ticks(plan_, trace["time"])
    aligned = arm_on_path.Plan(**{**plan_.__dict__, "references": {
        frame: TaskReference(*(part[ticks] for part in reference)) for frame, reference in plan_.references.items()}})
    files += figures.arm_figures(directory, trace, aligned, config)
    text = report(name, config, metrics, setup, address)
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult({"run": metrics}, text, files, error=error)


register("figure8-franka", "paper 000's figure-of-8 on a Franka FR3 through libfranka (franky-sim unless "
         "--robot-ip), gains designed for it, the continuous rule, Franka's output stage",
         "figure8_franka")(lambda config, out_dir, progress=False, **_options: run(
             "figure8-franka", config, out_dir, progress))

