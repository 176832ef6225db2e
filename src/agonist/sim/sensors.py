"""What the controller gets instead of the simulator's state: joint positions, velocities and a
force reading, with Gaussian noise, a fixed delay and dropped samples, as configured."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from agonist.errors import ConfigError
from agonist.validation import non_negative, whole


@dataclass
class Readings:
    """One sample of the sensors, as the controller sees it."""

    q: np.ndarray  #: joint positions [rad]
    dq: np.ndarray  #: joint velocities [rad/s]
    force: Optional[float] = None  #: the world's force sensor [N or N m], if it has one
    #: counts the fresh samples delivered (a lost sample delivers the last one again, unchanged)
    sequence: int = 0


@dataclass
class SensorSchedule:
    """What a SensorModel does over ticks [start, start + N), drawn beforehand (the compiled
    loop reads it): on tick k the controller gets the state of tick max(0, k - delay) plus the
    noise of row k - start, or, where ``held``, the last delivery again."""

    start: int
    delay: int
    position_noise: np.ndarray  #: N x nq [rad], or 0 x nq when there is none
    velocity_noise: np.ndarray  #: N x nv [rad/s], or 0 x nv
    force_noise: np.ndarray  #: N [N or N m] on the force reading, or 0 when there is none
    held: np.ndarray  #: N, bool


@dataclass
class SensorModel:
    """Noise, delay and drops between the world and the controller.

    Args:
        position_noise: standard deviation of the Gaussian noise on q [rad].
        velocity_noise: the same on dq [rad/s].
        force_noise: the same on the force reading [N or N m].
        delay: whole control ticks between a measurement and its delivery (0: the current one).
        drop_rate: probability in [0, 1) that a sample is lost; the controller then gets the
            last sample it was given again.
        seed: of the noise and drop generator (runs are deterministic for a given seed).
        frozen_from: a fault: from this tick on no new sample arrives (every read delivers the
            last one again, its sequence number unchanged); None for never.
        nan_ticks: a fault: (first tick, ticks) whose samples are NaN; None for none.
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    force_noise: float = 0.0
    delay: int = 0
    drop_rate: float = 0.0
    seed: int = 0
    frozen_from: Optional[int] = None
    nan_ticks: Optional[tuple] = None
    _pipeline: deque = field(default_factory=deque, init=False, repr=False)
    _last: Optional[Readings] = field(default=None, init=False, repr=False)

    def __post_init__(self):
        for name, unit in (("position_noise", "rad"), ("velocity_noise", "rad/s"), ("force_noise", "N or N m")):
            non_negative("SensorModel", name, getattr(self, name), unit)
        whole("SensorModel", "delay", self.delay, 0, "ticks")
        if not (0.0 <= self.drop_rate < 1.0):
            raise ConfigError(f"SensorModel: drop_rate must be in [0, 1), got {self.drop_rate}")
        if self.frozen_from is not None and (int(self.frozen_from) != self.frozen_from or self.frozen_from < 1):
            raise ConfigError(f"SensorModel: frozen_from must be a tick >= 1 or None, got {self.frozen_from}")
        if self.nan_ticks is not None:
            burst = tuple(self.nan_ticks)
            if len(burst) != 2 or any(int(v) != v for v in burst) or burst[0] < 0 or burst[1] < 1:
                raise ConfigError(f"SensorModel: nan_ticks must be (first tick >= 0, ticks >= 1) or None, "
                                  f"got {self.nan_ticks}")
            self.nan_ticks = (int(burst[0]), int(burst[1]))
        self.reset()

    def reset(self) -> None:
        """Empties the delay line and restarts the generator from the seed."""
        self._rng = np.random.default_rng(self.seed)
        self._pipeline = deque()
        self._last = None
        self._sequence = 0
        self._reads = 0

    @property
    def ideal(self) -> bool:
        """No noise, no delay, no drops, no faults."""
        return not (self.position_noise or self.velocity_noise or self.force_noise or self.delay or self.drop_rate
                    or self.frozen_from is not None or self.nan_ticks is not None)

    def read(self, q: np.ndarray, dq: np.ndarray, force: Optional[float] = None) -> Readings:
        """Takes the true state of this tick and returns what the controller receives."""
        if self.ideal:
            self._sequence += 1
            return Readings(np.array(q, dtype=float), np.array(dq, dtype=float), force, self._sequence)
        self._pipeline.append(Readings(np.array(q, dtype=float), np.array(dq, dtype=float), force))
        while len(self._pipeline) > self.delay + 1:
            self._pipeline.popleft()
        sample = self._pipeline[0]
        held, q_noise, dq_noise, force_noise = self._draw(self._reads, with_force=sample.force is not None,
                                                          nq=len(sample.q), nv=len(sample.dq))
        self._reads += 1
        if held and self._last is not None:
            return self._last
        self._sequence += 1
        noisy = Readings(sample.q + q_noise if q_noise is not None else sample.q,
                         sample.dq + dq_noise if dq_noise is not None else sample.dq,
                         None if sample.force is None else float(sample.force + force_noise if force_noise is not None
                                                                 else sample.force),
                         self._sequence)
        self._last = noisy
        return noisy

    def schedule(self, start: int, count: int, nq: int, nv: int, with_force: bool = False) -> SensorSchedule:
        """The draws of the reads of ticks [start, start + count), with a force reading or
        without, in the order read() makes them: schedules of consecutive ranges after a reset()
        continue the generator's stream, so a run on them receives what read() would give."""
        position = np.zeros((count if self.position_noise or self.nan_ticks else 0, nq))
        velocity = np.zeros((count if self.velocity_noise or self.nan_ticks else 0, nv))
        force = np.zeros(count if with_force and (self.force_noise or self.nan_ticks) else 0)
        held = np.zeros(count, dtype=bool)
        for row in range(count):
            held[row], q_noise, dq_noise, f_noise = self._draw(start + row, with_force, nq=nq, nv=nv)
            if q_noise is not None:
                position[row] = q_noise
            if dq_noise is not None:
                velocity[row] = dq_noise
            if f_noise is not None:
                force[row] = f_noise
        return SensorSchedule(start, self.delay, position, velocity, force, held)

    def _draw(self, tick: int, with_force: bool, nq: int, nv: int):
        """The draws of the read of ``tick``: (held, position noise, velocity noise, force
        noise), each noise None when its deviation is zero or the sample is held; NaN in a
        burst of nan_ticks."""
        if tick > 0 and self.frozen_from is not None and tick >= self.frozen_from:
            return True, None, None, None
        if tick > 0 and self.drop_rate > 0 and self._rng.random() < self.drop_rate:
            return True, None, None, None
        noises = (self._noise(self.position_noise, nq), self._noise(self.velocity_noise, nv),
                  self._noise(self.force_noise, None) if with_force else None)
        if self.nan_ticks is not None and 0 <= tick - self.nan_ticks[0] < self.nan_ticks[1]:
            noises = (np.full(nq, np.nan), np.full(nv, np.nan), np.nan if with_force else None)
        return (False, *noises)

    def _noise(self, deviation: float, size):
        return None if deviation == 0.0 else self._rng.normal(0.0, deviation, size=size)
