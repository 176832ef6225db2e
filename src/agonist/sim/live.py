"""A simulation that runs until it is stopped: the compiled loop (agonist._sim) in a thread of its
own, paced to the wall clock, a chunk of ticks at a time, for a live view (``agonist studio``).

The loop never waits for its readers. After each chunk it publishes a :class:`Snapshot` (the
chunk's last state and its largest torque rate), which a reader takes without a lock; anything
that changes the run (a push, new targets, a retune, a copy of the recording) is handed to
:meth:`LiveLoop.submit` and runs in the loop's thread between two chunks. The recording is a
ring of the last ``history`` seconds (:meth:`LiveLoop.trace` returns it in time order).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Callable, Optional

import mujoco
import numpy as np

from agonist.errors import ConfigError
from agonist.sim.loop import (
    _PACKED_TELEMETRY,
    compiled_environments,
    compiled_loop,
    draw_sensors,
    physics_steps_per_tick,
    trace_columns,
)
from agonist.sim.sensors import SensorModel
from agonist.sim.targets import TargetSchedule
from agonist.sim.trace import Trace
from agonist.sim.world import World, named_id
from agonist.telemetry import split_telemetry
from agonist.validation import positive, vector

#: Snapshots kept for readers (about 2.5 s of 10 ms chunks).
SNAPSHOTS = 256


@dataclass(frozen=True)
class Snapshot:
    """The run after a chunk of ticks."""

    tick: int  #: ticks completed
    time: float  #: simulated time [s] of the chunk's last tick
    q: np.ndarray  #: true joint positions [rad] at that tick
    torque: np.ndarray  #: the command [N m] of that tick
    max_torque_rate: float  #: the largest |d tau / dt| of any joint over the chunk [N m/s]
    push_force: np.ndarray  #: the largest push over the chunk [N] (world frame)
    energy_kinetic: float  #: [J]
    energy_potential: float  #: [J]
    energy_controller: float  #: the controller's storage [J]
    work_external: float  #: the work of pushes and contacts since the start [J]
    work_reference: float  #: the work the moving targets did on the tasks' storage since the start [J]
    #: kinetic + storage (+ gravity's potential on an arm without its own compensation) less both
    #: works, less the same at the start: the energy the loop injected [J] (docs/theory.md, "Energy")
    energy_balance: float
    telemetry: dict  #: the controller's telemetry blocks of that tick (agonist.telemetry.split_telemetry)
    lateness: float  #: how far the loop was behind the wall clock after the chunk [s] (paced runs)


class LiveLoop:
    """Runs ``controller`` on ``world`` at ``rate`` [Hz] from ``initial_q`` until :meth:`stop`.

    Args:
        world: the simulated world (its environments must be compiled ones).
        controller: an agonist controller whose tasks are all C++ (``compiled_tick()``).
        rate: control rate [Hz].
        initial_q, initial_dq: the start state [rad, rad/s].
        sensors: noise, delay and drops (default ideal); its ``frozen_from`` and ``drop_rate``
            may be changed while the loop runs, through :meth:`submit`.
        targets: periodic or one-row TargetSchedules from the start (see :meth:`follow`).
        history: seconds of the run the recording keeps [s].
        chunk: ticks per chunk: the loop's reaction time to a submitted change is one chunk.
        paced: run at the wall clock's speed (False: as fast as it can, e.g. for tests).
    """

    def __init__(self, world: World, controller, rate: float, initial_q, initial_dq=None, *,
                 sensors: Optional[SensorModel] = None, targets=(), history: float = 30.0, chunk: int = 10,
                 paced: bool = True):
        rate = positive("LiveLoop", "rate", rate, "Hz")
        history = positive("LiveLoop", "history", history, "s")
        if int(chunk) != chunk or chunk < 1:
            raise ConfigError(f"LiveLoop: chunk must be a whole number of ticks >= 1, got {chunk!r}")
        tick = getattr(controller, "compiled_tick", lambda: None)()
        if tick is None:
            raise ConfigError("LiveLoop: the controller must run compiled (every task a C++ one)")
        environments = compiled_environments(world)
        if environments is None:
            raise ConfigError("LiveLoop: every environment of the world must be a compiled one")
        self.world, self.controller, self.rate, self.chunk, self.paced = world, controller, rate, int(chunk), paced
        self.sensors = sensors if sensors is not None else SensorModel()
        self.sensors.reset()
        self.layout = [tuple(slot) for slot in tick.telemetry_layout]
        steps = physics_steps_per_tick(rate, world.timestep)
        world.reset(initial_q, initial_dq)
        world.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        self._loop = compiled_loop(world, tick, rate, steps, max(2, int(round(history * rate))), 1, environments)
        self._loop.continuous()
        self._bind(targets)
        self._commands: deque = deque()
        self.snapshots: deque = deque(maxlen=SNAPSHOTS)
        #: Seconds of compute per chunk (the loop's own work, without the pacing's sleep).
        self.chunk_seconds: deque = deque(maxlen=4096)
        self._last_torque: Optional[np.ndarray] = None
        self._power_slots = [offset for name, offset, _size, _boolean, _scalar in self.layout
                             if name.endswith(".reference_power")]
        self._reference_work = 0.0
        self._initial_balance: Optional[float] = None
        self._stopping = threading.Event()
        self._thread: Optional[threading.Thread] = None
        #: The exception that ended the loop, if one did.
        self.error: Optional[BaseException] = None

    @property
    def ticks(self) -> int:
        """Ticks completed so far."""
        return int(self._loop.completed)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def latest(self) -> Optional[Snapshot]:
        """The last published snapshot (None before the first chunk)."""
        return self.snapshots[-1] if self.snapshots else None

    def start(self) -> LiveLoop:
        if self._thread is not None:
            raise ConfigError("LiveLoop: already started")
        self._thread = threading.Thread(target=self._run, name="agonist-live-loop", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Stops the loop after its current chunk and waits for it [s]."""
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def __enter__(self) -> LiveLoop:
        return self.start()

    def __exit__(self, *_exc) -> None:
        self.stop()

    def submit(self, call: Callable[[], object]) -> Future:
        """Runs ``call()`` in the loop's thread before its next chunk; the Future holds its result
        (or its exception). A stopped loop runs it at once, in the caller's thread."""
        future: Future = Future()
        if not self.running:
            _settle(future, call)
        else:
            self._commands.append((future, call))
        return future

    def push(self, body: str, force, duration: float) -> Future:
        """A constant world-frame force [N] on ``body``'s centre of mass for ``duration`` [s], from
        the next chunk on."""
        force = np.array(vector("LiveLoop.push", "force", force, 3, "N"), dtype=float)
        duration = positive("LiveLoop.push", "duration", duration, "s")
        body_id = named_id(self.world.model, mujoco.mjtObj.mjOBJ_BODY, body, "body")
        return self.submit(lambda: self._loop.add_push(body_id, self.world.data.time, duration, force, np.zeros(3)))

    def follow(self, targets) -> Future:
        """Replaces the target schedules from the next chunk on: periodic ones start at their first
        row there; no schedules leave every task at the target it was last given. The Future
        holds the tick they start at."""
        targets = list(targets)
        for schedule in targets:
            if not isinstance(schedule, TargetSchedule):
                raise ConfigError(f"LiveLoop.follow: targets must be TargetSchedule objects, got "
                                  f"{type(schedule).__name__}")

        def replace() -> int:
            self._loop.clear_targets()
            self._bind(targets)
            return int(self._loop.completed)

        return self.submit(replace)

    def trace(self) -> Future:
        """A Future of the recording (the last ``history`` seconds) as a Trace in time order,
        copied between two chunks."""
        return self.submit(self._copy_trace)

    def _bind(self, targets) -> None:
        start = int(self._loop.completed)
        for schedule in targets:
            if schedule.rows() < np.iinfo(np.int64).max:
                raise ConfigError("LiveLoop: a target schedule must be periodic or of one row (the run has no end)")
            schedule.bind(self._loop, first_tick=start)

    def _copy_trace(self) -> Trace:
        recorded = self._loop.columns()
        order = np.argsort(recorded["time"][:, 0], kind="stable")  # the ring's rows in time order (copies)
        columns = trace_columns({name: values[order] for name, values in recorded.items()}, self.layout)
        meta = {"rate_hz": self.rate, "duration_s": len(order) / self.rate, "physics_timestep_s": self.world.timestep,
                "robot_gravity_compensation": self.world.robot_gravity_compensation, "ticks": len(order),
                "ticks_completed": len(order), "first_tick": int(self.ticks - len(order)), "interrupted": False,
                "record_every": 1, "loop": "live"}
        return Trace(columns, meta)

    def _run(self) -> None:
        loop, sensors, sizes = self._loop, self.sensors, (self.world.model.nq, self.world.model.nv,
                                                         self.world.has_force_sensor)
        wall = time.perf_counter()
        try:
            while not self._stopping.is_set():
                while self._commands:
                    _settle(*self._commands.popleft())
                start = int(loop.completed)
                began = time.perf_counter()
                draw_sensors(loop, sensors, start, self.chunk, sizes)
                done = int(loop.run(self.chunk))
                self.controller.raise_configuration_fault()
                wall += (done - start) / self.rate
                lateness = time.perf_counter() - wall
                self.snapshots.append(self._snapshot(start, done, lateness))
                self.chunk_seconds.append(time.perf_counter() - began)
                if self.paced:
                    if lateness < 0:
                        self._stopping.wait(-lateness)
                    elif lateness > 0.25:  # far behind (a save, a retune): go on from now, do not race
                        wall = time.perf_counter()
                else:
                    wall = time.perf_counter()
        except BaseException as error:  # the loop's thread ends; the owner reads the reason
            self.error = error
        finally:
            for future, _call in self._commands:
                future.cancel()

    def _snapshot(self, start: int, done: int, lateness: float) -> Snapshot:
        columns = self._loop.columns()
        rows = len(columns["time"])
        index = np.arange(start, done) % rows
        torque = columns["torque_command"][index]
        previous = torque[:1] if self._last_torque is None else self._last_torque[None, :]
        rates = np.abs(np.diff(np.vstack([previous, torque]), axis=0)) * self.rate
        self._last_torque = torque[-1].copy()
        last = index[-1]
        push = columns["push_force"][index]
        power = columns[_PACKED_TELEMETRY][index][:, self._power_slots].sum(axis=1)
        work_reference = self._reference_work + float(power[:-1].sum()) / self.rate  # up to the last tick
        self._reference_work += float(power.sum()) / self.rate
        kinetic, potential = float(columns["energy_kinetic"][last, 0]), float(columns["energy_potential"][last, 0])
        stored, external = float(columns["energy_controller"][last, 0]), float(columns["work_external"][last, 0])
        balance = (kinetic + stored + (0.0 if self.world.robot_gravity_compensation else potential)
                   - external - work_reference)
        if self._initial_balance is None:
            self._initial_balance = balance
        return Snapshot(tick=done, time=float(columns["time"][last, 0]), q=columns["q"][last].copy(),
                        torque=self._last_torque, max_torque_rate=float(rates.max()) if rates.size else 0.0,
                        push_force=push[int(np.argmax(np.linalg.norm(push, axis=1)))].copy(),
                        energy_kinetic=kinetic, energy_potential=potential, energy_controller=stored,
                        work_external=external, work_reference=work_reference,
                        energy_balance=balance - self._initial_balance,
                        telemetry=split_telemetry(columns[_PACKED_TELEMETRY][last], self.layout), lateness=lateness)


def _settle(future: Future, call: Callable[[], object]) -> None:
    if not future.set_running_or_notify_cancel():
        return
    try:
        future.set_result(call())
    except Exception as error:  # handed to whoever waits on the future
        future.set_exception(error)
