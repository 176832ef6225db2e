"""The fixed-rate control loop: a controller at its own rate over a finer physics step, with a
zero-order hold of its torque, sensors in between, pushes and environment forces, and a trace.

Per control tick k (time t_k = k / rate): the sensors read the true state, ``before_tick`` may
move the references, the controller returns a torque from the readings only, and the torque is
held over ``period / timestep`` physics steps. The trace keeps, per tick: time; true and
measured q, dq; the commanded torque (what leaves the controller), the actuators' torque
(the command as saturated) and the joint torque of the actuators (with the arm's own gravity
compensation where the world has it); the world's force reading; obstacle contact force
and point; the push force; the energy monitor (kinetic, gravity potential, the controller's
storage, the work done on the robot by external and constraint forces up to t_k); and the controller's
telemetry (each task's target, pose, error, FIC phase and storage), when it has one. From the
tick an output stage releases the arm (``SafePhase.released``: it left torque mode) the joints
stay where they were, as a real arm's brakes hold them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Callable, Optional

import mujoco
import numpy as np

from agonist import _sim
from agonist._core import SafePhase
from agonist.errors import ConfigError
from agonist.sim.perturbations import Push, PushSchedule
from agonist.sim.sensors import SensorModel
from agonist.sim.targets import TargetSchedule
from agonist.sim.trace import Trace
from agonist.sim.world import World
from agonist.telemetry import split_telemetry
from agonist.validation import non_negative, positive, whole


def physics_steps_per_tick(rate: float, timestep: float) -> int:
    """The whole number of physics steps [s] in a control period 1/rate [Hz]."""
    rate = positive("simulate", "rate", rate, "Hz")
    steps = 1.0 / (rate * timestep)
    if steps < 1.0 - 1e-9:
        raise ConfigError(f"simulate: the control rate {rate:g} Hz is above the physics rate "
                          f"{1.0 / timestep:g} Hz (timestep {timestep * 1e3:g} ms)")
    if abs(steps - round(steps)) > 1e-6 * steps:
        raise ConfigError(f"simulate: the control period {1e3 / rate:g} ms is not a whole number of physics "
                          f"steps of {timestep * 1e3:g} ms; set the world's timestep to period / n")
    return int(round(steps))


def tick_times(duration: float, rate: float) -> np.ndarray:
    """The times [s] of the control ticks that simulate() runs for ``duration`` [s] at ``rate``
    [Hz]: k / rate for k = 0 .. round(duration * rate) - 1 (a plan's rows, one per tick)."""
    return np.arange(int(round(duration * rate))) / rate


class _Recorder:
    """Preallocated columns, filled one tick at a time."""

    def __init__(self, ticks: int):
        self.ticks = ticks
        self.columns: dict = {}

    def put(self, k: int, name: str, value) -> None:
        column = self.columns.get(name)
        if column is None:
            value = np.asarray(value)
            dtype = bool if value.dtype == bool else float
            column = self.columns[name] = np.full((self.ticks, *value.shape), np.nan if dtype is float else False,
                                                  dtype=dtype)
        column[k] = value

    def trace(self, completed: int, meta: dict, telemetry_layout: Optional[list] = None) -> Trace:
        columns = {name: values[:completed] for name, values in self.columns.items()}
        packed = columns.pop(_PACKED_TELEMETRY, None)
        if packed is not None and telemetry_layout is not None:
            columns.update(split_telemetry(packed, telemetry_layout))
        return Trace(columns, meta)


#: The column that holds a controller's whole telemetry vector per tick until the trace is built.
_PACKED_TELEMETRY = "_telemetry"

#: The columns that hold one number per tick.
_SCALAR_COLUMNS = ("time", "force_reading", "force_measured", "energy_controller", "work_external", "energy_kinetic",
                   "energy_potential", "contact_force")

#: Ticks per call of the compiled loop: between calls the progress callback runs and Ctrl-C lands.
_COMPILED_CHUNK = 500
#: Ticks between two calls of the progress callback in the Python loop.
_PROGRESS_EVERY = 100


def simulate(world: World, controller, rate: float, duration: float, initial_q, initial_dq=None, *,
             sensors: Optional[SensorModel] = None, pushes: Sequence[Push] = (),
             targets: Sequence[TargetSchedule] = (), events: Sequence[tuple] = (),
             before_tick: Optional[Callable[[int, float], None]] = None, record_every: int = 1,
             progress: Optional[Callable[[int, int], None]] = None) -> Trace:
    """Runs ``controller`` on ``world`` for ``duration`` [s] at ``rate`` [Hz].

    Args:
        world: the simulated world (its timestep must divide the control period).
        controller: any object with ``torque(q, dq)`` (and ``torque(q, dq, force=...)`` when
            the world has a force sensor); its ``stored_energy`` [J] is recorded when it has one,
            and its telemetry: ``telemetry_vector`` with ``telemetry_layout`` (an agonist
            controller: one array write per tick) or else ``telemetry()`` -> dict of arrays.
        rate: control rate [Hz]; the controller is called exactly round(duration * rate) times.
        initial_q, initial_dq: the start state [rad, rad/s].
        sensors: noise, delay and drops (default ideal).
        pushes: external wrenches on named bodies.
        targets: the tasks' targets along the run (each row is set before its tick).
        events: (time [s], callable) pairs: each callable is called with no argument once,
            before the tick at round(time * rate) (e.g. to retune a law online at t = 2 s).
        before_tick: called as before_tick(k, t) before each controller call, after the
            targets (e.g. to move the tasks' targets by a rule).
        record_every: record every this many ticks (from tick 0): long runs keep their trace
            small (the ``time`` column says which ticks).
        progress: called as progress(ticks done, ticks) as the run advances (every 100 ticks
            in the Python loop, after each chunk of the compiled one) and when it ends, e.g. to
            move a progress bar; a KeyboardInterrupt it raises interrupts the run.

    An agonist controller whose tasks are all C++ runs in the compiled loop (agonist._sim: the
    same steps in C++, no Python per tick but at the events) unless a before_tick callable or an
    environment written in Python needs Python each tick; both loops give the same trace (move
    targets by ``targets`` rather than ``before_tick`` to keep a run compiled).

    Returns the trace. An interrupted run (Ctrl-C) returns what it finished, with
    ``trace.meta["interrupted"] = True``.
    """
    duration = positive("simulate", "duration", duration, "s")
    steps = physics_steps_per_tick(rate, world.timestep)
    ticks = int(round(duration * rate))
    if ticks < 1:
        raise ConfigError(f"simulate: duration {duration} s is shorter than one control period at {rate:g} Hz")
    record_every = whole("simulate", "record_every", record_every, 1, "ticks")
    if progress is not None and not callable(progress):
        raise ConfigError(f"simulate: progress must be None or a callable progress(done, total), "
                          f"got {progress!r}")
    targets = list(targets)
    for schedule in targets:
        if not isinstance(schedule, TargetSchedule):
            raise ConfigError(f"simulate: targets must be TargetSchedule objects, got {type(schedule).__name__}")
        if schedule.rows() < ticks:
            raise ConfigError(f"simulate: a TargetSchedule of {schedule.rows()} rows covers fewer than the "
                              f"{ticks} ticks of the run")
    due = _due_events(events, rate, ticks)
    sensors = sensors if sensors is not None else SensorModel()
    sensors.reset()
    push_schedule = PushSchedule(world.model, pushes)
    world.reset(initial_q, initial_dq)
    world.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    tick = None
    environments = compiled_environments(world)
    if before_tick is None and environments is not None:
        tick = getattr(controller, "compiled_tick", lambda: None)()
    if tick is not None:
        run: _CompiledRun | _PythonRun = _CompiledRun(world, controller, tick, rate, steps, ticks, record_every,
                                                      sensors, push_schedule, due, targets, environments or [])
    else:
        calls = targets + ([before_tick] if before_tick is not None else [])
        run = _PythonRun(world, controller, rate, steps, ticks, record_every, sensors, push_schedule, due, calls)
    try:
        run.run(progress)
    except KeyboardInterrupt:
        pass
    meta = {"rate_hz": rate, "duration_s": duration, "physics_timestep_s": world.timestep,
            "robot_gravity_compensation": world.robot_gravity_compensation,
            "physics_steps_per_tick": steps, "ticks": ticks, "ticks_completed": run.completed,
            "interrupted": run.completed < ticks, "record_every": record_every, "loop": run.name}
    return run.trace(meta)


def _due_events(events: Sequence[tuple], rate: float, ticks: int) -> dict:
    """{tick: [callables]} of (time [s], callable) pairs, checked."""
    due: dict = {}
    for entry in events:
        if len(entry) != 2 or not callable(entry[1]):
            raise ConfigError(f"simulate: each event must be (time [s], callable), got {entry!r}")
        time, call = entry
        time = non_negative("simulate", "an event's time", time, "s")
        due.setdefault(int(round(time * rate)), []).append(call)
    return {tick: calls for tick, calls in due.items() if tick < ticks}


def compiled_environments(world: World) -> Optional[list]:
    """(compiled environment, whether it is the force sensor) of each of the world's
    environments; None when one is written in Python (the compiled loop cannot run it)."""
    environments = [(environment.compiled, environment.has_reading) for environment in world.environments
                    if environment.compiled is not None]
    return environments if len(environments) == len(world.environments) else None


def compiled_loop(world: World, tick, rate: float, steps: int, rows: int, record_every: int,
                  environments: list) -> _sim.Loop:
    """An agonist._sim.Loop over the world's mjModel and mjData (the caller keeps the world
    alive) with ``rows`` recorded rows, the world's compiled environments and obstacle geoms."""
    loop = _sim.Loop(world.model._address, world.data._address, tick, rate, steps, rows, record_every)
    for environment, reads_force in environments:
        loop.add_environment(environment, reads_force)
    loop.set_obstacle_geoms(world.obstacle_geoms)
    return loop


def draw_sensors(loop: _sim.Loop, sensors: SensorModel, start: int, count: int, sizes: tuple) -> None:
    """Hands the compiled loop the sensors' draws of ticks [start, start + count); ``sizes`` is
    (nq, nv, whether the world has a force sensor)."""
    drawn = sensors.schedule(start, count, *sizes)
    loop.set_sensors(drawn.start, drawn.delay, drawn.position_noise, drawn.velocity_noise, drawn.force_noise,
                     drawn.held.astype(int).tolist())


def trace_columns(columns: dict, layout: list) -> dict:
    """The compiled loop's columns (rows x width each) as a trace's: the scalar ones one number
    per row, the packed telemetry split into its named blocks."""
    columns = {name: values[:, 0] if name in _SCALAR_COLUMNS else values for name, values in columns.items()}
    columns.update(split_telemetry(columns.pop(_PACKED_TELEMETRY), layout))
    return columns


class _CompiledRun:
    """The loop in C++ (agonist._sim.Loop): the same steps as _PythonRun, with no Python per tick."""

    name = "compiled"

    def __init__(self, world: World, controller, tick, rate: float, steps: int, ticks: int, record_every: int,
                 sensors: SensorModel, pushes: PushSchedule, events: dict, targets: list, environments: list):
        self.controller, self.completed, self.ticks, self.events = controller, 0, ticks, events
        self.layout = [tuple(slot) for slot in tick.telemetry_layout]
        self.loop = compiled_loop(world, tick, rate, steps, ticks, record_every, environments)
        self.world = world  # the loop steps its mjModel and mjData: keep them alive
        for schedule in targets:
            schedule.bind(self.loop)
        self.sensors = None if sensors.ideal else sensors
        self.sizes = (world.model.nq, world.model.nv, world.has_force_sensor)
        pushes.bind(self.loop)

    def run(self, progress: Optional[Callable[[int, int], None]]) -> None:
        pending = sorted(self.events)
        while self.completed < self.ticks:
            for call in self.events.get(self.completed, ()):
                call()
            pending = [tick for tick in pending if tick > self.completed]
            count = min(_COMPILED_CHUNK, (pending[0] if pending else self.ticks) - self.completed)
            if self.sensors is not None:  # the next chunk's draws: memory stays one chunk's
                draw_sensors(self.loop, self.sensors, self.completed, count, self.sizes)
            self.completed = self.loop.run(count)
            self.controller.raise_configuration_fault()
            if progress is not None:
                progress(self.completed, self.ticks)

    def trace(self, meta: dict) -> Trace:
        return Trace(trace_columns(self.loop.columns(), self.layout), meta)


class _PythonRun:
    """The loop in Python: any controller, environments written in Python, before_tick callables."""

    name = "python"

    def __init__(self, world: World, controller, rate: float, steps: int, ticks: int, record_every: int,
                 sensors: SensorModel, pushes: PushSchedule, events: dict, calls: list):
        self.world, self.controller, self.rate, self.steps, self.ticks = world, controller, rate, steps, ticks
        self.events = events
        self.record_every, self.sensors, self.pushes, self.calls = record_every, sensors, pushes, calls
        self.layout = getattr(controller, "telemetry_layout", None)
        self.recorder = _Recorder(-(-ticks // record_every))
        self.completed = 0

    def run(self, progress: Optional[Callable[[int, int], None]]) -> None:
        world, controller, rate, steps = self.world, self.controller, self.rate, self.steps
        model, data = world.model, world.data
        sensors, pushes, calls, layout = self.sensors, self.pushes, self.calls, self.layout
        fresh_kinematics = bool(world.environments)  # environment forces need this step's kinematics
        applies_forces = bool(world.environments) or bool(pushes.pushes)
        with_force = world.has_force_sensor
        telemetry = None if layout is not None else getattr(controller, "telemetry", None)
        numbers_readings = getattr(controller, "output_stage", None) is not None  # its watchdog reads the sequence
        brakes = numbers_readings and hasattr(controller, "safe_phase")
        locked_q = None  # the brakes: the joints where the output stage released the arm
        put = self.recorder.put
        external_work = 0.0
        for k in range(self.ticks):
            time = k / rate
            for event in self.events.get(k, ()):
                event()
            if fresh_kinematics:
                mujoco.mj_step1(model, data)
            force = world.force_reading() if with_force else None
            readings = sensors.read(data.qpos, data.qvel, force)
            for call in calls:
                call(k, time)
            extra: dict = {"sequence": readings.sequence} if numbers_readings else {}
            if with_force:
                extra["force"] = readings.force
            torque = controller.torque(readings.q, readings.dq, **extra)
            data.ctrl[:] = torque
            if brakes and locked_q is None and controller.safe_phase == SafePhase.released:
                locked_q = data.qpos.copy()
            row = k // self.record_every if k % self.record_every == 0 else None
            if row is not None:
                put(row, "time", time)
                put(row, "q", data.qpos)
                put(row, "dq", data.qvel)
                put(row, "q_measured", readings.q)
                put(row, "dq_measured", readings.dq)
                put(row, "torque_command", torque)
                if with_force:
                    put(row, "force_reading", force)
                    put(row, "force_measured", readings.force)
                if layout is not None:
                    put(row, _PACKED_TELEMETRY, controller.telemetry_vector)
                elif telemetry is not None:
                    for name, value in telemetry().items():
                        put(row, name, value)
                if hasattr(controller, "stored_energy"):
                    put(row, "energy_controller", controller.stored_energy)
                put(row, "work_external", external_work)
            push_force = np.zeros(3)
            for step in range(steps):
                if fresh_kinematics and step > 0:
                    mujoco.mj_step1(model, data)
                if applies_forces:
                    data.qfrc_applied[:] = 0.0
                    push_force = pushes.apply(model, data, data.time)
                    world.apply_environments()
                velocity_before = data.qvel.copy()
                if fresh_kinematics:
                    mujoco.mj_step2(model, data)
                else:
                    mujoco.mj_step(model, data)
                # trapezoidal work of the applied and constraint forces over the step
                if applies_forces or data.nefc:
                    velocity_before += data.qvel
                    power = data.qfrc_constraint @ velocity_before if data.nefc else 0.0
                    if applies_forces:
                        power += data.qfrc_applied @ velocity_before
                    external_work += 0.5 * model.opt.timestep * float(power)
                if locked_q is not None:  # the interface's brakes hold the joints
                    data.qpos[:] = locked_q
                    data.qvel[:] = 0.0
                if step == 0 and row is not None:  # the forward pass of this step saw the state at t_k
                    put(row, "energy_kinetic", data.energy[1])
                    put(row, "energy_potential", data.energy[0])
                    put(row, "torque_applied", data.actuator_force)
                    put(row, "torque_joint", data.qfrc_actuator)
                    contact_force, contact_point = world.obstacle_contact()
                    put(row, "contact_force", contact_force)
                    put(row, "contact_point", contact_point)
                    put(row, "push_force", push_force)
            self.completed = k + 1
            if progress is not None and (k % _PROGRESS_EVERY == 0 or self.completed == self.ticks):
                progress(self.completed, self.ticks)

    def trace(self, meta: dict) -> Trace:
        return self.recorder.trace(-(-self.completed // self.record_every), meta, self.layout)
