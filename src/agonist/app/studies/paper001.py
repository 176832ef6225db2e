"""Paper 001 in simulation: the 1-DoF rotary bench under a fractal impedance
controller whose reference is adapted by haptic exploration (paper 001 Alg. 2), welded to a spring-damper
or behind a unilateral hard stop, with both convergence rules; and the divergence-to-convergence
switch of one released axis (001 Fig. 3)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from agonist._core import FractalImpedance, Sigmoid
from agonist.app.experiment import RunResult, register
from agonist.app.harness.plant_law import LAW_KINDS
from agonist.app.outputs import write_text
from agonist.app.runs import write_run
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.control import ForceFeedback, JointTask, Superposition
from agonist.design.sampled_data import SampledDataLaw, apply_sampled_data_law
from agonist.errors import ConfigError
from agonist.sim import JointSpringDamper, World, simulate

BENCH = "rotary_bench"

#: Paper 001's claims, checked in the report.
CLAIMS = ("welded: NMSE < 1e-1 over the whole run", "welded: NMSE < 1e-4 over the last 5 s",
          "contact: NMSE ~1e-1 at regime (last 5 s)", "contact: never lost after the impact",
          "welded, T_d = 20 N m: saturates at about 5 N m of error")


@dataclass(frozen=True)
class Case:
    """One run of the bench: the environment, the controller and the desired torque."""

    kind: str  # "welded" or "contact"
    rule: str
    period: float  # control period [s]
    stiffness: float  # K0 [N m/rad]
    desired_torque: float  # T_d [N m]
    environment_stiffness: float  # K_env [N m/rad]
    environment_damping: float  # D_env [N m s/rad]
    contact_angle: float  # theta_c [rad]: the spring's free end, and the expected contact offset x_d

    @property
    def label(self) -> str:
        environment = f"K_env {self.environment_stiffness:g} D_env {self.environment_damping:g}"
        return (f"{self.kind} K0 {self.stiffness:g} T_d {self.desired_torque:g} {environment} "
                f"{self.rule} {self.period * 1e3:g} ms")


def validate(config: dict) -> None:
    """The bench's own checks (the config schema already checked names and types)."""
    run = config["run"]
    if not run["inertia"] > 0:
        raise ConfigError(f"run.inertia must be > 0 kg m^2, got {run['inertia']}")
    if not 0 < run["sigma"] <= 1:
        raise ConfigError(f"run.sigma must be in (0, 1], got {run['sigma']}")
    if not run["control_periods_s"] or any(not p > 0 for p in run["control_periods_s"]):
        raise ConfigError(f"run.control_periods_s must be positive periods, got {run['control_periods_s']}")
    if not run["duration_s"] > 5.0:
        raise ConfigError(f"run.duration_s must exceed the 5 s of the last-5-s NMSE, got {run['duration_s']}")
    torques = list(config["welded"]["desired_torques"]) + [config["contact"]["desired_torque"]]
    for torque in torques:
        if not torque > 0:
            raise ConfigError(f"desired torque T_d must be > 0 N m with haptic exploration on, got {torque}")


def cases(config: dict, kinds=("welded", "contact")) -> list:
    run, welded, contact = config["run"], config["welded"], config["contact"]
    found = []
    for period in run["control_periods_s"]:
        for rule in run["rules"]:
            if "welded" in kinds:
                for stiffness in welded["stiffnesses"]:
                    for torque in welded["desired_torques"]:
                        found.append(Case("welded", rule, period, stiffness, torque, welded["environment_stiffness"],
                                          welded["environment_damping"], 0.0))
            if "contact" in kinds:
                found.append(Case("welded", rule, period, contact["stiffness"], contact["desired_torque"],
                                  welded["environment_stiffness"], welded["environment_damping"], 0.0))
                for k_env in contact["environment_stiffnesses"]:
                    for d_env in contact["environment_dampings"]:
                        found.append(Case("contact", rule, period, contact["stiffness"], contact["desired_torque"],
                                          k_env, d_env, contact["start_distance"]))
    return found


def _world(config: dict, period: float, environments=()) -> World:
    world = World(models.path(BENCH), environments=environments, timestep=period / config["run"]["physics_steps"])
    inertia = config["run"]["inertia"]
    world.model.body_inertia[world.body_id("wheel")] = (inertia / 2, inertia / 2, inertia)
    return world


def _profile(config: dict, stiffness: float) -> Sigmoid:
    """The bench's profile at ``stiffness``: paper 001's stiffer cases (K_0 = 1000 N m/rad on its
    0.1 rad x_0, F_max 15 N m) peak above F_max on purpose, so without the warning a user's gets."""
    fic = config["fic"]
    return Sigmoid._sized(stiffness, fic["linear_limit"], fic["saturation"], fic["max_force"], fic["shape"])


def sized_law(config: dict, task, period: float):
    """Under ``run.law = "sampled-data"``, sizes the task's FIC for the period and the bench's
    ideal sensors (a rest position of 0 rad); returns the law's report, or None."""
    law = config["run"]["law"]
    if law not in LAW_KINDS:
        raise ConfigError(f"run.law must be one of {LAW_KINDS}, got '{law}'")
    if law == "papers":
        return None
    return apply_sampled_data_law(task, SampledDataLaw(period=period, position_noise=0.0, velocity_noise=0.0), [[0.0]])


def run_case(config: dict, case: Case):
    """Simulates one case; returns its trace."""
    robot = Robot.from_mjcf(models.path(BENCH))
    task = JointTask(robot, FractalImpedance([_profile(config, case.stiffness)], rule=case.rule),
                     target=[case.contact_angle], name="axis")
    sized_law(config, task, case.period)
    controller = ForceFeedback(task, case.desired_torque, contact_offset=case.contact_angle,
                               sigma=config["run"]["sigma"], control_period=case.period)
    environment = JointSpringDamper("axis", case.environment_stiffness, case.environment_damping,
                                    contact_angle=case.contact_angle, unilateral=case.kind == "contact")
    world = _world(config, case.period, [environment])
    return simulate(world, controller, 1.0 / case.period, config["run"]["duration_s"], [0.0])


def switch_jumps(trace) -> np.ndarray:
    """|h_k - h_k-1| at the ticks where an FIC axis turned from diverging to converging."""
    phase = trace["task.axis.diverging"][:, 0]
    force = trace["torque_command"][:, 0]
    switches = np.flatnonzero(phase[:-1] & ~phase[1:]) + 1
    return np.abs(force[switches] - force[switches - 1])


def measure(config: dict, case: Case, trace) -> dict:
    """nmse, nmse_last5s (paper 001's normalisation), contact_lost_after_impact,
    final_torque_error_nm, max_force_jump_at_switch, and what explains a miss."""
    torque = trace["force_reading"]
    max_force = config["fic"]["max_force"]
    normaliser = case.desired_torque if case.desired_torque <= max_force else max_force
    last = trace["time"] >= trace["time"][-1] - 5.0
    error = torque - case.desired_torque
    touched = np.flatnonzero(torque > 0)
    in_contact = torque[touched[0]:] > 0 if len(touched) else np.zeros(0, bool)
    separations = np.flatnonzero(in_contact[:-1] & ~in_contact[1:]) + (touched[0] if len(touched) else 0)
    lost = bool(case.kind == "contact" and len(separations))
    jumps = switch_jumps(trace)
    crossings = int(np.count_nonzero(np.diff(np.sign(error[last])) != 0))
    peak = max(max_force, case.stiffness * config["fic"]["linear_limit"])
    step = config["run"]["sigma"] * case.desired_torque / case.stiffness
    if case.desired_torque > peak:
        why = f"saturation: the FIC's largest force {peak:g} N m < T_d"
    elif case.kind == "contact":
        settled = case.environment_stiffness * case.desired_torque / (case.stiffness + case.environment_stiffness)
        why = (f"while |x_d^h - x| <= |x_d| Alg. 2 resets x_d^h = x_d + T_d/K0 instead of exploring: the force "
               f"settles at K_env T_d / (K0 + K_env) = {settled:.3g} N m")
    elif crossings > 20:
        why = (f"limit cycle: the exploration step sigma T_d/K0 = {step:.3g} rad per tick overshoots "
               f"({crossings} crossings in 5 s)")
    else:
        why = (f"slow search: steps of sigma T_d/K0 = {step:.3g} rad per tick, scaled by the relative error"
               if case.stiffness * config["fic"]["linear_limit"] <= max_force else
               f"K0 x0 = {case.stiffness * config['fic']['linear_limit']:g} N m > F_max: the profile peaks at x0, "
               f"so T_d = {case.desired_torque:g} N m is reachable, and the search (steps of {step:.3g} rad per "
               f"tick) is still closing in")
    return {
        "case": case.label, **asdict(case),
        "nmse": float(np.mean(error**2) / normaliser**2),
        "nmse_last5s": float(np.mean(error[last] ** 2) / normaliser**2),
        "contact_lost_after_impact": lost,
        "final_torque_error_nm": float(case.desired_torque - torque[-1]),
        "max_force_jump_at_switch": float(jumps.max()) if len(jumps) else 0.0,
        "switches": int(len(jumps)),
        "error_sign_changes_last5s": crossings,
        "explanation": why,
        "separations": int(len(separations)),
        "contact_explanation": (f"{len(separations)} separations after the impact at t = "
                                f"{trace['time'][touched[0]]:.2f} s (impact speed "
                                f"{abs(trace['dq'][touched[0], 0]):.2f} rad/s), the last at t = "
                                f"{trace['time'][separations[-1]]:.2f} s: the undamped unilateral stop "
                                f"rebounds the inertia and the FIC does not hold it against the rebound"
                                if lost else ""),
        "interrupted": trace.meta["interrupted"],
    }


def switch_run(config: dict, rule: str, peak_error: float, period: float):
    """The inertia released at rest from theta = x_max under the FIC with target 0 (no
    environment, no exploration): the first tick diverges, the second converges."""
    robot = Robot.from_mjcf(models.path(BENCH))
    task = JointTask(robot, FractalImpedance([_profile(config, config["switch"]["stiffness"])], rule=rule),
                     target=[0.0], name="axis")
    world = _world(config, period)
    return simulate(world, Superposition([task]), 1.0 / period, config["switch"]["duration_s"], [peak_error])


def measure_switch(config: dict, rule: str, peak_error: float, trace) -> dict:
    profile = _profile(config, config["switch"]["stiffness"])
    stored = profile.energy(peak_error)
    force = trace["torque_command"][:, 0]
    predicted_original = profile.force(peak_error) - min(2 * stored / peak_error, profile.max_force)
    return {
        "rule": rule, "peak_error_rad": peak_error,
        "force_before_switch_nm": float(-force[0]), "force_at_switch_nm": float(-force[1]),
        "max_force_jump_at_switch": float(abs(force[1] - force[0])),
        "predicted_jump_nm": float(predicted_original if rule == "original" else 0.0),
        "stored_energy_j": float(stored),
        "released_energy_j": float(trace["energy_kinetic"].max()),
    }


def _table(header: list, rows: list) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def _claims(results: list) -> list:
    """For each claim: holds or not, and the cases where not with their explanation."""
    welded = [m for m in results if m["kind"] == "welded"]
    contact = [m for m in results if m["kind"] == "contact"]
    checks = [
        (CLAIMS[0], [m for m in welded if not m["nmse"] < 1e-1], "explanation"),
        (CLAIMS[1], [m for m in welded if not m["nmse_last5s"] < 1e-4], "explanation"),
        (CLAIMS[2], [m for m in contact if not 1e-2 <= m["nmse_last5s"] <= 3e-1], "explanation"),
        (CLAIMS[3], [m for m in contact if m["contact_lost_after_impact"]], "contact_explanation"),
        (CLAIMS[4], [m for m in welded if m["desired_torque"] == 20.0 and not 4.5 <= m["final_torque_error_nm"] <= 5.5],
         "explanation"),
    ]
    lines = []
    for claim, misses, reason in checks:
        scope = [m for m in (welded if claim.startswith("welded") else contact)
                 if "T_d = 20" not in claim or m["desired_torque"] == 20.0]
        if not misses:
            lines.append(f"- **{claim}**: holds in all {len(scope)} cases.")
            continue
        lines.append(f"- **{claim}**: does not hold in {len(misses)} of {len(scope)} cases:")
        lines += [f"  - {m['case']}: NMSE {m['nmse']:.3g}, last 5 s {m['nmse_last5s']:.3g}, final error "
                  f"{m['final_torque_error_nm']:.3g} N m"
                  + (", contact lost" if m["contact_lost_after_impact"] else "") + f" — {m[reason]}"
                  for m in misses]
    return lines


def report(results: list, switches: list, law_table: str = "") -> str:
    text = ["## rotary (paper 001)", ""]
    if law_table:
        text += [law_table, ""]
    if results:
        rows = [[m["kind"], f"{m['stiffness']:g}", f"{m['desired_torque']:g}",
                 f"{m['environment_stiffness']:g} / {m['environment_damping']:g}", m["rule"], f"{m['period'] * 1e3:g}",
                 f"{m['nmse']:.3g}", f"{m['nmse_last5s']:.3g}", f"{m['final_torque_error_nm']:.3g}",
                 "yes" if m["contact_lost_after_impact"] else "no", f"{m['max_force_jump_at_switch']:.3g}"]
                for m in results]
        text += [_table(["case", "K0", "T_d [N m]", "K_env / D_env", "rule", "step [ms]", "NMSE", "NMSE last 5 s",
                         "final error [N m]", "contact lost", "max jump at switch [N m]"], rows), "",
                 "Paper 001's claims:", ""] + _claims(results) + [""]
    if switches:
        rows = [[m["rule"], f"{m['peak_error_rad']:g}", f"{m['force_before_switch_nm']:.2f}",
                 f"{m['force_at_switch_nm']:.2f}", f"{m['max_force_jump_at_switch']:.2f}",
                 f"{m['predicted_jump_nm']:.2f}",
                 f"{m['stored_energy_j']:.4f}", f"{m['released_energy_j']:.4f}"] for m in switches]
        text += ["Switch from divergence to convergence (001 Fig. 3): the axis released at rest from x_max.", "",
                 _table(["rule", "x_max [rad]", "F before [N m]", "F at switch [N m]", "jump [N m]",
                         "predicted jump [N m]", "stored E(x_max) [J]", "largest kinetic energy after [J]"], rows), ""]
    return "\n".join(text)


def run(config: dict, out_dir: Path, progress: bool = False, kinds=("welded", "contact", "switch")) -> RunResult:
    from agonist.app.reports import figures

    validate(config)
    results, traces, files = [], {}, []
    for index, case in enumerate(cases(config, kinds)):
        trace = run_case(config, case)
        metrics = measure(config, case, trace)
        results.append(metrics)
        traces[case.label] = trace
        files.append(write_run(out_dir / f"case{index:02d}", trace, {"experiment": "rotary", "case": asdict(case),
                                                                     **config}, metrics))
        if progress:
            print(f"  {case.label}: NMSE {metrics['nmse']:.3g}", flush=True)
    switches = []
    if "switch" in kinds:
        for rule in config["run"]["rules"]:
            for peak in config["switch"]["peak_errors"]:
                trace = switch_run(config, rule, peak, config["run"]["control_periods_s"][0])
                switches.append(measure_switch(config, rule, peak, trace))
                traces[f"switch {rule} {peak:g}"] = trace
    files += figures.rotary_figures(out_dir, results, switches, traces)
    period = config["run"]["control_periods_s"][0]
    example = JointTask(Robot.from_mjcf(models.path(BENCH)),
                        FractalImpedance([_profile(config, config["contact"]["stiffness"])]), target=[0.0], name="axis")
    law_report = sized_law(config, example, period)
    text = report(results, switches, "" if law_report is None else law_report.table())
    write_text(out_dir / "report.md", text)
    files.append(out_dir / "report.md")
    return RunResult({m["case"]: m for m in results} | {f"switch {m['rule']} {m['peak_error_rad']:g}": m
                                                        for m in switches}, text, files)


def point(config: dict) -> dict:
    """One case of the bench (the ``[case]`` table) for the sweep engine: its flat metrics."""
    validate(config)
    c = config["case"]
    if c["kind"] not in ("welded", "contact"):
        raise ConfigError(f"case.kind must be 'welded' or 'contact', got '{c['kind']}'")
    case = Case(c["kind"], c["rule"], c["control_period_s"], c["stiffness"], c["desired_torque"],
                c["environment_stiffness"], c["environment_damping"], c["contact_angle"])
    metrics = measure(config, case, run_case(config, case))
    return {key: value for key, value in metrics.items() if isinstance(value, (int, float, str, bool))}


def _run_one_case(config: dict, out_dir: Path, progress: bool = False, **_options) -> RunResult:
    metrics = point(config)
    text = _table(list(metrics), [list(metrics.values())])
    write_text(out_dir / "report.md", text + "\n")
    return RunResult({metrics["case"]: metrics}, text, [out_dir / "report.md"])


register("rotary-case", "paper 001: one case of the bench (its [case] table), sweepable", "rotary", point=point)(
    _run_one_case)

for _name, _kinds, _description in (
        ("rotary", ("welded", "contact", "switch"), "paper 001: the rotary bench, every case below"),
        ("rotary-welded", ("welded",), "paper 001: welded spring-damper, K0 x T_d grid, haptic exploration"),
        ("rotary-contact", ("contact",), "paper 001: welded vs unilateral hard stop at K0 = 100, T_d = 5"),
        ("rotary-switch", ("switch",), "paper 001: the force and energy at the divergence-to-convergence switch")):
    register(_name, _description, "rotary")(
        lambda config, out_dir, progress=False, kinds=_kinds, **_options: run(config, out_dir, progress, kinds))
