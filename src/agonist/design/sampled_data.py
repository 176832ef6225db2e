"""The sampled-data law (docs/theory.md, "The sampled-data law"): a tree of fractal impedance
tasks sized once, at setup, for a real control loop of period T with d ticks of transport delay.

For every FIC axis of the tree it sets:

- the hold-averaged force over the hold's predicted true error path, from a measurement d ticks
  old (for a still target its midpoint is e + (d + 1/2) T de, i.e. "h = 2 d + 1");
- the sigmoid band, widened until every slope the axis presents (its profile's and its
  convergence spring's) meets a = k T^2 / m_eff <= a_max, with m_eff = 1 / diag(J M^-1 J^T) of
  that axis (translation rows for translations, rotation rows for rotations, armature
  included), its minimum over the postures the run will visit; K_0, x_0, F_max and S never
  change, and an axis whose linear region alone breaks the bound (c K_0 T^2 / m_eff >= a_max, c = 2
  for the papers' rules and 1 + sqrt 2 + 1 for the continuous one)
  is reported infeasible, and its band is widened only until its other slopes are no steeper
  than that linear region (``INFEASIBLE_BAND_MARGIN``);
- a_max per axis, the smallest of a stability bound (``MAX_GAIN_STABLE`` with a tick of delay,
  scaled by 3 / (2 d + 1)), a noise bound: encoder noise sigma_q reaches the axis as an error
  noise sigma_q |J_row| and leaves it, through the slope k, as a torque on joint j of
  |J_row,j| k times that, so the torque rate it causes per tick is about k sigma_q g / T with
  g = max_j |J_row,j| |J_row| (largest over the postures); k is kept below
  ``NOISE_TORQUE_RATE`` T / (sigma_q g), i.e. a_noise = that k times T^2 / m_eff (a rotation's
  tiny m_eff and lever make its noise bound loose, a translation's tight); and a motion bound,
  ``MAX_GAIN_MOTION``, or just above the linear region's own 2 K_0 T^2 / m_eff where that is
  steeper (a band steeper than that makes the steps at the phase switches set the loop moving,
  measured). A given a_max replaces all three for every axis;
- the rest band v_rest: ``REST_BAND_SIGMAS`` times the axis's task-space velocity noise
  sigma_dq |J_row| (largest over the postures), and at least ``REST_BAND_FLOOR``: the phase
  switches that chatter are set off by the loop's own micro-motion, not by the noise alone
  (measured on the LWR 4+, docs/results.md);
- the damping per axis kind (translation [N s/m], rotation [N m s/rad]), capped where its
  discrete gain D T / m_eff exceeds ``MAX_DAMPING_GAIN``;
- with ``max_torque_rate`` (the interface's r_max), first the rate bound
  (``agonist.design.rate_bound``): every axis's force-rate demand, mapped through the Jacobians
  and summed over the tasks that share a joint, within ``rate_share`` x r_max at every posture.
  Where it is not, every axis's demand is scaled by the same factor (the binding joint and
  posture then meet the budget exactly) and each profile sized to its part: K_0 lowered where
  the linear region alone demands more, the band widened up to ``max_band_*``, F_max lowered at
  that band. The same budget sets, per axis with lever L = max_j |J_ij| over the postures, a
  continuous axis's restart rate ``RESTART_SHARE`` x budget / L and, with ``governor``, the
  reference governor's release speed v_gov = ``GOVERNOR_SHARE`` x budget / (L k_max), k_max the
  profile's steepest slope (docs/theory.md, "The reference governor").

The model is used here only, to size the law; the tick itself stays model-free. The report
gives, per axis, m_eff, a and x_b before and after, v_rest and D with their reasons, and the
whole tree's loop gain a_loop = lambda_max(M^-1 sum_i J_i^T K_i J_i) T^2 before and after.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from agonist._core import (
    FractalImpedance,
    LinearImpedance,
    linear_region_slope,
    loop_gain,
    max_axis_slope,
    widen_for_sampling,
)
from agonist.design import dynamics
from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, rate_caps, size_for_rate
from agonist.errors import ConfigError
from agonist.validation import non_negative, positive, whole
from agonist.validation import postures as validated_postures

#: The torque rate [N m/s] one axis's slope may turn one sigma of encoder noise into (chosen from
#: the a_max sweep of the figure-of-8 on the LWR 4+ without gravity compensation, docs/results.md).
NOISE_TORQUE_RATE = 60.0
#: The a_max that stability alone allows with one tick of delay (scaled by 3 / (2 d + 1)).
MAX_GAIN_STABLE = 0.2
#: The loop gain a band may reach before its steps at the phase switches set the loop moving
#: (measured on the LWR 4+ at 1 kHz and 1000/3 Hz, docs/results.md) ...
MAX_GAIN_MOTION = 0.02
#: ... unless the linear region's own 2 K_0 is steeper: then the band may be this many times
#: steeper than it (chosen from the 1000/3 Hz runs: 1.05 sagged z to 6.2 mm, 2 to 5.4 mm).
MOTION_MARGIN = 2.0
#: v_rest in standard deviations of the task-space velocity noise.
REST_BAND_SIGMAS = 5.0
#: The smallest v_rest the law sets [m/s, rad/s] (the public implementation's 1e-2).
REST_BAND_FLOOR = 1e-2
#: The largest discrete gain D T / m_eff the law lets a damping reach.
MAX_DAMPING_GAIN = 0.1
#: The share of the interface's torque-rate limit the axes' demands may take together (the 1-D
#: probe of docs/theory.md rides through up to about 1.2 x the limit and limit-cycles from 1.4).
RATE_SHARE = 0.8
#: A continuous axis's restart rate is the force rate [N/s or N m/s] that would take this share of
#: the joints' rate budget through its largest lever max_j |J_ij| ...
RESTART_SHARE = 0.25
#: ... and its reference governor releases a target at the speed v_gov at which its steepest slope
#: would take this share.
GOVERNOR_SHARE = 0.5
#: An axis whose linear region alone breaks its a_max gets its band widened until its other slopes
#: are at most this multiple of that linear region's a (no band meets a_max, but a band steeper than
#: the linear region is worse still: Table 1's 1 mm band rises at 25 K_0, and a load that holds the
#: axis at the knee, gravity without compensation, made the continuous rule chatter there).
INFEASIBLE_BAND_MARGIN = 1.01


@dataclass(frozen=True)
class SampledDataLaw:
    """What a user states about the loop; the rest is sized from the robot (see the module).

    Args:
        period: the control period T [s].
        assumed_delay_ticks: d, the whole ticks of transport delay the law assumes.
        max_gain: a_max [-]; None sizes it from ``position_noise``.
        position_noise: the encoder noise sigma_q the law sizes for [rad].
        velocity_noise: the velocity noise sigma_dq [rad/s].
        rest_band: v_rest [m/s and rad/s] for every axis; None sizes it per axis from the noise.
        damping_translation: D of translation axes [N s/m].
        damping_rotation: D of rotation axes (and joints) [N m s/rad].
        rest_phase: ``"diverging"`` (rest is a plain spring, the papers) or ``"unchanged"``.
        max_torque_rate: r_max [N m/s] of the interface (libfranka: 1000): sizes every axis for
            the rate bound (see the module); None leaves the profiles to the slope bound alone.
        rate_share: the share of r_max the axes' demands may take together, in (0, 1].
        max_band_translation: the widest band [m] the rate bound gives a translation axis before
            it lowers F_max.
        max_band_rotation: the same for rotation axes and joints [rad].
        governor: with max_torque_rate, give every FIC task a reference governor sized from the
            same budget (see the module).
        passivity_damping: c [-]: every FIC axis gets at least D = c K_0 T / 2, with K_0 its
            profile's after sizing (docs/theory.md, "Damping for passivity": c = 1 is the damping
            a sampled spring needs to be passive); 0 leaves D to the damping given.
    """

    period: float
    assumed_delay_ticks: int = 0
    max_gain: Optional[float] = None
    position_noise: float = 1e-5
    velocity_noise: float = 1e-3
    rest_band: Optional[float] = None
    damping_translation: float = 0.0
    damping_rotation: float = 0.0
    rest_phase: str = "diverging"
    max_torque_rate: Optional[float] = None
    rate_share: float = RATE_SHARE
    max_band_translation: float = 0.2
    max_band_rotation: float = 1.0
    governor: bool = True
    passivity_damping: float = 0.0

    def __post_init__(self):
        owner = "SampledDataLaw"
        positive(owner, "period (T)", self.period, "s")
        whole(owner, "assumed_delay_ticks (d)", self.assumed_delay_ticks, 0)
        if self.max_gain is not None:
            positive(owner, "max_gain (a_max)", self.max_gain)
        for name in ("position_noise", "velocity_noise", "damping_translation", "damping_rotation",
                     "passivity_damping"):
            non_negative(owner, name, getattr(self, name))
        if self.rest_band is not None:
            non_negative(owner, "rest_band (v_rest)", self.rest_band)
        if self.max_torque_rate is not None:
            positive(owner, "max_torque_rate (r_max)", self.max_torque_rate, "N m/s")
        if not (isinstance(self.rate_share, (int, float)) and 0 < self.rate_share <= 1):
            raise ConfigError(f"{owner}: rate_share must be in (0, 1], got {self.rate_share!r}")
        positive(owner, "max_band_translation", self.max_band_translation, "m")
        positive(owner, "max_band_rotation", self.max_band_rotation, "rad")
        if self.rest_phase not in ("diverging", "unchanged"):
            raise ConfigError(f"{owner}: rest_phase must be 'diverging' or 'unchanged', got '{self.rest_phase}'")

    def stable_gain(self) -> float:
        """The stability bound on a [-]: ``MAX_GAIN_STABLE`` x 3 / (2 d + 1), d at least 1."""
        return MAX_GAIN_STABLE * 3.0 / (2.0 * max(self.assumed_delay_ticks, 1) + 1.0)

    def axis_max_gain(self, mass: float, noise_gain: float, linear_gain: float) -> tuple[float, str]:
        """(a_max, its reason) for an axis of effective mass m_eff, noise gain g and linear-region
        loop gain 2 K_0 T^2 / m_eff: the smallest of the stability, noise and motion bounds
        (see the module docstring)."""
        if self.max_gain is not None:
            return self.max_gain, "given"
        bounds = {f"stability, d = {self.assumed_delay_ticks}": self.stable_gain(),
                  f"motion: {MAX_GAIN_MOTION:g}, or {MOTION_MARGIN:g} x 2 K0 T^2/m":
                      max(MAX_GAIN_MOTION, MOTION_MARGIN * linear_gain)}
        if self.position_noise > 0 and noise_gain > 0:
            bounds[f"noise: {NOISE_TORQUE_RATE:g} N m/s per sigma_q"] = (
                NOISE_TORQUE_RATE * self.period**3 / (self.position_noise * noise_gain * mass))
        reason = min(bounds, key=lambda name: bounds[name])
        return bounds[reason], reason


@dataclass
class AxisDesign:
    """The law's choices for one FIC axis (units: SI; translations m, N; rotations rad, N m)."""

    task: str
    axis: str
    kind: str
    effective_mass: float  #: m_eff, the smallest over the postures [kg or kg m^2]
    max_gain: float  #: a_max of this axis [-]
    max_gain_reason: str
    gain_before: float  #: a of the steepest slope before widening [-]
    gain_after: float  #: a after [-]
    saturation_before: float  #: x_b before [m or rad]
    saturation_after: float  #: x_b after [m or rad]
    saturation_reason: str
    feasible: bool
    rest_band: float  #: v_rest [m/s or rad/s]
    rest_band_reason: str
    damping: float  #: D [N s/m or N m s/rad]
    damping_reason: str
    demand_before: float = float("nan")  #: the force-rate demand D before the rate bound [N/s or N m/s]
    demand_after: float = float("nan")  #: ... after it
    rate_reason: str = "no rate bound"
    restart_rate: float = 0.0  #: the continuous rule's restart rate [N/s or N m/s] (0: none)
    governor_speed: float = float("inf")  #: v_gov of the reference governor [m/s or rad/s] (inf: none)


@dataclass
class LawReport:
    """What ``apply_sampled_data_law`` set, axis by axis, and the whole tree's loop gain."""

    law: SampledDataLaw
    axes: list
    loop_gain_before: float  #: a_loop over the postures before [-]
    loop_gain_after: float  #: a_loop after [-]
    postures: int
    rate_bound: Optional[RateBound] = None  #: what the rate bound found (None without max_torque_rate)
    binding: str = ""  #: the rate bound's binding joint and axis, in words

    @property
    def feasible(self) -> bool:
        """False when some axis's linear region breaks the bound (widening cannot help)."""
        return all(axis.feasible for axis in self.axes)

    def table(self) -> str:
        """The per-axis design as a Markdown table, with the law and a_loop above it."""
        law = self.law
        lines = [f"sampled-data law: T = {law.period * 1e3:g} ms, assumed delay d = {law.assumed_delay_ticks} "
                 f"tick(s), encoder noise {law.position_noise:g} rad, velocity noise {law.velocity_noise:g} rad/s, "
                 f"rest phase {law.rest_phase}; sized over {self.postures} postures",
                 f"a_loop = lambda_max(M^-1 sum J^T K J) T^2: {self.loop_gain_before:.3g} before, "
                 f"{self.loop_gain_after:.3g} after"]
        bound = self.rate_bound
        if bound is not None:
            lines.append(f"rate bound: the joints' demand {bound.demand_before:.4g} N m/s before, "
                         f"{bound.demand_after:.4g} after, budget {bound.share:g} x {bound.max_torque_rate:g} = "
                         f"{bound.budget:.4g} N m/s; {self.binding}")
        lines += ["",
                  "| task | axis | m_eff | D before | D after | D from | a_max | a_max from | a before | a after "
                  "| x_b before | x_b after | x_b | v_rest | v_rest from | D | D from | restart rate | v_gov |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for a in self.axes:
            lines.append(f"| {a.task} | {a.axis} | {a.effective_mass:.3g} | {a.demand_before:.4g} "
                         f"| {a.demand_after:.4g} | {a.rate_reason} | {a.max_gain:.3g} | {a.max_gain_reason} "
                         f"| {a.gain_before:.3g} | {a.gain_after:.3g} "
                         f"| {a.saturation_before:.4g} | {a.saturation_after:.4g} | {a.saturation_reason} "
                         f"| {a.rest_band:.3g} | {a.rest_band_reason} | {a.damping:.3g} | {a.damping_reason} "
                         f"| {a.restart_rate:.4g} | {a.governor_speed:.4g} |")
        return "\n".join(lines) + "\n"

    def as_dict(self) -> dict:
        """The report for a summary (plain numbers and strings)."""
        return {"law": asdict(self.law), "feasible": self.feasible,
                "loop_gain_before": self.loop_gain_before, "loop_gain_after": self.loop_gain_after,
                "postures": self.postures, "axes": [asdict(axis) for axis in self.axes],
                "rate_bound": None if self.rate_bound is None else asdict(self.rate_bound), "binding": self.binding}


def tasks_of(controller) -> list:
    """Every task of a composition tree, depth first (a task is its own list)."""
    parts = getattr(controller, "parts", None)
    if parts is None:
        return [controller]
    return [task for part in parts() for task in tasks_of(part)]


def _stiffness_rows(task, slopes: Optional[dict] = None) -> np.ndarray:
    """The diagonal (or matrix) K_i of a task for a_loop: each FIC axis's steepest slope, a
    linear impedance's stiffness."""
    law = task.law
    if isinstance(law, FractalImpedance):
        if slopes is not None and id(task) in slopes:
            return np.diag(slopes[id(task)])
        return np.diag([max_axis_slope(profile, law.rule) for profile in law.profiles])
    if isinstance(law, LinearImpedance):
        return np.asarray(law.stiffness)
    return np.zeros((task.rows, task.rows))


def _loop_gain(robot, tasks: list, postures: np.ndarray, period: float, slopes: Optional[dict] = None) -> float:
    worst = 0.0
    for q in postures:
        robot.update(q)
        stiffness = sum(task.jacobian().T @ _stiffness_rows(task, slopes) @ task.jacobian() for task in tasks)
        worst = max(worst, dynamics.superimposed_loop_gain(stiffness, robot.mass_matrix(), period))
    return worst


def apply_sampled_data_law(controller, law: SampledDataLaw, postures=None) -> LawReport:
    """Sizes every FIC axis of ``controller`` (a composition or a task) for ``law`` and retunes
    it in place (phases and x_max are kept). ``postures`` (N x nq [rad]) are the configurations
    the run will visit, e.g. the planned q_ref(t); default the robot's last configuration. Returns
    the report; an infeasible axis's band is widened to its linear region's slope only."""
    if not isinstance(law, SampledDataLaw):
        raise ConfigError(f"apply_sampled_data_law: law must be a SampledDataLaw, got {type(law).__name__}")
    tasks = tasks_of(controller)
    robot = tasks[0].robot
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    postures = validated_postures("apply_sampled_data_law", robot.q if postures is None else postures, robot.nq)
    fic_tasks = [task for task in tasks if isinstance(task.law, FractalImpedance)]
    masses = {id(task): np.full(task.rows, np.inf) for task in fic_tasks}
    velocity_noise = {id(task): np.zeros(task.rows) for task in fic_tasks}
    noise_gain = {id(task): np.zeros(task.rows) for task in fic_tasks}
    jacobians: dict[int, list] = {id(task): [] for task in fic_tasks}
    for q in postures:
        robot.update(q)
        mass_matrix = robot.mass_matrix()
        for task in fic_tasks:
            jacobian = task.jacobian()
            jacobians[id(task)].append(jacobian)
            masses[id(task)] = np.minimum(masses[id(task)], dynamics.effective_masses(jacobian, mass_matrix))
            row_norm = np.linalg.norm(jacobian, axis=1)
            velocity_noise[id(task)] = np.maximum(velocity_noise[id(task)], law.velocity_noise * row_norm)
            noise_gain[id(task)] = np.maximum(noise_gain[id(task)], np.abs(jacobian).max(axis=1) * row_norm)
    loop_before = _loop_gain(robot, tasks, postures, law.period)
    rated, bound, binding = _rate_bound(robot, fic_tasks, masses, jacobians, law)
    designs: list = []
    slopes: dict[int, list] = {}
    for task in fic_tasks:
        fic = task.law
        slopes[id(task)] = []
        speeds: list = []
        names = getattr(task, "axes", None) or [f"joint {j}" for j in getattr(task, "joints", range(task.rows))]
        for i, kind in enumerate(task.axis_kinds):
            mass = float(masses[id(task)][i])
            profile, demand_before, demand_after, rate_reason, given_saturation = rated[id(task)][i]
            linear_gain = loop_gain(linear_region_slope(profile.stiffness, fic.rule), law.period, mass)
            max_gain, max_gain_reason = law.axis_max_gain(mass, float(noise_gain[id(task)][i]), linear_gain)
            widening = widen_for_sampling(profile, fic.rule, law.period, mass, max_gain)
            chosen = widening.profile
            if not widening.feasible:
                chosen = widen_for_sampling(profile, fic.rule, law.period, mass,
                                            INFEASIBLE_BAND_MARGIN * linear_gain).profile
                reason = (f"INFEASIBLE: the linear region's slope gives {linear_gain:.3g} >= a_max; "
                          + ("band widened to that slope" if chosen.saturation > profile.saturation else "kept"))
            elif widening.profile.saturation > profile.saturation:
                reason = "widened to a_max"
            else:
                reason = "kept: meets a_max"
            if law.rest_band is None:
                rest_band = REST_BAND_SIGMAS * float(velocity_noise[id(task)][i])
                rest_reason = f"{REST_BAND_SIGMAS:g} sigma of the velocity noise"
                if rest_band < REST_BAND_FLOOR:
                    rest_band, rest_reason = REST_BAND_FLOOR, f"floor (5 sigma = {rest_band:.2g})"
            else:
                rest_band, rest_reason = law.rest_band, "given"
            damping = law.damping_translation if kind == "translation" else law.damping_rotation
            damping_reason = "given" if damping > 0 else "none given (the phase switches dissipate)"
            floor = law.passivity_damping * chosen.stiffness * law.period / 2.0
            if floor > damping:
                damping, damping_reason = floor, f"passivity: {law.passivity_damping:g} x K_0 T / 2"
            cap = MAX_DAMPING_GAIN * mass / law.period
            if damping > cap:
                damping, damping_reason = cap, f"capped at D T/m = {MAX_DAMPING_GAIN:g}"
            lever = float(np.abs(np.array(jacobians[id(task)])[:, i, :]).max())
            budget = None if bound is None or lever <= 0 else bound.budget
            restart_rate = 0.0 if budget is None else RESTART_SHARE * budget / lever
            speed = math.inf if budget is None or not law.governor else GOVERNOR_SHARE * budget / (
                lever * max(chosen.max_slope, 1e-12))
            speeds.append(speed)
            fic.retune(i, chosen)
            fic.configure(i, rest_band=rest_band, rest_phase=law.rest_phase, damping=damping,
                          hold_period=law.period, delay_ticks=law.assumed_delay_ticks, restart_rate=restart_rate)
            slopes[id(task)].append(max_axis_slope(chosen, fic.rule))
            designs.append(AxisDesign(task.name, str(names[i]), kind, mass, max_gain, max_gain_reason,
                                      widening.gain_before,
                                      loop_gain(max_axis_slope(chosen, fic.rule), law.period, mass),
                                      given_saturation, chosen.saturation, reason, widening.feasible, rest_band,
                                      rest_reason, damping, damping_reason, demand_before, demand_after, rate_reason,
                                      restart_rate, speed))
        if any(math.isfinite(speed) for speed in speeds):
            task.set_governor(law.period, np.array(speeds, dtype=float))
    loop_after = _loop_gain(robot, tasks, postures, law.period, slopes)
    robot.update(q_before, dq_before)
    return LawReport(law, designs, loop_before, loop_after, len(postures), bound, binding)


def _rate_bound(robot, fic_tasks: list, masses: dict, jacobians: dict, law: SampledDataLaw) -> tuple:
    """The rate bound (see the module) over the tasks' Jacobians at the postures: per task and axis
    (profile to size further, D before, D after, reason, x_b given), the RateBound (None without
    ``law.max_torque_rate``) and the binding joint and axis in words."""
    demands = {id(task): [force_rate_demand(profile, float(masses[id(task)][i]))[0]
                          for i, profile in enumerate(task.law.profiles)] for task in fic_tasks}
    unchanged = {id(task): [(profile, demands[id(task)][i], demands[id(task)][i], "no rate bound", profile.saturation)
                            for i, profile in enumerate(task.law.profiles)] for task in fic_tasks}
    if law.max_torque_rate is None or not fic_tasks:
        return unchanged, None, ""
    rows = [(task, i) for task in fic_tasks for i in range(task.rows)]
    stacked = np.concatenate([np.array(jacobians[id(task)]) for task in fic_tasks], axis=1)  # P x rows x n
    demand = np.array([demands[id(task)][i] for task, i in rows])
    finite = np.isfinite(demand)
    groups = [(id(task), task.axis_kinds[i]) for task, i in rows]
    kept_groups = [g for g, keep in zip(groups, finite) if keep]
    joint = joint_rate_demand(stacked[:, finite], demand[finite], kept_groups)
    posture, binding_joint = np.unravel_index(int(np.argmax(joint)), joint.shape)
    worst = float(joint.max())
    factors = rate_caps(stacked, demand, groups, law.rate_share * law.max_torque_rate)
    sized = {}
    for task in fic_tasks:
        band = {"translation": law.max_band_translation, "rotation": law.max_band_rotation}
        entries = []
        for i, profile in enumerate(task.law.profiles):
            before = demands[id(task)][i]
            mass = float(masses[id(task)][i])
            if not math.isfinite(before):
                entries.append((profile, before, before, "linear profile: not sized", profile.saturation))
                continue
            factor = factors[rows.index((task, i))]
            new, why = size_for_rate(profile, mass, factor * before, band[task.axis_kinds[i]])
            entries.append((new, before, force_rate_demand(new, mass)[0], why, profile.saturation))
        sized[id(task)] = entries
    after = np.array([sized[id(task)][i][2] for task, i in rows])
    joint_after = joint_rate_demand(stacked[:, finite], after[finite], kept_groups)
    contributions = np.abs(stacked[posture, :, binding_joint]) * np.where(finite, demand, 0.0)
    task, axis = rows[int(np.argmax(contributions))]
    names = getattr(task, "axes", None) or [f"joint {j}" for j in getattr(task, "joints", range(task.rows))]
    binding = (f"binding at joint '{robot.joint_names[binding_joint]}', posture {posture}, where {task.name} "
               f"{names[axis]} demands the most; the axes' demands capped to x {factors.min():.3g} at least")
    return sized, RateBound(law.max_torque_rate, law.rate_share, worst, float(joint_after.max()), int(binding_joint),
                            int(posture), float(factors.min())), binding
