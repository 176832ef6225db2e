"""The margin a zone's barrier needs against a push towards the zone, before a run (docs/theory.md,
"Zones: the margin against a push").

The pushed link, along the push's direction u, is a point of mass m_u = 1 / (u^T J M^-1 J^T u)
(J the translation Jacobian of the point the push acts at, M the joint-space inertia;
:func:`agonist.design.dynamics.effective_masses`). It meets the margin at the speed
v_0 = v_path + P tau / m_u: its planned speed towards the zone, plus the whole impulse P tau of the
push (its largest force P [N] over its longest duration tau [s]) as if nothing resisted it; and the
push keeps pushing with P across the margin. Inside the margin the barrier opposes
f(s) = min(k s, F_max) at the depth s = delta - d into it. The link stops where the net work
W(s) = integral_0^s (f - P) ds takes the kinetic energy E = m_u v_0^2 / 2:

    W(s) = k s^2 / 2 - P s                              for s <= F_max / k,
    W(s) = F_max s - F_max^2 / (2 k) - P s              beyond,

so it stops short of the zone's surface when W(delta) > E, and then rests at s = P / k, outside the
zone when F_max > P. The tasks' forces (their targets are kept out of the zone) and the barrier's
damper only take energy out: they are left out of the bound. With the barrier's default stiffness
k = F_max / delta, W(delta) = delta (F_max / 2 - P): the barrier needs F_max > 2 P and
delta > E / (F_max / 2 - P). The bound is E over the planned postures' largest. Units: SI.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from agonist.arm.robot import Robot
from agonist.design.dynamics import effective_masses
from agonist.errors import ConfigError
from agonist.validation import non_negative, positive, vector

_OWNER = "barrier_margin"


def stopping_depth(entry_energy: float, push_force: float, max_force: float, stiffness: float) -> float:
    """The depth s [m] into the margin at which W(s) = E (see the module): where a link that enters
    with ``entry_energy`` E [J] under a push of ``push_force`` P [N] stops against f = min(k s,
    F_max); infinite when F_max <= P (the push wins)."""
    energy, push = non_negative(_OWNER, "entry_energy", entry_energy, "J"), non_negative(_OWNER, "push_force",
                                                                                           push_force, "N")
    force, k = positive(_OWNER, "max_force", max_force, "N"), positive(_OWNER, "stiffness", stiffness, "N/m")
    ramp = (push + math.sqrt(push**2 + 2.0 * k * energy)) / k
    saturated = force / k
    if ramp <= saturated:
        return ramp
    if force <= push:
        return math.inf
    return saturated + (energy - (force**2 / (2.0 * k) - push * saturated)) / (force - push)


@dataclass(frozen=True)
class BarrierMargin:
    """The margin derivation of one pushed link against one zone (see the module)."""

    push_force_n: float  # P
    push_duration_s: float  # tau
    effective_mass_kg: float  # m_u at the posture of the largest entry energy
    effective_mass_range_kg: tuple  # m_u's smallest and largest over the postures
    path_speed_m_per_s: float  # v_path: the largest planned speed towards the zone
    entry_speed_m_per_s: float  # v_0 at the posture of the largest entry energy
    entry_energy_j: float  # E, the largest over the postures
    margin_m: float  # delta
    max_force_n: float  # F_max
    stiffness_n_per_m: float  # k (F_max / delta by default)
    stopping_depth_m: float  # s* with W(s*) = E
    rest_depth_m: float  # P / k: where the push holds the link against the barrier
    required_margin_m: float  # the smallest delta with W(delta) >= E at this F_max (and k)

    @property
    def holds(self) -> bool:
        """The link stops before the zone's surface and the barrier outlasts the push (F_max > P)."""
        return self.stopping_depth_m < self.margin_m and self.max_force_n > self.push_force_n

    def problem(self) -> Optional[str]:
        """Why the barrier does not hold the push out (None when it does)."""
        if self.max_force_n <= self.push_force_n:
            return (f"F_max = {self.max_force_n:g} N does not exceed the push's P = {self.push_force_n:g} N: "
                    f"the push holds the link inside the zone")
        if not self.holds:
            needed = (f"it needs delta >= {self.required_margin_m * 1e3:.1f} mm at F_max = {self.max_force_n:g} N"
                      if math.isfinite(self.required_margin_m) else
                      f"no delta holds it at F_max = {self.max_force_n:g} N (with k = F_max / delta the barrier "
                      f"needs F_max > 2 P = {2 * self.push_force_n:g} N)")
            return (f"the link enters with E = {self.entry_energy_j:.3g} J and stops {self.stopping_depth_m * 1e3:.1f} "
                    f"mm into the margin, beyond delta = {self.margin_m * 1e3:.1f} mm: {needed}")
        return None

    def lines(self) -> list:
        """The derivation with this run's numbers, as Markdown lines."""
        low, high = self.effective_mass_range_kg
        p, tau, m, k = self.push_force_n, self.push_duration_s, self.effective_mass_kg, self.stiffness_n_per_m
        return [f"- The push: P = {p:g} N at most, for tau = {tau:g} s at most.",
                f"- The pushed link's effective mass along the push, m_u = 1 / (u^T J M^-1 J^T u) at its centre of "
                f"mass: {low:.3g}-{high:.3g} kg over the planned postures; {m:.3g} kg where the entry energy is "
                f"largest.",
                f"- Its entry speed: v_0 = v_path + P tau / m_u = {self.path_speed_m_per_s:.3g} + "
                f"{p * tau / m:.3g} = {self.entry_speed_m_per_s:.3g} m/s (the planned speed towards the zone, plus "
                f"the push's whole impulse, unresisted); E = m_u v_0^2 / 2 = {self.entry_energy_j:.3g} J.",
                f"- The barrier: f = min(k s, F_max) with delta = {self.margin_m * 1e3:.1f} mm, F_max = "
                f"{self.max_force_n:g} N, k = {k:.4g} N/m. The net work W(s) = integral_0^s (f - P) ds reaches E at "
                f"s* = {self.stopping_depth_m * 1e3:.1f} mm into the margin (the smallest delta that holds at this "
                f"F_max: {self.required_margin_m * 1e3:.1f} mm); the push then holds the link at P / k = "
                f"{self.rest_depth_m * 1e3:.1f} mm into it.",
                f"- Verdict: {'holds' if self.holds else 'does not hold: ' + str(self.problem())}."]

    def as_dict(self) -> dict:
        return {**asdict(self), "holds": self.holds}


def required_margin(entry_energy: float, push_force: float, max_force: float,
                    stiffness: Optional[float] = None) -> float:
    """The smallest delta [m] whose W(delta) takes ``entry_energy`` [J] under ``push_force`` [N]
    against ``max_force`` [N]: E / (F_max / 2 - P) with the default k = F_max / delta (infinite for
    F_max <= 2 P), else the stopping depth at ``stiffness`` [N/m]."""
    if stiffness is not None:
        return stopping_depth(entry_energy, push_force, max_force, stiffness)
    share = positive(_OWNER, "max_force", max_force, "N") / 2.0 - non_negative(_OWNER, "push_force", push_force, "N")
    return non_negative(_OWNER, "entry_energy", entry_energy, "J") / share if share > 0 else math.inf


def barrier_margin(robot: Robot, frame: str, offset, direction, postures, velocities, push_force: float,
                   push_duration: float, margin: float, max_force: float,
                   stiffness: Optional[float] = None) -> BarrierMargin:
    """The derivation for a push of at most ``push_force`` P [N] for at most ``push_duration`` tau
    [s] along ``direction`` (world frame, normalised) at the point ``offset`` [m] of ``frame`` on
    ``robot``, over the planned ``postures`` [rad] and joint ``velocities`` [rad/s] (P x n each),
    against a barrier of ``margin`` delta [m] and ``max_force`` F_max [N] (``stiffness`` k [N/m];
    default F_max / delta, the barrier's own)."""
    push, tau = non_negative(_OWNER, "push_force", push_force, "N"), non_negative(_OWNER, "push_duration",
                                                                                push_duration, "s")
    delta, force = positive(_OWNER, "margin", margin, "m"), positive(_OWNER, "max_force", max_force, "N")
    k = force / delta if stiffness is None else positive(_OWNER, "stiffness", stiffness, "N/m")
    u = np.array(vector(_OWNER, "direction", direction, 3))
    if not np.linalg.norm(u) > 0:
        raise ConfigError(f"{_OWNER}: direction must not be zero, got {u.tolist()}")
    u /= np.linalg.norm(u)
    postures, velocities = np.atleast_2d(postures), np.atleast_2d(velocities)
    if postures.shape != velocities.shape or postures.shape[1] != robot.nq:
        raise ConfigError(f"{_OWNER}: postures and velocities must both be P x {robot.nq}, got {postures.shape} and "
                          f"{velocities.shape}")
    model = robot.copy()
    rows, inertias = [], []
    for q in postures:
        model.update(q)
        rows.append(u @ model.frame_jacobian(frame, offset)[:3])
        inertias.append(model.mass_matrix())
    masses = effective_masses(np.array(rows)[:, None, :], np.array(inertias))[:, 0]
    toward = np.maximum(np.einsum("pi,pi->p", np.array(rows), velocities), 0.0)
    entry = toward.max() + push * tau / masses
    energies = 0.5 * masses * entry**2
    worst = int(np.argmax(energies))
    energy = float(energies[worst])
    return BarrierMargin(push, tau, float(masses[worst]), (float(masses.min()), float(masses.max())),
                         float(toward.max()), float(entry[worst]), energy, delta, force, k,
                         stopping_depth(energy, push, force, k), push / k,
                         required_margin(energy, push, force, stiffness))
