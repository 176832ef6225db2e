"""Teach by hand: on each arm of ``teach.toml``, a simulated hand grips the flange and guides it
through waypoints while the end-effector's target stays where it was put; the admittance of
``[hand_guiding]`` moves the target on the force the controller's momentum observer estimates
(docs/theory.md, "Hand guiding"). The hand then holds still and lets go. Reported per arm: how
closely the flange followed the hand, the drift after the release, the force the hand needed,
the estimate's error against MuJoCo's true force, the torque rate and the energy check."""

from __future__ import annotations

import copy
from pathlib import Path

import mujoco
import numpy as np

from agonist.app.analysis import energy_balance, torque_rate_summary
from agonist.app.experiment import RunResult, merge_overrides, register
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import output_stage_from, plant_from
from agonist.app.outputs import write_text
from agonist.app.reports import figures
from agonist.app.runs import write_run
from agonist.arm.robot import Robot
from agonist.control import Controller
from agonist.errors import ConfigError, UnreachableTargetError
from agonist.planning import Hold
from agonist.sim import Hand

#: The goals of the issue that asked for hand guiding.
GOALS = {"drift_mm": 2.0, "drift_window_s": 2.0, "max_torque_rate_nm_per_s": 1000.0}


def arm_overrides(arm: dict) -> dict:
    """The dotted overrides of one arm: the arm, its frames found, its gains."""
    if arm.get("gains", "auto") not in ("auto", "table"):
        raise ConfigError(f"arms[{arm['name']!r}].gains must be \"auto\" or \"table\", got {arm['gains']!r}")
    return {"run.robot": arm["name"], "end_effector.frame": "auto" if arm["name"] != "kuka_lwr4" else "flange",
            "gains.design": arm.get("gains", "auto")}


def waypoints(teach: dict) -> np.ndarray:
    """The ``[teach]`` table's waypoints, K x 3 [m] from the flange's start position."""
    flat = np.asarray(teach["waypoints_m"], dtype=float)
    if len(flat) % 3 or len(flat) < 6:
        raise ConfigError(f"teach.waypoints_m: x, y, z of two or more waypoints [m], got {len(flat)} numbers")
    return flat.reshape(-1, 3)


def hand_times(teach: dict) -> tuple:
    """(waypoint times [s], release time [s], end of the run [s]) of the ``[teach]`` table."""
    times = teach["grab_s"] + teach["segment_s"] * np.arange(len(waypoints(teach)))
    release = times[-1] + teach["still_s"]
    return times, release, release + teach["after_s"]


def teach_plan(config: dict) -> tuple:
    """The configuration as it runs on its arm and the plan of a held target: plan_arm places the
    configured path to find the posture and the gains, then the target holds the path's start
    for the whole run. Returns (config, plan, start position of the flange [m])."""
    config, placed = arm_on_path.plan_arm(config)
    frame = config["end_effector"]["frame"]
    start = placed.references[frame].positions[0]
    _, _, end = hand_times(config["teach"])
    config = copy.deepcopy(config)
    config["run"]["duration_s"] = float(end)
    config["run"]["nominal_posture"] = [float(v) for v in placed.track.q[0]]
    robot = Robot.load(placed.arm.path)
    held = arm_on_path.plan(config, robot, trajectory=Hold(centre=start, hold_period=float(end)))
    held.design = placed.design
    return config, held, start


def hand_for(config: dict, start: np.ndarray) -> Hand:
    """The hand of the ``[teach]`` table, gripping the end-effector's frame at ``start`` [m]."""
    teach = config["teach"]
    times, release, _ = hand_times(teach)
    return Hand(config["end_effector"]["frame"], start + waypoints(teach), times, float(release),
                stiffness=teach["hand_stiffness_n_per_m"], damping=teach["hand_damping_n_s_per_m"])


def simulate_teach(config: dict, plan_, start: np.ndarray) -> tuple:
    """One run: the world with the hand, the controller behind the output stage with its force
    observer on the end-effector. Returns (RuleRun, hand)."""
    rule = config["run"]["rules"][0]
    setup = arm_on_path.prepare_rule(config, plan_, rule)
    plant = plant_from(config["plant"])
    hand = hand_for(config, start)
    setup.world = plant.world(plan_.arm.path, plan_.rate, environments=[hand])
    stage = output_stage_from(config["output_stage"], plan_.rate, plant)
    controller = Controller(setup.controller, output_stage=stage)
    table = config["hand_guiding"]
    controller.set_force_observer(setup.tasks["end_effector"], gain=table["observer_gain_per_s"],
                                  bias_time=table["bias_s"])
    setup.controller = controller
    return arm_on_path.run_setup(setup, plan_), hand


def replay(config: dict, result, hand: Hand) -> dict:
    """The run's series on the true state: ``time`` [s], the ``flange`` and the ``hand`` point
    [m] (N x 3 each), the hand's true ``force`` and the observer's ``estimate`` [N] (N x 3)."""
    world, trace = result.world, result.trace
    model, data = world.model, world.data
    forces, points = np.zeros((len(trace), 3)), np.zeros((len(trace), 3))
    for k, (q, dq, time) in enumerate(zip(trace["q"], trace["dq"], trace["time"])):
        data.qpos[:], data.qvel[:], data.time = q, dq, time
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)  # the Jacobian of the grip point (the hand's damper)
        forces[k] = hand.force(model, data)
        points[k] = hand.hand(time)[0]
    flange, _ = world.frame_poses(config["end_effector"]["frame"], trace["q"])
    return {"time": np.asarray(trace["time"]), "flange": flange, "hand": points, "force": forces,
            "estimate": np.asarray(trace["task.end_effector.interaction_force"])}


def measure(config: dict, plan_, trace, series: dict) -> dict:
    """Following, drift, force, estimate, torque rate and energy of one run (module docstring)."""
    time, flange, points, forces = series["time"], series["flange"], series["hand"], series["force"]
    times, release, _ = hand_times(config["teach"])
    guiding = (time >= times[0]) & (time < release)
    moving = (time >= times[0]) & (time < times[-1])
    after = (time >= release) & (time <= release + GOALS["drift_window_s"])
    arrived = np.searchsorted(time, times[-1])
    gap = np.linalg.norm(points - flange, axis=1)
    tracking = np.linalg.norm(np.asarray(trace["task.end_effector.governed_position"]) - flange, axis=1)
    estimate_error = np.linalg.norm(series["estimate"] - forces, axis=1)
    magnitude = np.linalg.norm(forces, axis=1)
    rates = torque_rate_summary(trace["torque_command"], time, plan_.rate, config["run"]["ramp_s"])
    balance = energy_balance(trace, gravity_compensated=True)
    at_rest = (time >= config["hand_guiding"]["bias_s"]) & (time < times[0])
    return {
        "arm": config["run"]["robot"],
        "travel_mm": float(np.linalg.norm(points[-1] - points[0]) * 1e3),
        "follow_rms_mm": float(np.sqrt(np.mean(gap[moving] ** 2)) * 1e3),
        "follow_max_mm": float(gap[moving].max() * 1e3),
        "tracking_rms_mm": float(np.sqrt(np.mean(tracking[moving] ** 2)) * 1e3),
        "reached_mm": float(np.linalg.norm(flange[arrived] - points[arrived]) * 1e3),
        "drift_mm": float(np.linalg.norm(flange[after] - flange[np.searchsorted(time, release)], axis=1).max() * 1e3),
        "hand_force_max_n": float(magnitude[guiding].max()),
        "hand_force_rms_n": float(np.sqrt(np.mean(magnitude[moving] ** 2))),
        "estimate_error_rms_n": float(np.sqrt(np.mean(estimate_error[guiding] ** 2))),
        "estimate_at_rest_n": float(np.linalg.norm(series["estimate"][at_rest], axis=1).max(initial=0.0)),
        "max_torque_rate_nm_per_s": rates["max_torque_rate_after_ramp_nm_per_s"],
        "p99_torque_rate_nm_per_s": rates["p99_torque_rate_nm_per_s"],
        "energy_excess_j": balance.excess,
        "energy_bounded": balance.bounded,
    }


def passed(metrics: dict) -> bool:
    return (metrics["drift_mm"] <= GOALS["drift_mm"] and metrics["energy_bounded"]
            and metrics["max_torque_rate_nm_per_s"] <= GOALS["max_torque_rate_nm_per_s"])


def run_arm(name: str, config: dict, arm: dict, out_dir: Path, video: bool) -> dict:
    """The teach on one arm: its metrics (or {"arm", "refused": reason}), its run folder written."""
    try:
        variant = merge_overrides(config, arm_overrides(arm), f"arms[{arm['name']!r}]")
        variant, plan_, start = teach_plan(variant)
    except (ConfigError, UnreachableTargetError) as error:
        return {"arm": arm["name"], "refused": str(error)}
    result, hand = simulate_teach(variant, plan_, start)
    series = replay(variant, result, hand)
    metrics = measure(variant, plan_, result.trace, series)
    metrics["passed"] = passed(metrics)
    directory = Path(out_dir) / arm["name"]
    files = [write_run(directory, result.trace, {"experiment": name, **variant}, metrics),
             figures.teach_figure(directory / "teach.png", series, hand.release)]
    if video:
        files.append(arm_on_path.write_video(directory, result, plan_, variant))
    return {**metrics, "files": [str(f) for f in files]}


def run(name: str, config: dict, out_dir: Path, progress: bool = False, video: bool = False, **_options) -> RunResult:
    """Every arm in turn; an interrupted run keeps the arms that finished."""
    rows, files, interrupted = [], [], False
    try:
        for arm in config["arms"]:
            row = run_arm(name, config, arm, Path(out_dir), video)
            files += [Path(f) for f in row.pop("files", [])]
            rows.append(row)
            if progress:
                print(f"{arm['name']}: done", flush=True)
    except KeyboardInterrupt:
        interrupted = True
    text = report(name, config, rows, interrupted)
    write_text(Path(out_dir) / "report.md", text)
    metrics = {row["arm"]: row for row in rows}
    if interrupted:
        metrics["interrupted"] = {"interrupted": True}
    return RunResult(metrics or {"interrupted": {"interrupted": True}}, text, files + [Path(out_dir) / "report.md"])


def report(name: str, config: dict, rows: list, interrupted: bool) -> str:
    """One row per arm, with the goals and what each column means."""
    teach, guiding = config["teach"], config["hand_guiding"]
    lines = [f"## {name}", "",
             f"A hand (a {teach['hand_stiffness_n_per_m']:g} N/m, {teach['hand_damping_n_s_per_m']:g} N s/m grip on "
             "the "
             f"flange) guides each arm through {len(waypoints(teach))} waypoints, {teach['segment_s']:g} s apart, "
             f"holds still {teach['still_s']:g} s and lets go; the target moves only through the admittance (M_a "
             f"{guiding['mass_kg']:g} kg, D_a {guiding['damping_n_s_per_m']:g} N s/m, K_a "
             f"{guiding['stiffness_n_per_m']:g} N/m, deadband {guiding['engage_force_n']:g} / "
             f"{guiding['release_force_n']:g} N), on the force the momentum observer (K_O "
             f"{guiding['observer_gain_per_s']:g} /s) estimates from the commands, the model and the noisy state; the "
             "hardware plant, behind the output stage. Follow: |hand point - flange| while the hand moves; "
             "tracking: |target the law saw - flange| while the hand moves; drift: the flange's largest distance "
             "from where it was at the release, over the 2 s after it; "
             "estimate error: |estimated - true hand force| while gripped (MuJoCo's force the reference). Goals: "
             f"drift <= {GOALS['drift_mm']:g} mm in {GOALS['drift_window_s']:g} s, energy bounded (the admittance's "
             f"storage and work in the balance), max torque rate <= {GOALS['max_torque_rate_nm_per_s']:g} N m/s.", "",
             "| arm | travel [mm] | follow RMS / max [mm] | tracking RMS [mm] | drift [mm] | hand force max / RMS [N] "
             "| estimate error RMS [N] | estimate at rest [N] | max / p99 rate [N m/s] | energy excess [J] | goals |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if "refused" in row:
            lines.append(f"| {row['arm']} | refused: {row['refused']} ||||||||||")
            continue
        lines.append(f"| {row['arm']} | {row['travel_mm']:.0f} "
                     f"| {row['follow_rms_mm']:.1f} / {row['follow_max_mm']:.1f} | {row['tracking_rms_mm']:.2f} "
                     f"| {row['drift_mm']:.2f} | {row['hand_force_max_n']:.1f} / {row['hand_force_rms_n']:.1f} "
                     f"| {row['estimate_error_rms_n']:.2f} | {row['estimate_at_rest_n']:.2f} "
                     f"| {row['max_torque_rate_nm_per_s']:.0f} / {row['p99_torque_rate_nm_per_s']:.0f} "
                     f"| {row['energy_excess_j']:.2g} | {'all met' if row['passed'] else 'missed'} |")
    if interrupted:
        lines += ["", "Interrupted: the arms above finished."]
    return "\n".join(lines) + "\n"


register("teach", "hand guiding: a simulated hand guides the LWR 4+ and the Panda by the flange through the "
         "admittance on the observer's force estimate, then lets go", "teach", videos=True)(
    lambda config, out_dir, progress=False, video=False, **_options: run("teach", config, out_dir, progress, video))
