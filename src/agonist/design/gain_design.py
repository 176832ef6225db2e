"""Fractal impedance gains designed for any arm and a control rate (docs/guide/gains.md, "Gains
for your own arm"): the end-effector's translation and rotation profiles and the elbow's
translation profile of paper 000's superimposed tasks, from the arm's model, the postures the run
will visit and the loop's rate, so that a user does not need Table 1's LWR 4+ numbers.

Per axis kind (end-effector translation, end-effector rotation, elbow translation), one
``Sigmoid(K_0, x_0, x_b, F_max, S)`` shared by its three world-aligned axes:

- m_eff of every axis u: 1 / (u^T J M^-1 J^T u), translation rows for translations, rotation rows
  for rotations (docs/theory.md, "Every slope counts"), its minimum and maximum over the postures;
  M is the model's, armature included, restricted to the joints that move the task frames (the
  others, e.g. a gripper's fingers, count as locked and are skipped everywhere);
- F_max from the joints' torque limits tau_max (``robot.torque_limits``): with every axis
  saturated at its worst-case sign, the torque of joint j is sum_k |J_kj| F_kind(k), and it must
  stay within ``torque_share`` x tau_max_j at every posture. Each kind's standalone maximum
  F_alone (the largest it could have with the other kinds at zero) is weighted by ``weights``, and
  one common scale s, the largest the superimposed constraint allows, sets
  F_kind = s w_kind F_alone_kind: the constraint is an equality at one joint and posture (the
  binding one), so no F_max could grow without another shrinking;
- K_0 given (``stiffness``), or from a bandwidth f: K_0 = m_min (2 pi f)^2 with m_min the lightest
  axis of the kind over the postures (the bandwidth is f there and lower on heavier axes and
  postures), or by default the largest the slope bound allows; in every case at most
  ``STIFFNESS_CAP_MARGIN`` x a_lin m_eff / (c T^2) on every axis of the kind, so that the linear
  region's slope c K_0 (2 K_0, the papers' convergence spring; (1 + sqrt 2 + 1) K_0, the continuous
  rule's reload) meets the bound of the sampled-data law (a_lin is that law's
  a_max of the axis without the motion bound's allowance for K_0 itself);
- x_0 with K_0 x_0 = ``linear_force_share`` x F_max (below F_max: the profile rises to F_max
  beyond x_0); x_b first F_max / K_0 (where the linear spring would reach F_max), then widened by
  the sampled-data law's ``widen_for_sampling`` until every slope the axis presents meets that
  law's a_max of each axis (``SampledDataLaw.axis_max_gain``), the widest over the kind's axes;
  S is ``shape`` and never reduced. A rotation error never exceeds pi: where the rotation band
  would end beyond it (a low rate, a soft K_0), its F_max is lowered until the band ends at
  ``ROTATION_BAND_MARGIN`` x pi (with K_0 kept, F_max, x_0 and x_b scale together and the slopes
  do not change), and the other kinds' common scale is raised to use what it leaves;
- with a band template for the kind (``bands``), the profile is a ``Bands`` instead: each
  template entry (rise_start, end, level) places a band at x_0 + p (F_max / K_0 - x_0) for its
  positions p and at level x F_max (so the one-band template ((0, 1, 1),) is the sigmoid above),
  and the sampled-data law widens the bands as it widens a sigmoid's;
- with ``max_torque_rate`` (the interface's r_max), last the rate bound of the sampled-data law
  (``agonist.design.rate_bound``): the kinds' force-rate demands, through the Jacobians onto the
  joints, within ``rate_share`` x r_max at every posture; a kind's profile is sized on its lightest
  axis (K_0 and F_max only lower, x_b only widens), so that the law applied with the same budget
  keeps it.

The design is made for a stated delay, encoder and velocity noise: ``GainDesign.law`` is the
``SampledDataLaw`` that states them, so that ``apply_sampled_data_law(tree, design.law, postures)``
keeps these profiles as they are and sets the hold, rest bands and damping. It also reports the
whole tree's a_loop = lambda_max(M^-1 sum_i J_i^T K_i J_i) T^2 (K_i each axis's steepest slope)
and the share of the limits gravity takes, and warns where either leaves no room.

Without encoder noise the K_0 cap falls as 1 / T^2 (a lower rate never gives a stiffer axis);
the noise bound (a torque rate per sigma_q) allows a K_0 that grows with T, so where it binds a
higher rate can give a softer axis.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Optional

import numpy as np

from agonist._core import (
    Band,
    Bands,
    ConvergenceRule,
    Profile,
    Sigmoid,
    linear_region_slope,
    loop_gain,
    max_axis_slope,
    widen_for_sampling,
)
from agonist.arm.robot import Robot
from agonist.design import dynamics
from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, rate_caps, size_for_rate
from agonist.design.sampled_data import RATE_SHARE, SampledDataLaw
from agonist.errors import ConfigError
from agonist.validation import non_negative, number, positive, whole
from agonist.validation import postures as validated_postures

#: The axis kinds, as the configs name them (``[end_effector] translation``, ...).
KINDS = ("end_effector.translation", "end_effector.rotation", "elbow.translation")
#: The most bands a template holds (a Bands profile's side).
MAX_TEMPLATE_BANDS = 16
#: A capped K_0 sits this far below the slope bound (at the bound itself the law reports infeasible).
STIFFNESS_CAP_MARGIN = 0.99
#: A rotation band that would end beyond pi is shrunk (with F_max) to end at this share of pi.
ROTATION_BAND_MARGIN = 0.999
#: Bisections of the common multiple of the kinds' rate factors (see _rate_sized).
RATE_MULTIPLE_BISECTIONS = 30
#: A posture may exceed a joint limit by this much [rad] (rounding of planned references).
LIMIT_TOLERANCE = 1e-9

_ROWS = {"translation": slice(0, 3), "rotation": slice(3, 6)}
_AXES = {"translation": ("x", "y", "z"), "rotation": ("rx", "ry", "rz")}


@dataclass
class KindDesign:
    """One axis kind's profile and the numbers behind it (translation: m, N, kg; rotation: rad,
    N m, kg m^2)."""

    name: str  #: e.g. "end_effector.translation"
    frame: str
    axes: tuple  #: the world-aligned axes that share the profile
    profile: Profile  #: a Sigmoid, or a Bands from a band template
    effective_mass_min: list  #: m_eff per axis, smallest over the postures
    effective_mass_max: list  #: m_eff per axis, largest over the postures
    design_mass: float  #: m_min: the lightest axis over the postures, used for K_0 from a bandwidth
    stiffness_reason: str
    stiffness_bound: float  #: the largest K_0 the slope bound allows on every axis [N/m or N m/rad]
    bandwidth_hz: float  #: sqrt(K_0 / m_min) / (2 pi): the bandwidth on the lightest axis [Hz]
    max_force_alone: float  #: F_alone: the largest F_max with the other kinds at zero
    max_gain: list  #: a_max per axis, the sampled-data law's
    max_gain_reason: list
    gain: list  #: a = k T^2 / m_eff of the steepest slope per axis (<= a_max)

    def as_dict(self) -> dict:
        """Plain numbers and strings (the profile as its parameters)."""
        values = {item.name: getattr(self, item.name) for item in fields(self)}
        return values | {"profile": profile_parameters(self.profile), "axes": list(self.axes)}


@dataclass
class GainDesign:
    """What :func:`design_gains` gives: the profiles, the numbers behind them and notes."""

    robot: str  #: the model's source
    end_effector: str
    elbow: Optional[str]
    rate_hz: float  #: the control rate 1 / T [Hz]
    rule: str
    torque_share: float  #: the share of every joint's torque limit all saturated axes may take
    weights: dict  #: w per kind: F_max = s w F_alone
    scale: float  #: s, the common scale of the weighted standalone maxima (of the kinds not lowered)
    worst_share: float  #: max over joints and postures of sum_k |J_kj| F_max(k) / tau_max_j
    gravity_share: float  #: max over joints and postures of |g_j(q)| / tau_max_j
    binding_joint: str
    binding_posture: int
    joint_share: dict  #: the worst share per joint of the chain over the postures
    postures: int
    loop_gain: float  #: a_loop = lambda_max(M^-1 sum_i J_i^T K_i J_i) T^2, worst over the postures [-]
    law: SampledDataLaw  #: the loop the design was sized for
    kinds: list  #: KindDesign per axis kind, in KINDS' order
    notes: list = field(default_factory=list)
    rate_bound: Optional[RateBound] = None  #: what the rate bound found (None without max_torque_rate)

    @property
    def period(self) -> float:
        """T = 1 / rate [s]."""
        return self.law.period

    def profile(self, name: str) -> Optional[Profile]:
        """The profile of a kind (``"end_effector.translation"``, ...), None for an elbow not designed."""
        if name not in KINDS:
            raise ConfigError(f"GainDesign: kind must be one of {', '.join(KINDS)}, got {name!r}")
        return next((kind.profile for kind in self.kinds if kind.name == name), None)

    def _end_effector(self, name: str) -> Profile:
        """The end effector's profile of a kind: every design has both of its kinds."""
        profile = self.profile(name)
        if profile is None:
            raise ConfigError(f"GainDesign: the design of {self.robot} has no {name} profile")
        return profile

    @property
    def end_effector_translation(self) -> Profile:
        return self._end_effector("end_effector.translation")

    @property
    def end_effector_rotation(self) -> Profile:
        return self._end_effector("end_effector.rotation")

    @property
    def elbow_translation(self) -> Optional[Profile]:
        return self.profile("elbow.translation")

    def as_dict(self) -> dict:
        """The design for a run's summary (plain numbers, strings and lists)."""
        values = {name: getattr(self, name) for name in (
            "robot", "end_effector", "elbow", "rate_hz", "rule", "torque_share", "weights", "scale", "worst_share",
            "gravity_share", "binding_joint", "binding_posture", "joint_share", "postures", "loop_gain", "notes")}
        values.update(period_s=self.period, law=asdict(self.law), kinds=[kind.as_dict() for kind in self.kinds],
                      rate_bound=None if self.rate_bound is None else asdict(self.rate_bound))
        return values

    def as_toml(self) -> str:
        """A TOML fragment in the experiment configs' format (``[end_effector]`` with ``frame``,
        ``translation`` and ``rotation``; ``[elbow]`` with ``frame`` and ``translation``), to paste
        into a config; every number is written so that it reads back exactly. The configurations
        take sigmoid tables: a design with a band template is refused (ConfigError)."""
        banded = [kind.name for kind in self.kinds if kind.profile.kind == "bands"]
        if banded:
            raise ConfigError(f"GainDesign.as_toml: {', '.join(banded)} have multi-band profiles, and the experiment "
                              f"configurations take sigmoid tables only; build the tasks from the design's profiles")
        lines = [f"# FIC gains from agonist.control.design_gains: {Path(self.robot.split(' (')[0]).name} at "
                 f"{self.rate_hz:g} Hz, delay {self.law.assumed_delay_ticks} tick(s), {self.rule} rule, "
                 f"torque share {self.torque_share:g}"]
        for task, frame in (("end_effector", self.end_effector), ("elbow", self.elbow)):
            if frame is None:
                continue
            lines += ["", f"[{task}]", f'frame = "{frame}"']
            for kind in self.kinds:
                if kind.name.startswith(task + "."):
                    entries = ", ".join(f"{key} = {value!r}" for key, value in profile_parameters(kind.profile).items())
                    lines.append(f"{kind.name.split('.')[1]} = {{ {entries} }}")
        return "\n".join(lines) + "\n"

    def table(self) -> str:
        """The design as a Markdown table, with the budget and the notes below it."""
        lines = [f"FIC gains for {self.robot} at {self.rate_hz:g} Hz (T = {self.period * 1e3:g} ms), "
                 f"{self.postures} posture(s), {self.rule} rule",
                 "",
                 "| kind | K_0 | x_0 | x_b | F_max | S | m_eff min-max | f [Hz] | a / a_max | K_0 from |",
                 "|---|---|---|---|---|---|---|---|---|---|"]
        for kind in self.kinds:
            p = kind.profile
            gains = max(a / bound for a, bound in zip(kind.gain, kind.max_gain))
            lines.append(f"| {kind.name} | {p.stiffness:.4g} | {p.linear_limit:.4g} | {p.saturation:.4g} "
                         f"| {p.max_force:.4g} | {p.shape:g} | {min(kind.effective_mass_min):.3g}-"
                         f"{max(kind.effective_mass_max):.3g} | {kind.bandwidth_hz:.3g} | {gains:.3g} "
                         f"| {kind.stiffness_reason} |")
        lines += ["", f"F_max = s w F_alone with s = {self.scale:.4g}; worst joint share {self.worst_share:.4g} of "
                      f"the limit at {self.binding_joint}, posture {self.binding_posture}; "
                      f"a_loop = {self.loop_gain:.3g}", ""]
        lines += [f"- {note}" for note in self.notes]
        return "\n".join(lines) + "\n"


def profile_parameters(profile: Profile) -> dict:
    """A Sigmoid's parameters as ``Sigmoid(**parameters)`` takes them (plain floats); a Bands
    profile's as ``Bands`` takes them, each band as [rise_start, end, level] (``Band(*entry)``)."""
    if profile.kind != "bands":
        return {name: float(getattr(profile, name))
                for name in ("stiffness", "linear_limit", "saturation", "max_force", "shape")}
    positive_limit, negative_limit = profile.side_linear_limits
    values = {"stiffness": float(profile.stiffness), "linear_limit": float(positive_limit),
              "bands": [[band.rise_start, band.end, band.level] for band in profile.bands],
              "shape": float(profile.shape)}
    negative = [[band.rise_start, band.end, band.level] for band in profile.negative_bands]
    if negative != values["bands"] or negative_limit != positive_limit:
        values |= {"negative_linear_limit": float(negative_limit), "negative_bands": negative}
    return values


def _frame(robot: Robot, field_name: str, frame) -> str:
    if not isinstance(frame, str):
        raise ConfigError(f"design_gains: {field_name} must be a frame name, got {frame!r}")
    try:
        robot.frame_id(frame)
    except ConfigError:
        raise ConfigError(f"design_gains: {field_name} = '{frame}' is not a frame of {robot.source}; frames: "
                          f"{', '.join(robot.frame_names)}") from None
    return frame


def _postures(robot: Robot, postures) -> np.ndarray:
    array = validated_postures("design_gains", postures, robot.nq)
    outside = (array < robot.lower_limits - LIMIT_TOLERANCE) | (array > robot.upper_limits + LIMIT_TOLERANCE)
    if outside.any():
        p, j = np.argwhere(outside)[0]
        raise ConfigError(f"design_gains: postures[{p}] has joint '{robot.joint_names[j]}' at {array[p, j]:g} rad, "
                          f"outside its limits [{robot.lower_limits[j]:g}, {robot.upper_limits[j]:g}]")
    return array


def _named_numbers(field_name: str, values: Optional[Mapping], names: tuple, unit: str) -> dict:
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise ConfigError(f"design_gains: {field_name} must map kinds ({', '.join(names)}) to numbers, got {values!r}")
    for name, value in values.items():
        if name not in names:
            raise ConfigError(f"design_gains: {field_name} has an unknown kind {name!r}; kinds: {', '.join(names)}")
        positive("design_gains", f"{field_name}['{name}']", value, unit)
    return {name: float(value) for name, value in values.items()}


def _band_templates(values: Optional[Mapping], names: tuple) -> dict:
    """The ``bands`` argument checked: kind -> a tuple of (rise_start, end, level) entries, 1 to
    MAX_TEMPLATE_BANDS, with 0 <= rise_start < end, each rise at or after the previous end, and
    0 < level <= 1 (a share of F_max: the torque budget bounds sup |F|)."""
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise ConfigError(f"design_gains: bands must map kinds ({', '.join(names)}) to band templates, got {values!r}")
    templates = {}
    for name, template in values.items():
        field_name = f"bands['{name}']"
        if name not in names:
            raise ConfigError(f"design_gains: bands has an unknown kind {name!r}; kinds: {', '.join(names)}")
        if isinstance(template, (str, bytes)) or not 1 <= len(template) <= MAX_TEMPLATE_BANDS:
            raise ConfigError(f"design_gains: {field_name} must hold 1 to {MAX_TEMPLATE_BANDS} (rise_start, end, "
                              f"level) entries, got {template!r}")
        previous_end, entries = 0.0, []
        for j, entry in enumerate(template):
            if isinstance(entry, (str, bytes)) or len(entry) != 3:
                raise ConfigError(f"design_gains: {field_name}[{j}] must be (rise_start, end, level), got {entry!r}")
            rise, end, level = (number("design_gains", f"{field_name}[{j}].{part}", value)
                                for part, value in zip(("rise_start", "end", "level"), entry))
            if not previous_end <= rise < end:
                raise ConfigError(f"design_gains: {field_name}[{j}] must have {previous_end:g} <= rise_start < end "
                                  f"(shares of the band [x_0, F_max / K_0]), got rise_start {rise:g}, end {end:g}")
            if not 0.0 < level <= 1.0:
                raise ConfigError(f"design_gains: {field_name}[{j}].level must be in (0, 1] (a share of F_max), "
                                  f"got {level:g}")
            previous_end = end
            entries.append((rise, end, level))
        templates[name] = tuple(entries)
    return templates


def _start_profile(k0: float, x0: float, force: float, shape: float, template: Optional[tuple]) -> Profile:
    """The kind's profile before the sampled-data law widens it: the sigmoid from x_0 to
    F_max / K_0, or the template's bands placed on that band (see the module)."""
    if template is None:
        return Sigmoid._sized(stiffness=k0, linear_limit=x0, saturation=force / k0, max_force=force, shape=shape)
    width = force / k0 - x0
    return Bands(stiffness=k0, linear_limit=x0, shape=shape,
                 bands=[Band(x0 + rise * width, x0 + end * width, level * force) for rise, end, level in template])


def _fraction(field_name: str, value, closed: bool) -> float:
    value = number("design_gains", field_name, value)
    if not (0.0 < value < 1.0 or (closed and value == 1.0)):
        raise ConfigError(f"design_gains: {field_name} must be in (0, 1{']' if closed else ')'}, got {value:g}")
    return value


def _armature_note(robot: Robot) -> Optional[str]:
    """A note when the model carries no armature (a URDF never does; an MJCF may set it)."""
    if robot.has_armature:
        return None
    return ("no armature in the model (rotor inertias): m_eff is the links' alone, the smallest a real arm can "
            "have, so the slope bound is sized for it (conservative for the real arm, and the rotations' m_eff is "
            "small: their K_0 and damping are the first a missing armature limits)")


def _kinematics(robot: Robot, frames: dict, postures: np.ndarray):
    """Per posture: the stacked task Jacobian (rows of every kind, in KINDS' order), M(q) and g(q)."""
    q_before, dq_before = robot.q.copy(), robot.dq.copy()
    jacobians, masses, gravity = [], [], []
    try:
        for q in postures:
            robot.update(q)
            full = {task: robot.frame_jacobian(frame) for task, frame in frames.items()}
            jacobians.append(np.vstack([full[name.split(".")[0]][_ROWS[name.split(".")[1]]]
                                        for name in KINDS if name.split(".")[0] in frames]))
            masses.append(robot.mass_matrix())
            gravity.append(robot.gravity())
    finally:
        robot.update(q_before, dq_before)
    return np.array(jacobians), np.array(masses), np.array(gravity)


def _budget(jacobians: np.ndarray, limits: np.ndarray, share: float, weights: list, fixed: Optional[dict] = None):
    """The torque budget (see the module): jacobians (P x 3 n_kinds x n_chain), limits tau_max
    (n_chain) [N m]; ``fixed`` maps a kind's index to an F_max it keeps. Returns F_alone per kind,
    the common scale s of the others, F_max per kind and the share of every joint's limit the
    saturated axes take at every posture (P x n_chain)."""
    lever = _levers(jacobians)
    budget = np.broadcast_to(share * limits, lever.shape[:2])
    alone = np.array([np.min(budget[lever[:, :, i] > 0] / lever[:, :, i][lever[:, :, i] > 0])
                      for i in range(lever.shape[2])])
    kept = np.zeros(lever.shape[2])
    for i, force in (fixed or {}).items():
        kept[i] = force
    weighted = np.where(kept > 0, 0.0, alone * np.asarray(weights))
    load, remaining = lever @ weighted, budget - lever @ kept
    scale = float(np.min(remaining[load > 0] / load[load > 0]))
    forces = kept + scale * weighted
    return alone, scale, forces, _shares(jacobians, limits, forces)


def _levers(jacobians: np.ndarray) -> np.ndarray:
    """sum over a kind's three rows of |J_kj| (P x n_chain x n_kinds)."""
    postures, rows, joints = jacobians.shape
    return np.abs(jacobians).reshape(postures, rows // 3, 3, joints).sum(axis=2).transpose(0, 2, 1)


def _shares(jacobians: np.ndarray, limits: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """The share of every joint's limit the kinds saturated at ``forces`` take (P x n_chain)."""
    return (_levers(jacobians) @ forces) / limits


def _gravity_notes(gravity_shares: np.ndarray, share: float, joint_names: list) -> list:
    """What gravity's share |g_j(q)| / tau_max_j (P x n_chain) leaves of the budget."""
    posture, joint = np.unravel_index(np.argmax(gravity_shares), gravity_shares.shape)
    worst = float(gravity_shares.max())
    notes = [f"gravity takes up to {worst:.3g} of a limit (joint '{joint_names[joint]}', posture {posture}): without "
             f"gravity compensation the axes carry it within their share {share:g}; with the robot's own, the "
             f"command adds it to theirs"]
    if worst > share:
        notes.append(f"WARNING: gravity alone needs more than the share {share:g} of a limit: without gravity "
                     f"compensation the saturated axes cannot carry the arm there")
    if worst + share > 1.0:
        notes.append(f"WARNING: with the robot's own gravity compensation the command can reach {worst + share:.3g} "
                     f"of a limit: lower torque_share")
    return notes


def _design_kind(name: str, frame: str, masses: np.ndarray, noise_gains: np.ndarray, force: float, alone: float,
                 stiffness: Optional[float], frequency: Optional[float], law: SampledDataLaw, rule: str,
                 linear_share: float, shape: float, template: Optional[tuple], notes: list) -> KindDesign:
    """One kind's profile from its axes' m_eff and noise gains over the postures (P x 3), its
    F_max and its band template (None: a sigmoid; see the module); appends its notes."""
    period = law.period
    m_min, m_max = masses.min(axis=0), masses.max(axis=0)
    g_max = noise_gains.max(axis=0)
    linear_bounds = [law.axis_max_gain(float(m), float(g), 0.0)[0] for m, g in zip(m_min, g_max)]
    bound = STIFFNESS_CAP_MARGIN * min(a * m for a, m in zip(linear_bounds, m_min)) / (
        linear_region_slope(1.0, rule) * period**2)
    design_mass = float(m_min.min())
    if stiffness is not None:
        k0, reason = stiffness, "given"
    elif frequency is not None:
        k0, reason = design_mass * (2.0 * math.pi * frequency) ** 2, f"bandwidth {frequency:g} Hz on m_min"
    else:
        k0, reason = bound, "the largest the slope bound allows"
    if k0 > bound:
        notes.append(f"{name}: K_0 = {k0:.4g} ({reason}) capped at {bound:.4g}, the slope bound at {1 / period:g} Hz "
                     f"(c K_0 T^2 / m_eff <= {STIFFNESS_CAP_MARGIN:g} a_max, c = {linear_region_slope(1.0, rule):.4g} "
                     f"for the {rule} rule)")
        k0, reason = bound, f"{reason}, capped by the slope bound"
    x0 = linear_share * force / k0
    start = _start_profile(k0, x0, force, shape, template)
    axis_bounds = [law.axis_max_gain(float(m), float(g), loop_gain(linear_region_slope(k0, rule), period, float(m)))
                   for m, g in zip(m_min, g_max)]
    widened = [widen_for_sampling(start, rule, period, float(m), a) for m, (a, _) in zip(m_min, axis_bounds)]
    if not all(w.feasible for w in widened):  # the linear region's slope is below every axis's a_max: cannot happen
        raise RuntimeError(f"design_gains: {name}: no band meets the slope bound although K_0 does")
    widest = max((w.profile for w in widened), key=lambda widened_profile: widened_profile.saturation)
    profile = widest if template is not None else Sigmoid._sized(
        stiffness=k0, linear_limit=x0, saturation=widest.saturation, max_force=force, shape=shape)
    return KindDesign(name, frame, _AXES[name.split(".")[1]], profile, m_min.tolist(), m_max.tolist(), design_mass,
                      reason, bound, math.sqrt(k0 / design_mass) / (2.0 * math.pi), alone,
                      [a for a, _ in axis_bounds], [why for _, why in axis_bounds],
                      [loop_gain(max_axis_slope(profile, rule), period, float(m)) for m in m_min])


def _rate_sized(kinds: list, jacobians: np.ndarray, law: SampledDataLaw, rule: str, joint_names: list,
                notes: list) -> tuple:
    """The kinds with their profiles sized for the rate bound of ``law`` over the stacked task
    Jacobians (P x 3 n_kinds x n_chain), and the RateBound; appends the notes. A kind's three axes
    share one profile, and a profile's demand scales as 1 / sqrt(m_eff): it is sized on its
    lightest axis for the smallest factor the water-filling gave its three, and that factor is then
    raised by one common multiple (at most back to its demand before) while the joints' demand
    meets the budget, since the smallest factor leaves the kind's other two axes below theirs."""
    if law.max_torque_rate is None:
        raise ConfigError("design_gains: the rate bound needs the law's max_torque_rate, got None")
    max_rate = float(law.max_torque_rate)
    budget = law.rate_share * max_rate
    groups = [kind.name for kind in kinds for _ in kind.axes]
    lightest = [min(kind.effective_mass_min) for kind in kinds]
    bands = [law.max_band_rotation if kind.name.endswith("rotation") else law.max_band_translation for kind in kinds]
    before = [force_rate_demand(kind.profile, mass)[0] for kind, mass in zip(kinds, lightest)]

    def demands(profiles: list) -> np.ndarray:
        return np.array([force_rate_demand(profile, float(m))[0]
                         for kind, profile in zip(kinds, profiles) for m in kind.effective_mass_min])

    initial = demands([kind.profile for kind in kinds])
    joint = joint_rate_demand(jacobians, initial, groups)
    posture, binding_joint = np.unravel_index(int(np.argmax(joint)), joint.shape)
    factors = rate_caps(jacobians, initial, groups, budget)
    smallest = np.array([factors[3 * i:3 * i + 3].min() for i in range(len(kinds))])

    def sized(multiple: float) -> list:
        return [size_for_rate(kind.profile, mass, min(1.0, multiple * factor) * demand, band)
                for kind, mass, factor, demand, band in zip(kinds, lightest, smallest, before, bands)]

    def fits(multiple: float) -> bool:
        return joint_rate_demand(jacobians, demands([p for p, _ in sized(multiple)]), groups).max() <= budget

    low, high = 1.0, 1.0 / float(smallest.min())
    if high > low and fits(high):
        low = high
    elif high > low:
        for _ in range(RATE_MULTIPLE_BISECTIONS):
            middle = 0.5 * (low + high)
            low, high = (middle, high) if fits(middle) else (low, middle)
    chosen = sized(low)
    result = []
    for kind, (profile, why) in zip(kinds, chosen):
        if why != "kept":
            notes.append(f"{kind.name}: sized for the rate bound ({why})")
        result.append(replace(kind, profile=profile,
                              bandwidth_hz=math.sqrt(profile.stiffness / kind.design_mass) / (2.0 * math.pi),
                              gain=[loop_gain(max_axis_slope(profile, rule), law.period, float(m))
                                    for m in kind.effective_mass_min]))
    after = joint_rate_demand(jacobians, demands([p for p, _ in chosen]), groups).max()
    bound = RateBound(max_rate, law.rate_share, float(joint.max()), float(after), int(binding_joint),
                      int(posture), float(min(1.0, low * smallest.min())))
    notes.append(f"rate bound: the joints' demand {bound.demand_before:.4g} N m/s before, {bound.demand_after:.4g} "
                 f"after, budget {bound.share:g} x {bound.max_torque_rate:g} = {bound.budget:.4g}; binding at joint "
                 f"'{joint_names[binding_joint]}', posture {posture}")
    return result, bound


def design_gains(robot: Robot, end_effector: str, elbow: Optional[str], postures, rate_hz: float, *,
                 torque_share: float = 0.5, bandwidth_hz: Optional[float] = None,
                 rotation_bandwidth_hz: Optional[float] = None, stiffness: Optional[Mapping] = None,
                 weights: Optional[Mapping] = None, linear_force_share: float = 0.5, shape: float = 20.0,
                 rule: str = "antagonist", delay_ticks: int = 1, position_noise: float = 1e-5,
                 velocity_noise: float = 1e-3, max_gain: Optional[float] = None,
                 max_torque_rate: Optional[float] = None, rate_share: float = RATE_SHARE,
                 bands: Optional[Mapping] = None) -> GainDesign:
    """Designs the FIC profiles of paper 000's superimposed tasks for ``robot`` at ``rate_hz``
    (see the module for the method and docs/guide/gains.md for the equations).

    Args:
        robot: the controller's model; its ``torque_limits`` tau_max [N m] must be finite and > 0
            on every joint that moves the task frames.
        end_effector: the end-effector frame (6-D task: translation and rotation).
        elbow: the elbow frame (3-D translation task), or None (a 6-DoF arm with no nullspace).
        postures: N x nq configurations the run will visit [rad], e.g. the planned q_ref(t).
        rate_hz: the control rate 1 / T [Hz].
        torque_share: the share of every joint's limit that all saturated axes together may take,
            in (0, 1] (the rest is left to gravity, other tasks and margins).
        bandwidth_hz: f of the translations (end-effector and elbow) [Hz]: K_0 = m_min (2 pi f)^2.
        rotation_bandwidth_hz: f of the end-effector rotations [Hz]; default ``bandwidth_hz``.
        stiffness: K_0 per kind (``{"end_effector.translation": ..., ...}``) [N/m or N m/rad]; a kind
            given here ignores the bandwidth; a kind with neither gets the largest the slope bound allows.
        weights: w per kind (relative, > 0; default 1 each): F_max = s w F_alone.
        linear_force_share: K_0 x_0 / F_max, in (0, 1).
        shape: S [-].
        rule: ``"antagonist"``, ``"original"`` or ``"continuous"``: the convergence rule whose slopes count.
        delay_ticks: d, the whole ticks of transport delay the loop has.
        position_noise: the encoder noise sigma_q [rad] the slope bound is sized for.
        velocity_noise: the velocity noise sigma_dq [rad/s] (for the law's rest bands).
        max_gain: a_max [-] for every axis instead of the law's per-axis bound.
        max_torque_rate: r_max [N m/s] of the interface (libfranka: 1000): the profiles are then
            sized for the rate bound too (``agonist.design.rate_bound``), after the torque budget
            and the slope bound; None leaves them to those two.
        rate_share: the share of r_max the axes' force-rate demands may take together, in (0, 1].
        bands: a band template per kind (``{"elbow.translation": ((0, 0.5, 0.6), (0.8, 1, 1))}``):
            each (rise_start, end, level) a band of a ``Bands`` profile, its positions shares of the
            designed band [x_0, F_max / K_0] and its level a share of F_max in (0, 1]; the kinds not
            named are sigmoids ((0, 1, 1) is the sigmoid's one band).

    Returns:
        GainDesign; the robot's state is left as it was.
    """
    owner = "design_gains"
    if not isinstance(robot, Robot):
        raise ConfigError(f"{owner}: robot must be an agonist Robot, got {type(robot).__name__}")
    rate = positive(owner, "rate_hz", rate_hz, "Hz")
    share = _fraction("torque_share", torque_share, closed=True)
    linear_share = _fraction("linear_force_share", linear_force_share, closed=False)
    shape = positive(owner, "shape (S)", shape)
    if rule not in ConvergenceRule.__members__:
        raise ConfigError(f"{owner}: rule must be one of {', '.join(ConvergenceRule.__members__)}, got {rule!r}")
    translation_f = None if bandwidth_hz is None else positive(owner, "bandwidth_hz", bandwidth_hz, "Hz")
    rotation_f = (translation_f if rotation_bandwidth_hz is None
                  else positive(owner, "rotation_bandwidth_hz", rotation_bandwidth_hz, "Hz"))
    frames = {"end_effector": _frame(robot, "end_effector", end_effector)}
    if elbow is not None:
        frames["elbow"] = _frame(robot, "elbow", elbow)
    names = tuple(name for name in KINDS if name.split(".")[0] in frames)
    given_stiffness = _named_numbers("stiffness", stiffness, names, "N/m or N m/rad")
    templates = _band_templates(bands, names)
    weight = {name: 1.0 for name in names} | _named_numbers("weights", weights, names, "")
    law = SampledDataLaw(period=1.0 / rate, assumed_delay_ticks=whole(owner, "delay_ticks", delay_ticks),
                         max_gain=None if max_gain is None else positive(owner, "max_gain (a_max)", max_gain),
                         position_noise=non_negative(owner, "position_noise", position_noise, "rad"),
                         velocity_noise=non_negative(owner, "velocity_noise", velocity_noise, "rad/s"),
                         max_torque_rate=max_torque_rate, rate_share=rate_share)
    postures = _postures(robot, postures)
    period = law.period

    jacobians, mass_matrices, gravity = _kinematics(robot, frames, postures)
    chain = np.flatnonzero(np.any(jacobians != 0.0, axis=(0, 1)))
    limits = robot.torque_limits[chain]
    for joint, limit in zip(chain, limits):
        if not (math.isfinite(limit) and limit > 0.0):
            raise ConfigError(f"{owner}: the torque limit of joint '{robot.joint_names[joint]}' must be finite and "
                              f"> 0 (robot.torque_limits [N m]), got {limit:g}")
    jacobians = jacobians[:, :, chain]
    chain_masses = mass_matrices[:, chain][:, :, chain]
    axis_masses = dynamics.effective_masses(jacobians, chain_masses)
    noise_gains = np.abs(jacobians).max(axis=2) * np.linalg.norm(jacobians, axis=2)
    alone, scale, max_forces, shares = _budget(jacobians, limits, share, [weight[name] for name in names])
    binding_posture, binding = np.unravel_index(np.argmax(shares), shares.shape)
    gravity_shares = np.abs(gravity[:, chain]) / limits

    notes = [note for note in [_armature_note(robot)] if note]
    notes += _gravity_notes(gravity_shares, share, [robot.joint_names[j] for j in chain])
    skipped = [name for j, name in enumerate(robot.joint_names) if j not in set(chain)]
    if skipped:
        notes.append(f"joints that move no task frame are skipped (locked): {', '.join(skipped)}")

    def design(forces: np.ndarray) -> tuple:
        kind_notes: list = []
        return [_design_kind(name, frames[name.split(".")[0]], axis_masses[:, 3 * i:3 * i + 3],
                             noise_gains[:, 3 * i:3 * i + 3], float(forces[i]), float(alone[i]),
                             given_stiffness.get(name), rotation_f if name.endswith("rotation") else translation_f,
                             law, rule, linear_share, shape, templates.get(name), kind_notes)
                for i, name in enumerate(names)], kind_notes

    kinds, kind_notes = design(max_forces)
    rotation = names.index("end_effector.rotation")
    if kinds[rotation].profile.saturation > math.pi:
        # A rotation error never exceeds pi: with K_0 kept, F_max, x_0 and x_b scale together (the
        # slopes do not change), so F_max is lowered until the band ends inside pi and the other
        # kinds share what it leaves.
        lowered = ROTATION_BAND_MARGIN * math.pi / kinds[rotation].profile.saturation * max_forces[rotation]
        notes.append(f"end_effector.rotation: F_max lowered from {max_forces[rotation]:.4g} to {lowered:.4g} N m so "
                     f"that its band ends inside pi (it needed x_b = {kinds[rotation].profile.saturation:.3g} rad); "
                     f"the other kinds share what it leaves")
        alone, scale, max_forces, shares = _budget(jacobians, limits, share, [weight[name] for name in names],
                                                   fixed={rotation: lowered})
        binding_posture, binding = np.unravel_index(np.argmax(shares), shares.shape)
        kinds, kind_notes = design(max_forces)
    notes += kind_notes
    notes.append(f"F_max = s w F_alone, s = {scale:.4g}: binding at joint '{robot.joint_names[chain[binding]]}', "
                 f"posture {binding_posture}")
    rate_bound = None
    if law.max_torque_rate is not None:
        kinds, rate_bound = _rate_sized(kinds, jacobians, law, rule, [robot.joint_names[j] for j in chain], notes)
        shares = _shares(jacobians, limits, np.array([kind.profile.max_force for kind in kinds]))
    slopes = np.concatenate([[max_axis_slope(kind.profile, rule)] * 3 for kind in kinds])
    joint_stiffness = np.einsum("pri,r,prj->pij", jacobians, slopes, jacobians)
    loop = dynamics.superimposed_loop_gain(joint_stiffness, chain_masses, period)
    if loop > law.stable_gain():
        notes.append(f"WARNING: the superimposed axes' a_loop = {loop:.3g} exceeds the stability bound "
                     f"{law.stable_gain():.3g} of each axis: state lower bandwidths")
    return GainDesign(robot.source, end_effector, elbow, rate, rule, share, weight, scale, float(shares.max()),
                      float(gravity_shares.max()),
                      robot.joint_names[chain[binding]], int(binding_posture),
                      {robot.joint_names[j]: float(s) for j, s in zip(chain, shares.max(axis=0))},
                      len(postures), loop, law, kinds, notes, rate_bound)
