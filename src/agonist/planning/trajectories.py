"""Reference trajectories of a point, with their velocities (the papers' references).

Each trajectory is an immutable dataclass, validated at construction (a bad parameter raises
:class:`~agonist.ConfigError` naming the field and its value). All of them offer

- ``position(t)`` -> (3,) [m] and ``velocity(t)`` -> (3,) [m/s] at a time t [s];
- ``sample(times)`` -> ``(positions (N, 3), velocities (N, 3))``, vectorised;
- ``rotation``: the constant target orientation (3 x 3), or None for "keep the orientation the
  end-effector has at the start";
- ``period`` [s]: the time after which the motion repeats;
- ``ramp`` [s]: a smooth start from rest (default 0, no ramp). With a ramp T > 0 the path is
  followed in a warped time tau(t): tau'(t) = (1 - cos(pi t / T)) / 2 for 0 <= t < T and 1
  afterwards, so tau(t) = t / 2 - T / (2 pi) sin(pi t / T) during the ramp and t - T / 2
  after it. The reference starts at rest at the path's t = 0 point, its velocity and
  acceleration are continuous, and after the ramp it runs at full speed, T / 2 behind the
  unramped path. Before t = 0 a ramped trajectory holds its start point.

Units: SI, times in s, positions in m in the robot's base (world) frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import ClassVar, Optional

import numpy as np
from numpy.typing import ArrayLike

from agonist.errors import ConfigError
from agonist.validation import finite, non_negative, positive, rotation, vector


def _point(owner: str, name: str, value) -> np.ndarray:
    array = np.array(vector(owner, name, value, 3, "m"))
    array.flags.writeable = False
    return array


def _rotation(owner: str, value) -> Optional[np.ndarray]:
    if value is None:
        return None
    matrix = np.array(rotation(owner, "rotation", value))
    matrix.flags.writeable = False
    return matrix


class Trajectory:
    """The interface shared by the trajectories (see the module docstring).

    A subclass is a frozen dataclass with the fields ``rotation`` and ``ramp``; it implements
    ``_check()`` (validates and normalises its own fields) and ``_path(tau)`` (positions and
    velocities of the unramped path at the times ``tau``, vectorised).
    """

    rotation: Optional[np.ndarray]
    ramp: float

    def __post_init__(self):
        owner = type(self).__name__
        object.__setattr__(self, "rotation", _rotation(owner, self.rotation))
        object.__setattr__(self, "ramp", non_negative(owner, "ramp", self.ramp))
        self._check(owner)

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    def _check(self, owner: str) -> None:
        raise NotImplementedError

    def _path(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _warp(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The warped time tau(t) and its rate tau'(t) of the smooth start (module docstring)."""
        if self.ramp == 0.0:
            return times, np.ones_like(times)
        ramp = self.ramp
        during = np.clip(times, 0.0, ramp)
        tau = during / 2 - ramp / (2 * np.pi) * np.sin(np.pi * during / ramp) + np.maximum(times - ramp, 0.0)
        rate = np.where(times >= ramp, 1.0, (1 - np.cos(np.pi * during / ramp)) / 2)
        return tau, np.where(times <= 0.0, 0.0, rate)

    def sample(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 3) [m] and velocities (N, 3) [m/s] at the times (N,) [s]."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if not np.isfinite(times).all():
            raise ConfigError(f"{type(self).__name__}.sample: times must be finite, got {times}")
        tau, rate = self._warp(times)
        positions, velocities = self._path(tau)
        return positions, velocities * rate[:, None]

    def position(self, t: float) -> np.ndarray:
        """Position (3,) [m] at time t [s]."""
        return self.sample([t])[0][0]

    def velocity(self, t: float) -> np.ndarray:
        """Velocity (3,) [m/s] at time t [s]."""
        return self.sample([t])[1][0]


@dataclass(frozen=True, eq=False)
class Hold(Trajectory):
    """A point held still at ``centre`` (a target that stays where it is put, e.g. while a hand
    guides the arm).

    Args:
        centre: [m].  hold_period: the time [s] one period of the hold counts (> 0).
        rotation: constant target orientation, or None (keep the start's).
    """

    centre: ArrayLike = (0.6, 0.0, 0.5)
    hold_period: float = 1.0
    rotation: Optional[np.ndarray] = None
    ramp: float = 0.0

    def _check(self, owner: str) -> None:
        self._set("centre", _point(owner, "centre", self.centre))
        self._set("hold_period", positive(owner, "hold_period", self.hold_period))

    @property
    def period(self) -> float:
        """hold_period [s]."""
        return self.hold_period

    def _path(self, tau):
        return np.tile(self.centre, (len(tau), 1)), np.zeros((len(tau), 3))


@dataclass(frozen=True, eq=False)
class FigureEight(Trajectory):
    """The figure-of-8 of paper 000's public implementation, in a plane x = const:

        x = c_x,  y = c_y + a_y sin(2 pi f_y s t),  z = c_z + a_z sin(2 pi f_z s t)

    with the defaults c = (0.6, 0, 0.5) m, a_y = 0.1 m, a_z = 0.2 m, f_y = 0.5 Hz,
    f_z = 0.25 Hz and the speed scale s = 1: y runs twice as fast as z, so the path is an 8
    standing upright, x = 0.6, |y| <= 0.1, 0.3 <= z <= 0.7, with period 4 s / s.

    Args:
        centre: c [m].
        amplitude_y, amplitude_z: a_y, a_z [m], >= 0.
        frequency_y, frequency_z: f_y, f_z [Hz] at speed 1, > 0 and in a rational ratio.
        speed: s, the time scale (> 0): 2 runs the 8 twice as fast.
        rotation: constant target orientation, or None (keep the start's).
        ramp: duration [s] of the smooth start from rest (module docstring), 0 for none.
    """

    centre: ArrayLike = (0.6, 0.0, 0.5)
    amplitude_y: float = 0.1
    amplitude_z: float = 0.2
    frequency_y: float = 0.5
    frequency_z: float = 0.25
    speed: float = 1.0
    rotation: Optional[np.ndarray] = None
    ramp: float = 0.0

    def _check(self, owner: str) -> None:
        self._set("centre", _point(owner, "centre", self.centre))
        for name in ("amplitude_y", "amplitude_z"):
            self._set(name, non_negative(owner, name, getattr(self, name)))
        for name in ("frequency_y", "frequency_z", "speed"):
            self._set(name, positive(owner, name, getattr(self, name)))
        ratio = Fraction(self.frequency_y / self.frequency_z).limit_denominator(1000)
        if not math.isclose(float(ratio), self.frequency_y / self.frequency_z, rel_tol=1e-9):
            raise ConfigError(f"{owner}: frequency_y / frequency_z must be a ratio of small integers for the "
                              f"path to repeat, got {self.frequency_y} / {self.frequency_z}")

    @property
    def period(self) -> float:
        """The common period [s] of y and z: q / (f_z s) for f_y / f_z = p / q in lowest terms."""
        ratio = Fraction(self.frequency_y / self.frequency_z).limit_denominator(1000)
        return ratio.denominator / (self.frequency_z * self.speed)

    def _path(self, tau):
        omega_y = 2 * np.pi * self.frequency_y * self.speed
        omega_z = 2 * np.pi * self.frequency_z * self.speed
        positions = np.tile(self.centre, (tau.size, 1))
        velocities = np.zeros_like(positions)
        positions[:, 1] += self.amplitude_y * np.sin(omega_y * tau)
        positions[:, 2] += self.amplitude_z * np.sin(omega_z * tau)
        velocities[:, 1] = self.amplitude_y * omega_y * np.cos(omega_y * tau)
        velocities[:, 2] = self.amplitude_z * omega_z * np.cos(omega_z * tau)
        return positions, velocities


@dataclass(frozen=True, eq=False)
class Line(Trajectory):
    """Back and forth along a straight line (paper 000's line, along y, 0.5 m stroke
    about (0.6, 0, 0.5), peak speed 0.4-0.7 m/s).

    The profile is a cosine, the smoothest periodic stroke (continuous in every derivative):

        p(t) = c - A cos(w t) d,   A = stroke / 2,   w = peak_speed / A,

    so the speed is A w sin(w t), peaking at ``peak_speed`` mid-stroke, and zero at both ends;
    the motion starts at rest at c - A d, and the period is 2 pi A / peak_speed (pi s with the
    defaults). The paper gives only the stroke and the peak-speed range; the cosine is this
    implementation's choice.

    Args:
        centre: c [m], the middle of the stroke.
        direction: d, the line's direction (normalised here; default +y).
        stroke: 2 A [m], end to end (> 0).
        peak_speed: [m/s] (> 0), default 0.5.
        rotation: constant target orientation, or None (keep the start's).
        ramp: duration [s] of an extra smooth start (module docstring); the cosine already
            starts at rest, so the default is 0.
    """

    centre: ArrayLike = (0.6, 0.0, 0.5)
    direction: ArrayLike = (0.0, 1.0, 0.0)
    stroke: float = 0.5
    peak_speed: float = 0.5
    rotation: Optional[np.ndarray] = None
    ramp: float = 0.0

    def _check(self, owner: str) -> None:
        self._set("centre", _point(owner, "centre", self.centre))
        direction = np.array(_point(owner, "direction", self.direction))
        if np.linalg.norm(direction) < 1e-9:
            raise ConfigError(f"{owner}: direction must be non-zero, got {self.direction}")
        direction /= np.linalg.norm(direction)
        direction.flags.writeable = False
        self._set("direction", direction)
        self._set("stroke", positive(owner, "stroke", self.stroke))
        self._set("peak_speed", positive(owner, "peak_speed", self.peak_speed))

    @property
    def period(self) -> float:
        """2 pi A / peak_speed [s]."""
        return 2 * np.pi * (self.stroke / 2) / self.peak_speed

    def _path(self, tau):
        amplitude = self.stroke / 2
        omega = self.peak_speed / amplitude
        positions = self.centre - amplitude * np.cos(omega * tau)[:, None] * self.direction
        velocities = amplitude * omega * np.sin(omega * tau)[:, None] * self.direction
        return positions, velocities


@dataclass(frozen=True, eq=False)
class Circle(Trajectory):
    """A circle at constant angular speed in a horizontal plane (paper 002's crank):

        p(t) = c + r (cos phi, sin phi, 0),   phi = phi_0 + 2 pi t / T  (or minus, clockwise)

    Args:
        centre: c [m] (the crank origin: the end-effector point at the nominal posture).
        radius: r [m] (> 0), default 0.1.
        period: T [s] per revolution (> 0): ``Circle.STANDARD_PERIOD`` (13 s, default) or
            ``Circle.FAST_PERIOD`` (4 s).
        start_angle: phi_0 [rad], measured from +x about +z.
        clockwise: seen from above (+z), default counter-clockwise.
        rotation: constant target orientation, or None (keep the start's).
        ramp: duration [s] of the smooth start from rest (module docstring), 0 for none.
    """

    STANDARD_PERIOD: ClassVar[float] = 13.0
    FAST_PERIOD: ClassVar[float] = 4.0

    centre: np.ndarray
    radius: float = 0.1
    period: float = 13.0
    start_angle: float = 0.0
    clockwise: bool = False
    rotation: Optional[np.ndarray] = None
    ramp: float = 0.0

    def _check(self, owner: str) -> None:
        self._set("centre", _point(owner, "centre", self.centre))
        self._set("radius", positive(owner, "radius", self.radius))
        self._set("period", positive(owner, "period", self.period))
        self._set("start_angle", finite(owner, "start_angle", self.start_angle))
        self._set("clockwise", bool(self.clockwise))

    def _path(self, tau):
        omega = (-2 * np.pi if self.clockwise else 2 * np.pi) / self.period
        angle = self.start_angle + omega * tau
        positions = np.tile(self.centre, (tau.size, 1))
        velocities = np.zeros_like(positions)
        positions[:, 0] += self.radius * np.cos(angle)
        positions[:, 1] += self.radius * np.sin(angle)
        velocities[:, 0] = -self.radius * omega * np.sin(angle)
        velocities[:, 1] = self.radius * omega * np.cos(angle)
        return positions, velocities


@dataclass(frozen=True, eq=False)
class Cosine(Trajectory):
    """The planar 3-link arm's target (paper 002 appendix B), a 2-D task embedded in
    3-D with z = 0:

        x = x_0,   y = A cos(2 pi t / T),   z = 0

    with x_0 = 0.75 m, A = 0.5 m and T = 35 s (one cycle), and the orientation theta_0 = 0, i.e.
    the identity rotation (the arm moves in the x-y plane, theta about z).

    Args:
        x: x_0 [m].
        amplitude: A [m] (>= 0).
        period: T [s] (> 0).
        rotation: constant target orientation, default the identity (theta_0 = 0); None keeps
            the start's.
        ramp: duration [s] of an extra smooth start (module docstring); the cosine already
            starts at rest, so the default is 0.
    """

    x: float = 0.75
    amplitude: float = 0.5
    period: float = 35.0
    rotation: Optional[np.ndarray] = field(default_factory=lambda: np.eye(3))
    ramp: float = 0.0

    def _check(self, owner: str) -> None:
        self._set("x", finite(owner, "x", self.x))
        self._set("amplitude", non_negative(owner, "amplitude", self.amplitude))
        self._set("period", positive(owner, "period", self.period))

    def _path(self, tau):
        omega = 2 * np.pi / self.period
        positions = np.zeros((tau.size, 3))
        velocities = np.zeros((tau.size, 3))
        positions[:, 0] = self.x
        positions[:, 1] = self.amplitude * np.cos(omega * tau)
        velocities[:, 1] = -self.amplitude * omega * np.sin(omega * tau)
        return positions, velocities
