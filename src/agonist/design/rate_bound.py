"""The rate bound (docs/theory.md, "The rate bound"): the force rate a fractal impedance axis
demands when it oscillates, mapped through the Jacobians onto the joints' torque rates, kept
within the share of the interface's torque-rate limit that the design allows.

An axis that oscillates at an amplitude A behaves like a spring of stiffness F(A)/A on its
effective mass m, at omega(A) = sqrt(F(A) / (A m)), and demands a force rate of about
F(A) omega(A) = F(A)^(3/2) / sqrt(A m). Its largest value over every amplitude is the axis's
demand D: in the linear region K_0^(3/2) x_0 / sqrt(m) (at A = x_0), in the band the peak of the
sigmoid's rise, and near x_b F_max^(3/2) / sqrt(x_b m). A multi-band profile is scanned on both of its
sides, its breakpoints included. Once the demand passes the interface's
limit, the limiter's lag sustains a limit cycle (the rate-limited oscillation of flight control);
a 1-D probe (2 kg, 1 kHz, one tick of delay, 2000 N/s) rides through every push up to a demand
of about 1.2 times the limit and limit-cycles from about 1.4.

On an arm the demands of the axes reach joint j through the Jacobian: for the axes of one task
and one kind (a frame's translations, its rotations), which oscillate along one direction at a
time, ||(J_aj D_a)_a||_2; summed over the tasks and kinds that share the joint; the largest over
the postures of the run. The design keeps that within ``share`` x r_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agonist._core import Band, Bands, Profile, Sigmoid
from agonist.errors import ConfigError

#: Amplitudes scanned across a sigmoid's band [x_0, x_b], or a multi-band side's bands (the
#: demand peaks in a band or at its ends).
BAND_SAMPLES = 4000
#: Bisections of a band width or a force.
BISECTIONS = 60


def _resized(profile: Profile, **changes) -> Profile:
    """The profile with ``stiffness`` (K_0), ``saturation`` (x_b) or ``max_force`` (F_max) changed.
    A sigmoid takes them as they are. A multi-band profile keeps its shape: K_0 is its own, every
    rise start and breakpoint of both sides is stretched by one factor about its side's x~_0 so
    that the last breakpoint is x_b, and every level is scaled by one factor so that the largest
    is F_max."""
    if profile.kind != "bands":
        values = {name: float(getattr(profile, name))
                  for name in ("stiffness", "linear_limit", "saturation", "max_force", "shape")} | changes
        return Sigmoid._sized(**values)
    limits = profile.side_linear_limits
    sides = [(limits[0], profile.bands), (limits[1], profile.negative_bands)]
    saturation = changes.get("saturation", profile.saturation)
    stretch = min((saturation - x0) / (bands[-1].end - x0) for x0, bands in sides)
    largest = max(band.level for _, bands in sides for band in bands)
    scale = changes.get("max_force", largest) / largest

    def side(x0: float, bands: list) -> list:
        return [Band(x0 + stretch * (band.rise_start - x0), x0 + stretch * (band.end - x0), scale * band.level)
                for band in bands]

    return Bands(stiffness=changes.get("stiffness", profile.stiffness), linear_limit=limits[0],
                 bands=side(*sides[0]), shape=profile.shape, negative_linear_limit=limits[1],
                 negative_bands=side(*sides[1]))


def _amplitudes(profile: Profile, x0: float, bands: list) -> np.ndarray:
    """The amplitudes scanned on one side: its band [x~_0, x_b], each breakpoint and the double
    below it, and just beyond x_b."""
    xb = profile.saturation
    edges = [x for band in bands for x in (band.rise_start, np.nextafter(band.end, 0.0), band.end)]
    return np.sort(np.concatenate([[x0], np.linspace(x0, xb, BAND_SAMPLES)[1:], edges, [xb * (1 + 1e-12)]]))


def force_rate_demand(profile: Profile, mass: float) -> tuple:
    """(D [N/s or N m/s], A [m or rad]): the largest |F(A)|^(3/2) / sqrt(|A| m) over the amplitudes
    A of a sigmoid or multi-band profile (both sides, A < 0 on the negative one) on an effective
    mass ``mass`` [kg or kg m^2], and where it peaks. A linear profile's demand grows without
    bound with A: (inf, inf)."""
    if not (math.isfinite(mass) and mass > 0):
        raise ConfigError(f"force_rate_demand: mass (m_eff) must be finite and > 0 [kg or kg m^2], got {mass}")
    if profile.kind == "linear":
        return math.inf, math.inf
    limits = profile.side_linear_limits
    best = (-math.inf, 0.0)
    for sign, x0, bands in ((1.0, limits[0], profile.bands), (-1.0, limits[1], profile.negative_bands)):
        amplitudes = _amplitudes(profile, x0, bands)
        demand = np.abs(np.asarray(profile.force(sign * amplitudes))) ** 1.5 / np.sqrt(amplitudes * mass)
        peak = int(np.argmax(demand))
        if demand[peak] > best[0]:
            best = (float(demand[peak]), float(sign * amplitudes[peak]))
    return best


def _boundary(too_fast, low: float, high: float) -> tuple:
    """(low, high) bracketing where ``too_fast`` (True at low, False at high) turns False."""
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if too_fast(middle) else (low, middle)
    return low, high


def size_for_rate(profile: Profile, mass: float, target: float, max_band: float) -> tuple:
    """The sigmoid or multi-band ``profile`` sized so that its demand on ``mass`` is at most ``target``
    [N/s or N m/s], and the reason: K_0 lowered when the linear region alone demands more (x_0 kept),
    then the band widened up to ``max_band`` [m or rad] (F_max kept), then F_max lowered at that band
    (for a multi-band profile x_b is its last breakpoint and F_max its largest level, see _resized).
    K_0, F_max and S never rise and x_b never narrows; a profile that meets the target is returned
    unchanged. Returns (profile, reason)."""
    if not (math.isfinite(target) and target > 0):
        raise ConfigError(f"size_for_rate: target must be finite and > 0 [N/s or N m/s], got {target}")
    if force_rate_demand(profile, mass)[0] <= target:
        return profile, "kept"

    def too_fast(candidate: Profile) -> bool:
        return force_rate_demand(candidate, mass)[0] > target

    reasons = []
    x0 = max(profile.side_linear_limits)  # the linear region reaches K_0 x~_0 on the wider side
    stiffness = float(profile.stiffness)
    if stiffness**1.5 * x0 / math.sqrt(mass) > target:  # the linear region alone
        stiffness = (target * math.sqrt(mass) / x0) ** (2.0 / 3.0) * (1 - 1e-9)
        reasons.append(f"K0 {profile.stiffness:.4g} -> {stiffness:.4g}")
    sized = _resized(profile, stiffness=stiffness)
    band = max(float(profile.saturation), max_band)
    widest = _resized(sized, saturation=band)
    if too_fast(sized) and not too_fast(widest):
        _, saturation = _boundary(lambda x: too_fast(_resized(sized, saturation=x)), float(sized.saturation), band)
        sized = _resized(sized, saturation=saturation)
        reasons.append(f"x_b {profile.saturation:.4g} -> {saturation:.4g}")
    elif too_fast(sized):
        force, _ = _boundary(lambda f: not too_fast(_resized(widest, max_force=f)), 1e-9 * float(profile.max_force),
                             float(profile.max_force))
        sized = _resized(widest, max_force=force)
        reasons.append(f"x_b {profile.saturation:.4g} -> {band:.4g}, F_max {profile.max_force:.4g} -> {force:.4g}")
    return sized, "; ".join(reasons)


def joint_rate_demand(jacobians: np.ndarray, demands: np.ndarray, groups) -> np.ndarray:
    """The torque rate [N m/s] the axes demand of each joint (P x n): ``jacobians`` (P x rows x n)
    of the stacked axes, ``demands`` (rows) their D, ``groups`` (rows) a label per row: within a
    group (a task's translations, its rotations) ||(J_aj D_a)_a||_2, summed over the groups."""
    jacobians = np.asarray(jacobians, float)
    demands = np.asarray(demands, float)
    labels = list(groups)
    total = np.zeros((jacobians.shape[0], jacobians.shape[2]))
    for label in dict.fromkeys(labels):
        rows = [i for i, name in enumerate(labels) if name == label]
        total += np.linalg.norm(jacobians[:, rows, :] * demands[rows, None], axis=1)
    return total


def rate_caps(jacobians: np.ndarray, demands: np.ndarray, groups, budget: float) -> np.ndarray:
    """The factor (<= 1, per row) each axis's demand target gets so that the joints' demand
    (:func:`joint_rate_demand`) meets ``budget`` [N m/s] at every posture, by water-filling: each
    axis's largest torque-rate contribution on any joint, c_i = max |J_ij| D_i, is capped at a
    common C, the largest for which the budget holds; axes below the cap keep factor 1, as do rows
    of infinite demand (linear profiles, which the bound cannot size)."""
    jacobians = np.asarray(jacobians, float)
    demands = np.asarray(demands, float)
    labels = list(groups)
    finite = np.isfinite(demands)
    kept = [label for label, keep in zip(labels, finite) if keep]
    factors = np.ones(len(demands))
    if not finite.any() or joint_rate_demand(jacobians[:, finite], demands[finite], kept).max() <= budget:
        return factors
    contribution = np.abs(jacobians[:, finite]).max(axis=(0, 2)) * demands[finite]

    def capped(cap: float) -> np.ndarray:
        return np.minimum(1.0, cap / np.maximum(contribution, 1e-300))

    low, high = 0.0, float(contribution.max())
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        fits = joint_rate_demand(jacobians[:, finite], demands[finite] * capped(middle), kept).max() <= budget
        low, high = (middle, high) if fits else (low, middle)
    factors[finite] = capped(low)
    return factors


@dataclass
class RateBound:
    """What the rate bound found and set (rates in N m/s)."""

    max_torque_rate: float  #: r_max of the interface
    share: float  #: the share of r_max the axes may demand together
    demand_before: float  #: the largest joint demand over the postures, before
    demand_after: float  #: ... and after the sizing
    binding_joint: int  #: the joint (index) where the demand before peaks
    binding_posture: int
    scale: float  #: the smallest factor an axis's demand target got against its demand before (1: none changed)

    @property
    def budget(self) -> float:
        """share x r_max [N m/s]."""
        return self.share * self.max_torque_rate
