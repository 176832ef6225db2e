"""An independent, plain-Python statement of SPEC 1-2 (profiles and one FIC axis).

It is the oracle of the shared test vectors (tests/vectors): the C++ core and the Python bindings
are each checked against the vectors it writes, so the two agree with each other and with the
specification. Written for clarity, not speed; it shares no code with the core.
"""

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class ReferenceProfile:
    kind: str  # "sigmoid" or "linear"
    k0: float
    x0: float = math.inf
    xb: float = math.inf
    fmax: float = math.inf
    shape: float = 20.0

    def force(self, e):
        if self.kind == "linear" or abs(e) < self.x0:
            return self.k0 * e
        b = (self.xb - self.x0) / self.shape
        df = self.fmax - self.k0 * self.x0
        if abs(e) < self.xb:
            return math.copysign(df * (1.0 - math.exp(-(abs(e) - self.x0) / b)) + self.k0 * self.x0, e)
        return math.copysign(self.fmax, e)

    def energy(self, e):
        if self.kind == "linear" or abs(e) < self.x0:
            return 0.5 * self.k0 * e * e
        b = (self.xb - self.x0) / self.shape
        df = self.fmax - self.k0 * self.x0
        reach = min(abs(e), self.xb)
        return (self.fmax * abs(e) - self.fmax * self.x0 + 0.5 * self.k0 * self.x0**2
                - (1.0 - math.exp(-(reach - self.x0) / b)) * b * df)


@dataclass
class ReferenceAxis:
    profile: ReferenceProfile
    rule: str = "antagonist"
    rest_band: float = 0.0
    rest_phase: str = "diverging"  # or "unchanged": at rest the phase of the last tick is kept
    damping: float = 0.0
    hold_period: float = 0.0
    delay_ticks: float = 0.0  # the measurement's age; the hold predicts the true error path
    diverging: bool = True
    x_max: float = 0.0
    k_c: float = 0.0
    e: float = 0.0
    log: list = field(default_factory=list)

    def stiffness(self, x_max):
        if abs(x_max) / 2.0 < 1e-6:
            return 0.0
        if abs(x_max) <= self.profile.x0:
            return 2.0 * self.profile.k0
        if self.rule == "antagonist":
            return 2.0 * self.profile.force(x_max) / x_max
        return 4.0 * self.profile.energy(x_max) / x_max**2

    def update(self, e, de, v):
        if not all(math.isfinite(value) for value in (e, de, v)):
            return 0.0
        e = e - self.delay_ticks * self.hold_period * v  # the error now, from a d-tick-old sample
        step = self.hold_period * de
        if abs(de) < self.rest_band:  # at rest (strictly inside the band)
            diverging = True if self.rest_phase == "diverging" else self.diverging
        else:
            diverging = e * de > 0.0
        # the convergence spring lives between 0 and x_max only
        between = (e >= 0.0) == (self.x_max >= 0.0) or e == 0.0 or self.x_max == 0.0
        if not (between and abs(e) <= abs(self.x_max)):
            diverging = True
        self.diverging = diverging
        if self.diverging:
            self.x_max, self.k_c = e, 0.0
            if abs(step) < 1e-9:
                h = self.profile.force(e + step / 2.0)
            else:
                peak = max(abs(self.profile.force(self.profile.x0)), self.profile.fmax)
                h = (self.profile.energy(e + step) - self.profile.energy(e)) / step
                h = max(-peak, min(peak, h))
        else:
            self.k_c = self.stiffness(self.x_max)
            low, high = sorted((0.0, self.x_max))
            point = min(max(e + step / 2.0, low), high)
            h = self.k_c * (point - self.x_max / 2.0)
            if self.rule == "original":
                h = max(-self.profile.fmax, min(self.profile.fmax, h))
        self.e = e
        return h - self.damping * v

    def stored_energy(self):
        if self.diverging:
            return self.profile.energy(self.e)
        return 0.5 * self.k_c * self.e * (self.e - self.x_max)
