"""External wrenches on named bodies: on a schedule, or drawn by a seeded random process (the
"human pushes" of paper 000, Fig. 9)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from agonist.errors import ConfigError
from agonist.sim.world import Environment, named_id
from agonist.validation import non_negative, positive, vector


@dataclass(frozen=True)
class Push:
    """A constant world-frame wrench at a body's centre of mass during [start, start + duration).

    Args:
        body: the body's name.  start, duration: [s], duration > 0.
        force: [N] (3,).  torque: [N m] (3,), default zero.
    """

    body: str
    start: float
    duration: float
    force: Sequence[float]
    torque: Sequence[float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        owner = f"Push on '{self.body}'"
        non_negative(owner, "start", self.start, "s")
        positive(owner, "duration", self.duration, "s")
        vector(owner, "force", self.force, 3, "N")
        vector(owner, "torque", self.torque, 3, "N m")

    def active(self, time: float) -> bool:
        return self.start <= time < self.start + self.duration


def random_pushes(body: str, duration: float, seed: int, mean_interval: float = 2.0,
                  magnitude: tuple = (20.0, 60.0), push_duration: tuple = (0.1, 0.4),
                  start: float = 0.5, horizontal: bool = True, direction=None) -> list[Push]:
    """Pushes at Poisson times (mean interval [s]) over [start, duration) on ``body``, each with a
    uniform magnitude [N] in ``magnitude``, a uniform length [s] in ``push_duration`` and a
    uniformly random direction (in the horizontal plane when ``horizontal``), or every one along
    ``direction`` (a world-frame vector, normalised; ``horizontal`` is then unused). Deterministic
    for a given seed."""
    positive("random_pushes", "mean_interval", mean_interval, "s")
    if not (0 <= magnitude[0] <= magnitude[1]):
        raise ConfigError(f"random_pushes: magnitude must be (low, high) with 0 <= low <= high, got {magnitude}")
    if not (0 < push_duration[0] <= push_duration[1]):
        raise ConfigError(f"random_pushes: push_duration must be (low, high) with 0 < low <= high, got {push_duration}")
    fixed = None
    if direction is not None:
        fixed = np.array(vector("random_pushes", "direction", direction, 3))
        if not np.linalg.norm(fixed) > 0:
            raise ConfigError(f"random_pushes: direction must not be zero, got {fixed.tolist()}")
        fixed /= np.linalg.norm(fixed)
    rng = np.random.default_rng(seed)
    pushes: list[Push] = []
    time = start
    while True:
        time += rng.exponential(mean_interval)
        if time >= duration:
            return pushes
        drawn = rng.normal(size=3)
        if horizontal:
            drawn[2] = 0.0
        force = rng.uniform(*magnitude) * (drawn / np.linalg.norm(drawn) if fixed is None else fixed)
        pushes.append(Push(body, float(time), float(rng.uniform(*push_duration)), tuple(force)))


class PushSchedule:
    """Pushes bound to a compiled model: adds the active ones to qfrc_applied each physics step."""

    def __init__(self, model: mujoco.MjModel, pushes: Sequence[Push]):
        self.pushes = list(pushes)
        self._bodies = [named_id(model, mujoco.mjtObj.mjOBJ_BODY, push.body, "body") for push in self.pushes]
        self._wrenches = [(np.asarray(p.force, float), np.asarray(p.torque, float)) for p in self.pushes]

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, time: float) -> np.ndarray:
        """Adds the wrenches active at ``time``; returns the total force [N] (for the trace)."""
        total = np.zeros(3)
        if not self.pushes:
            return total
        for push, body, (force, torque) in zip(self.pushes, self._bodies, self._wrenches):
            if push.active(time):
                mujoco.mj_applyFT(model, data, force, torque, data.xipos[body], body, data.qfrc_applied)
                total += force
        return total

    def bind(self, loop) -> None:
        """Hands the pushes to a compiled loop (agonist._sim.Loop), which applies them as apply() does."""
        for push, body, (force, torque) in zip(self.pushes, self._bodies, self._wrenches):
            loop.add_push(body, push.start, push.duration, force, torque)


@dataclass
class Hand(Environment):
    """A simulated hand guiding the arm: a spring-damper between a hand point that moves through
    ``waypoints`` and a point fixed on the site or body ``frame`` (a site first, as
    ``World.frame_poses`` reads it), from ``times[0]`` until ``release`` (then it lets go).
    Between waypoints the hand moves on a minimum-jerk profile (at rest at each waypoint).
    The force on the body's point is F = K (h - p) + D (dh/dt - dp/dt) [N]; ``force(model, data)``
    gives it (zero outside the grip).

    Args:
        frame: the site or body gripped.  offset: the grip point in its frame [m].
        waypoints: K x 3 [m], where the hand is at ``times`` (K,) [s], increasing.
        release: [s] >= times[-1], when the hand lets go.
        stiffness: K [N/m] > 0.  damping: D [N s/m] >= 0.
    """

    frame: str
    waypoints: ArrayLike
    times: ArrayLike
    release: float
    stiffness: float = 400.0
    damping: float = 30.0
    offset: ArrayLike = (0.0, 0.0, 0.0)

    def __post_init__(self):
        owner = f"Hand on '{self.frame}'"
        points = np.asarray(self.waypoints, dtype=float)
        times = np.asarray(self.times, dtype=float).reshape(-1)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) != len(times) or len(times) < 1:
            raise ConfigError(f"{owner}: waypoints must be K x 3 [m] with one time each, got {points.shape} "
                              f"and {times.shape[0]} times")
        if not (np.isfinite(points).all() and np.isfinite(times).all() and np.all(np.diff(times) > 0)):
            raise ConfigError(f"{owner}: waypoints and times must be finite and times increasing, got {times}")
        self.waypoints, self.times = points, times
        self._points, self._times = points, times
        if not self.release >= times[-1]:
            raise ConfigError(f"{owner}: release must be >= the last waypoint's time {times[-1]} s, got {self.release}")
        self.stiffness = positive(owner, "stiffness (K)", self.stiffness, "N/m")
        self.damping = non_negative(owner, "damping (D)", self.damping, "N s/m")
        self.offset = np.array(vector(owner, "offset", self.offset, 3, "m"))

    def bind(self, model):
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, self.frame)
        if site >= 0:
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, model.site_quat[site])
            self._body = int(model.site_bodyid[site])
            self._lever = model.site_pos[site] + rotation.reshape(3, 3) @ np.asarray(self.offset, dtype=float)
        else:
            self._body = named_id(model, mujoco.mjtObj.mjOBJ_BODY, self.frame, "site or body")
            self._lever = np.array(self.offset)
        self._jacobian = np.zeros((3, model.nv))

    def hand(self, time: float) -> tuple:
        """The hand's position [m] and velocity [m/s] at ``time`` [s]."""
        points, times = self._points, self._times
        if time <= times[0] or len(times) == 1:
            return points[0].copy(), np.zeros(3)
        if time >= times[-1]:
            return points[-1].copy(), np.zeros(3)
        i = int(np.searchsorted(times, time)) - 1
        span = times[i + 1] - times[i]
        s = (time - times[i]) / span
        shape, rate = 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / span
        step = points[i + 1] - points[i]
        return points[i] + shape * step, rate * step

    def _grip(self, model, data) -> tuple:
        rotation = data.xmat[self._body].reshape(3, 3)
        point = data.xpos[self._body] + rotation @ self._lever
        mujoco.mj_jac(model, data, self._jacobian, None, point, self._body)
        return point, self._jacobian @ data.qvel

    def force(self, model, data) -> np.ndarray:
        """F [N] the hand applies to the grip point now (zero before times[0] and after release)."""
        if not self._times[0] <= data.time < self.release:
            return np.zeros(3)
        point, velocity = self._grip(model, data)
        target, target_velocity = self.hand(data.time)
        return self.stiffness * (target - point) + self.damping * (target_velocity - velocity)

    def apply(self, model, data):
        force = self.force(model, data)
        if force.any():
            point, _ = self._grip(model, data)
            mujoco.mj_applyFT(model, data, force, np.zeros(3), point, self._body, data.qfrc_applied)
