"""External wrenches on named bodies: on a schedule, or drawn by a seeded random process (the
"human pushes" of paper 000, Fig. 9)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from agonist.errors import ConfigError
from agonist.sim.world import named_id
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
