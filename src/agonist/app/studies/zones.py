"""`agonist reproduce zones`: paper 000's figure-of-8 on the hardware plant under the new law, with
a keep-out box across its path, run zone-free (the baseline), with the zones, with the zones and
pushes towards the box, and zone-free with the same pushes (their reference), on workers.

Before the runs, the barrier's margin is derived against the pushes' largest force and duration
(agonist.design.zone_margin) and a barrier that does not hold them is refused. The box is in
every run's world as a marker the arm passes through (``Obstacle(collides=False)``), so that the
links' true collision geometry in MuJoCo is measured against it at every tick (``mj_geomDistance``
on the true state, not the capsules the controller knows). Tracking is compared outside the
box's shadow: the ticks whose planned flange target is within the target margin and its blend of
the box (where the projection moves the target), widened by ``shadow.settle_s`` on both sides."""

from __future__ import annotations

import copy
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import nullcontext
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from agonist.app.experiment import RunResult, register
from agonist.app.harness import arm_on_path
from agonist.app.harness import zones as zone_config
from agonist.app.outputs import write_text
from agonist.app.progress import RUNS, ProgressBar
from agonist.app.runs import write_run
from agonist.arm.robot import Robot
from agonist.design.zone_margin import BarrierMargin, barrier_margin
from agonist.errors import ConfigError
from agonist.sim import World

#: (label, zones on, pushes on) of the four runs, the baseline first.
CASES = (("zone-free", False, False), ("zones", True, False), ("zones + pushes", True, True),
         ("zone-free + pushes", False, True))

#: Frames per second of the runs' videos (as a grid's).
VIDEO_FPS = 15


def reference(case: tuple) -> str:
    """The zone-free run a case's tracking is compared with: the one with the same pushes."""
    return next(label for label, zones, pushes in CASES if not zones and pushes == case[2])


def keep_out_box(config: dict) -> dict:
    """The configuration's one ``[[zones]]`` table: a keep-out box."""
    zones = config["zones"]
    if len(zones) != 1 or zones[0]["shape"] != "box" or zones[0].get("keep_in", False):
        raise ConfigError(f"zones: the zones experiment needs exactly one keep-out box, got {len(zones)} zone(s)"
                          + (f" ({zones[0]['shape']}, keep_in = {zones[0].get('keep_in', False)})" if zones else ""))
    return zones[0]


def marker(box: dict) -> dict:
    """The box as an ``[[obstacles]]`` table the arm passes through: drawn, measured, not felt."""
    return {"shape": "box", "size": list(box["size"]), "position": list(box["position"]),
            "quaternion": list(box.get("quaternion", [1.0, 0.0, 0.0, 0.0])), "name": box.get("name", "zone0"),
            "collides": False}


def case_config(config: dict, case: tuple) -> dict:
    """The configuration of one run: the box kept as a marker in every world, the zones and the
    pushes on or off."""
    _, zones, pushes = case
    variant = copy.deepcopy(config)
    box = keep_out_box(config)
    variant["obstacles"] = [marker(box)]
    variant["zones"] = [box] if zones else []
    variant["pushes"]["enabled"] = pushes
    return variant


def derivation(config: dict, plan_: arm_on_path.Plan) -> BarrierMargin:
    """The barrier's margin against the pushes (agonist.design.zone_margin) on the pushed body's
    centre of mass, over the planned postures."""
    pushes, table = config["pushes"], config["zone_barrier"]
    direction = arm_on_path.push_direction(pushes)
    if direction is None:
        raise ConfigError("pushes.direction: the zones experiment pushes towards the box along a fixed direction, "
                          "got \"random\"")
    world = World(plan_.arm.path)
    body = arm_on_path.pushed_body(config)
    world.body_id(body)
    stride = arm_on_path.LAW_POSTURE_STRIDE
    return barrier_margin(Robot.load(plan_.arm.path), body, world.model.body(body).ipos.copy(), direction,
                          plan_.track.q[::stride], plan_.track.dq[::stride], pushes["magnitude_n"][1],
                          pushes["duration_s"][1], table["margin_m"], table["max_force_n"])


def checked(config: dict) -> tuple:
    """The configuration planned on its arm, with its margin derivation: (config as run, Plan,
    BarrierMargin); a ConfigError when it has no single keep-out box or when the barrier does not
    hold the pushes (what ``agonist check zones`` says too)."""
    keep_out_box(config)
    config, plan_ = arm_on_path.plan_arm(config)
    margin = derivation(config, plan_)
    if margin.problem():
        raise ConfigError(f"zone_barrier (margin_m = {config['zone_barrier']['margin_m']:g}, max_force_n = "
                          f"{config['zone_barrier']['max_force_n']:g}) against pushes up to "
                          f"{margin.push_force_n:g} N for {margin.push_duration_s:g} s: {margin.problem()}")
    return config, plan_, margin


def shadow(config: dict, plan_: arm_on_path.Plan, margin: float) -> np.ndarray:
    """The box's shadow: the ticks whose planned flange target is within ``margin`` [m] (the
    target margin and its blend: where the projection moves the target) of the box, widened by
    ``shadow.settle_s`` on both sides."""
    box = zone_config.zones_from({"zones": [keep_out_box(config)]})[0]
    targets = plan_.references[config["end_effector"]["frame"]].positions
    near = np.array([box.signed_distance(point)[0] < margin for point in targets])
    widen = int(round(config["shadow"]["settle_s"] * plan_.rate))
    if not near.any() or widen == 0:
        return near
    return np.convolve(near.astype(float), np.ones(2 * widen + 1), mode="same") > 0.5


def rmse_outside(errors: np.ndarray, mask: np.ndarray) -> dict:
    """Per-axis and 3-D RMSE [mm] of the position errors (N x 3 [m]) over the ticks of ``mask``."""
    chosen = errors[mask[:len(errors)]]
    axes = np.sqrt(np.mean(chosen**2, axis=0)) * 1e3
    return {**dict(zip("xyz", axes.round(3).tolist())), "norm": round(float(np.linalg.norm(axes)), 3)}


def _run_case(name: str, config: dict, plan_, case: tuple, hidden: np.ndarray, out_dir: str,
              video: bool = False) -> tuple:
    """One run (a worker's job): simulate, measure (the true geometry against the box, tracking
    outside the shadow ``hidden``), write; returns (label, metrics, the links' smallest distance to the box per
    tick [m], files)."""
    from agonist.app.reports import figures

    variant = case_config(config, case)
    result = arm_on_path.simulate_rule(variant, plan_, variant["run"]["rules"][0])
    metrics = arm_on_path.measure(variant, plan_, result)
    world, trace = result.world, result.trace
    distances = world.geom_distances(marker(keep_out_box(config))["name"], trace["q"])
    nearest = distances.min(axis=1)
    closest = int(np.argmin(nearest))
    geom = world.arm_collision_geoms()[int(np.argmin(distances[closest]))]
    frame = variant["end_effector"]["frame"]
    ee_error = plan_.references[frame].positions[:len(trace)] - trace["truth.end_effector.position"]
    clear = ~hidden[:len(trace)]
    worst = float(np.linalg.norm(ee_error[clear], axis=1).max()) if clear.any() else 0.0
    rates = np.abs(np.diff(trace["torque_command"], axis=0)).max(axis=1) * plan_.rate
    settled = (trace["time"][1:] >= variant["run"]["ramp_s"]) & clear[1:]
    metrics.update({"case": case[0], "zones": case[1], "pushes": len(arm_on_path.pushes_from(variant, plan_)),
                    "min_distance_mm": round(float(nearest.min()) * 1e3, 2),
                    "min_distance_link": world.model.body(world.model.geom_bodyid[geom]).name,
                    "min_distance_time_s": round(float(trace["time"][closest]), 3),
                    "ticks_inside": int(np.count_nonzero(nearest < 0.0)), "ticks": len(trace),
                    "rmse_outside_shadow_mm": rmse_outside(ee_error, plan_.measured & ~hidden),
                    "max_error_outside_shadow_mm": round(worst * 1e3, 3),
                    "max_torque_rate_outside_shadow_nm_per_s": round(float(rates[settled].max()), 1)
                    if settled.any() else 0.0,
                    "stable_outside_shadow": bool(np.isfinite(trace["q"]).all() and not trace.meta["interrupted"]
                                                  and worst <= variant["stability"]["max_error_m"]),
                    "max_barrier_force_n": (round(float(np.abs(trace["task.zones.force"]).max()), 2)
                                            if "task.zones.force" in trace else 0.0)})
    trace.columns["truth.zone_distance"] = nearest
    directory = Path(out_dir) / folder(case[0])
    files = [write_run(directory, trace, {"experiment": name, **variant}, metrics)]
    files += figures.arm_figures(directory, trace, plan_, variant)
    if video:
        files.append(arm_on_path.write_video(directory, result, plan_, variant, fps=VIDEO_FPS))
    return case[0], metrics, nearest, [str(f) for f in files]


def folder(label: str) -> str:
    """A run's folder: its label with words joined by dashes (``zones-pushes``)."""
    return "-".join(word for word in label.split() if word != "+")


def run(name: str, config: dict, out_dir: Path, progress: bool = False, workers: int = 2, video: bool = False,
        **_options) -> RunResult:
    """Plans once, derives the barrier's margin against the pushes (refused if it does not hold),
    runs the four cases on ``workers`` processes (with ``video`` an MP4 of each), then compares
    them and writes the report and the distance figure. An interrupted run keeps the cases that
    finished."""
    from agonist.app.reports import figures

    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    config, plan_, margin = checked(config)
    robot = Robot.load(plan_.arm.path)
    barrier = zone_config.zone_barrier(config, robot, plan_.arm.path)
    target_margin = zone_config.target_margin(config, barrier)
    hidden = shadow(config, plan_, target_margin + config["zone_barrier"]["target_blend_m"])
    outside = plan_.measured & ~hidden
    if not outside.any():
        raise ConfigError("zones: the box's shadow covers every measured tick of the path; move or shrink the box, "
                          "or shorten shadow.settle_s")
    if progress:
        print("\n".join(["The barrier's margin against the pushes:", *margin.lines()]), flush=True)
    results, nearest, files = {}, {}, []
    interrupted = False
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(CASES)), mp_context=get_context("spawn")) as pool, \
                (ProgressBar(desc=name, **RUNS) if progress else nullcontext()) as bar:
            futures = [pool.submit(_run_case, name, config, plan_, case, hidden, str(out_dir), video)
                       for case in CASES]
            for future in as_completed(futures):
                label, metrics, distance, written = future.result()
                results[label], nearest[label] = metrics, distance
                files += [Path(f) for f in written]
                if bar is not None:
                    bar(len(results), len(CASES))
    except KeyboardInterrupt:
        interrupted = True
    ordered = {case[0]: results[case[0]] for case in CASES if case[0] in results}
    for case in CASES:
        if case[0] in ordered and reference(case) in ordered:
            own, base = ordered[case[0]], ordered[reference(case)]
            own["rmse_ratio"] = round(own["rmse_outside_shadow_mm"]["norm"] / base["rmse_outside_shadow_mm"]["norm"], 3)
        if interrupted and case[0] in ordered:
            ordered[case[0]]["interrupted"] = True
    text = report(name, config, plan_, ordered, margin, target_margin, hidden, outside)
    if nearest:
        files.append(figures.zone_distance_figure(out_dir / "zone_distance.png", plan_.times, nearest, hidden,
                                                   config["zone_barrier"]["margin_m"]))
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    summary = {"derivation": margin.as_dict(), "target_margin_m": target_margin,
               "shadow_share": round(float(hidden[plan_.measured].mean()), 3)}
    metrics = {**ordered, "barrier_margin": summary} if ordered else {"interrupted": {"interrupted": True}}
    return RunResult(metrics, text, files)


def goals(config: dict, metrics: dict) -> str:
    """Which of the experiment's goals a run with zones meets: no tick with a link inside the box,
    the RMSE outside the shadow within ``shadow.rmse_factor`` x the zone-free run's (same pushes);
    an interrupted run meets none."""
    if not metrics["zones"]:
        return "reference"
    if metrics.get("interrupted"):
        return "misses all (interrupted)"
    factor = config["shadow"]["rmse_factor"]
    failed = [goal for goal, ok in (("0 ticks inside", metrics["ticks_inside"] == 0),
                                    ("RMSE ratio", metrics.get("rmse_ratio", np.inf) <= factor)) if not ok]
    return "all met" if not failed else "misses " + ", ".join(failed)


def report(name: str, config: dict, plan_, results: dict, margin: BarrierMargin, target_margin: float,
           hidden: np.ndarray, outside: np.ndarray) -> str:
    """The box, the margin derivation (made before the runs), the shadow's definition, then the
    runs side by side with the goals."""
    box, table, pushes = keep_out_box(config), config["zone_barrier"], config["pushes"]
    path = plan_.references[config["end_effector"]["frame"]].positions
    top = box["position"][2] + box["size"][2]
    measured = plan_.measured
    lines = [f"## {name}", "",
             f"Paper 000's figure-of-8 on the LWR 4+ on the hardware plant (1 kHz, one tick of delay, encoder noise, "
             f"the arm's own gravity compensation), under the new law: the {config['run']['rules'][0]} rule, the "
             f"sampled-data law with the rate bound r_max = {config['law']['max_torque_rate_nm_per_s']:g} N m/s and "
             f"the governor, D = K_0 T / 2 on every axis and the posture keeper. A keep-out box "
             f"'{box.get('name', 'zone0')}' of half-sizes {' x '.join(f'{v:g}' for v in box['size'])} m centred at "
             f"{box['position']} m: its top face at z = {top:g} m, and the planned flange path goes down to z = "
             f"{path[:, 2].min():.3g} m, {(top - path[:, 2].min()) * 1e3:.0f} mm into it.", "",
             f"The barrier: every link's capsule (fitted to its collision geometry) within delta = "
             f"{table['margin_m'] * 1e3:g} mm of the box is pushed out with f = min(k (delta - d), F_max), F_max = "
             f"{table['max_force_n']:g} N, k = F_max / delta; the flange's and the elbow's targets are kept "
             f"{target_margin * 1e3:.0f} mm out of the box (target_margin_m = {table['target_margin_m']}), met "
             f"over a blend of {table['target_blend_m'] * 1e3:g} mm (target_blend_m) in which the target starts to "
             f"give way.", "",
             f"The pushes (the runs with pushes): on '{pushes['body']}' along {list(pushes['direction'])} (towards "
             f"the box), {pushes['magnitude_n'][0]:g}-{pushes['magnitude_n'][1]:g} N for "
             f"{pushes['duration_s'][0]:g}-{pushes['duration_s'][1]:g} s, every {pushes['mean_interval_s']:g} s on "
             f"average after the ramp (seed {config['run']['seed']}); the zone-free reference has the same pushes.", "",
             "### The margin against the pushes (derived before the runs)", "", *margin.lines(), "",
             "The tasks' forces (their targets are kept out of the box) and the barrier's damper only take energy "
             "out; they are left out of the bound (agonist.design.zone_margin).", "",
             "### The box's shadow", "",
             f"The shadow is the part of the path the box hides: the ticks whose planned flange target is within the "
             f"target margin and its blend ({(target_margin + table['target_blend_m']) * 1e3:.0f} mm) of the box, "
             f"where the projection moves the target, widened "
             f"by {config['shadow']['settle_s']:g} s on both sides for the arm to settle back. It holds "
             f"{hidden[measured].mean() * 100:.0f}% of the measured ticks (after the ramp and the first period); "
             f"tracking is the true flange's RMSE against the planned path on the other "
             f"{np.count_nonzero(outside)} ticks, the same ticks in every run.", "",
             "### The runs", "",
             "Distance: the smallest signed distance over the ticks between the box and the arm's collision geometry "
             "in MuJoCo (mj_geomDistance on the true state; negative: inside), and its link. Rates are the command's "
             "after the ramp. Energy: the balance on the true state against the targets the laws saw (projected "
             "out of the box), the barrier's stored energy included. Stable: finite, and the flange within "
             f"{config['stability']['max_error_m'] * 1e3:g} mm of its planned path at every tick outside the shadow.",
             "",
             "| run | pushes | min distance [mm] (link) | ticks inside | RMSE outside the shadow x / y / z, 3-D [mm] "
             "| ratio to zone-free | max barrier force [N] | max rate [N m/s] | p99 rate [N m/s] "
             "| max rate outside the shadow [N m/s] | energy bounded (excess) "
             "| stable outside the shadow (max error [mm]) | goals |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, metrics in results.items():
        rmse = metrics["rmse_outside_shadow_mm"]
        lines.append(f"| {label} | {metrics['pushes']} "
                     f"| {metrics['min_distance_mm']:.1f} ({metrics['min_distance_link']}) "
                     f"| {metrics['ticks_inside']} | {rmse['x']:.2f} / {rmse['y']:.2f} / {rmse['z']:.2f}, "
                     f"{rmse['norm']:.2f} | {metrics.get('rmse_ratio', float('nan')):.2f} "
                     f"| {metrics['max_barrier_force_n']:.0f} "
                     f"| {metrics['max_torque_rate_after_ramp_nm_per_s']:.0f} "
                     f"| {metrics['p99_torque_rate_nm_per_s']:.0f} "
                     f"| {metrics['max_torque_rate_outside_shadow_nm_per_s']:.0f} "
                     f"| {arm_on_path.verdict(metrics, 'energy_bounded')} ({metrics['energy_excess_j']:.2g} J) "
                     f"| {arm_on_path.verdict(metrics, 'stable_outside_shadow')} "
                     f"({metrics['max_error_outside_shadow_mm']:.1f}) | {goals(config, metrics)} |")
    lines += ["", f"Goals (the runs with zones): 0 ticks with a link inside the box, with and without pushes; the RMSE "
              f"outside the shadow at most {config['shadow']['rmse_factor']:g} x the zone-free run's with the same "
              f"pushes. The zone-free runs pass through the box: they show that it is across the path. Stability "
              f"is reported, not a goal: the pushes move the flange as far in the zone-free reference.", ""]
    for label, metrics in results.items():
        lines += rate_note(label, metrics, config["zone_barrier"])
    return "\n".join(lines) + "\n" + arm_on_path.interruption_note(results)


def rate_note(label: str, metrics: dict, table: dict) -> list:
    """Where a run with zones changed its command fastest, when that was in the shadow, and what
    did it there: the barrier meeting a pushed link, or (without a blend) the projected target's
    velocity turning a corner at the margin."""
    inside, outside_rate = metrics["max_torque_rate_after_ramp_nm_per_s"], \
        metrics["max_torque_rate_outside_shadow_nm_per_s"]
    if not metrics["zones"] or inside <= outside_rate:
        return []
    causes = []
    if table["target_blend_m"] == 0.0:
        causes.append("where the projected target meets the margin its velocity turns a corner (target_blend_m = 0; "
                      "docs/theory.md, \"Zones\")")
    if metrics["max_barrier_force_n"] > 0:
        causes.append(f"the barrier meets the pushed link there (its stiffness F_max / delta = "
                      f"{table['max_force_n'] / table['margin_m']:.0f} N/m on the link's speed)")
    because = (": " + ", and ".join(causes)) if causes else ""
    return [f"{label}: the command changes fastest in the shadow ({inside:.0f} N m/s against {outside_rate:.0f} "
            f"outside it; {metrics['refused_ticks_after_ramp']} ticks above a real interface's "
            f"{metrics['tables']['plant']['refused_torque_rate']:g} N m/s){because}.", ""]


register("zones", "the figure-of-8 on the hardware plant with a keep-out box across its path, with and without pushes "
         "towards it: the links' true geometry against the box, tracking outside its shadow", "zones", videos=True,
         check=checked)(
    lambda config, out_dir, progress=False, workers=2, video=False, **_options: run(
        "zones", config, out_dir, progress, workers, video))
