"""The studio on a Franka through libfranka (``agonist studio --robot-ip IP``): the arm's state live
on the page, with the stop button.

Without ``allow_commands`` the studio commands nothing: it reads the robot's state (libfranka's
``readOnce`` outside a motion, :data:`WATCH_HZ` times a second), and its stop button calls
libfranka's ``stop()``. With ``allow_commands`` it runs figure8-franka's controller (gains designed
for the FR3, Franka's output stage) holding the pose the arm is in, through
:class:`agonist.robots.FrankaLoop` in a thread of its own; the page moves its targets and
changes its gains between two ticks, and its stop button presses the controller's (the safe
mode holds the pose, then settles). Closing the studio ends the motion the same way.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.app.studio.session import Event, checked_gains, gains_of, retune
from agonist.robots import FrankaLoop
from agonist.sim import World
from agonist.telemetry import split_telemetry

#: How often the state is read without commands [Hz].
WATCH_HZ = 50.0
#: Ticks between two snapshots while commanding (1 kHz).
SNAPSHOT_TICKS = 10
#: Ticks the commanding run keeps in memory.
KEEP_TICKS = 30_000


@dataclass(frozen=True)
class FrankaSnapshot:
    """The robot as the page shows it."""

    tick: int  #: snapshots so far
    time: float  #: the robot's time since the studio connected [s]
    q: np.ndarray  #: joint positions [rad]
    max_torque_rate: float  #: the largest |d tau / dt| sent since the last snapshot [N m/s] (0 without commands)
    external_force: np.ndarray  #: the robot's estimate of the external force (O_F_ext_hat_K[:3]) [N]
    telemetry: dict  #: the controller's telemetry (empty without commands)
    robot_mode: str  #: libfranka's robot mode
    lateness: float = 0.0


class FrankaSession:
    """A Franka at ``ip`` on the studio's page (see the module docstring); ``realtime`` as
    :class:`FrankaLoop`'s ("auto": "ignore" on a loopback address, else "enforce")."""

    plots = ("rate", "force")

    def __init__(self, ip: str, allow_commands: bool = False, realtime: str = "auto"):
        self.ip, self.allow_commands = ip, allow_commands
        config = registry.resolve("figure8-franka", {"franka.robot_ip": ip})
        self.config, self.plan = arm_on_path.plan_arm(config)
        from agonist.app.studies.figure8_franka import connected_checks, prepare

        setup = prepare(self.config, self.plan)
        self.controller, self.tasks = setup.controller, setup.tasks
        self.world = World(self.plan.arm.path)  # the arm the page draws
        if realtime == "auto":
            realtime = "ignore" if ip.startswith("127.") else "enforce"
        self.loop = FrankaLoop(setup.controller, ip, realtime, setup.collision_torque_nm, setup.collision_force_n)
        if allow_commands:  # the payload and the robot's own model, as figure8-franka checks them before it commands
            connected_checks(self.loop, self.config["end_effector"]["frame"])
        self.initial_q = np.array(self.loop.state().q)
        self._hold_where_it_is()
        self.path_targets: list = []
        self.path = "hold"
        self.events: list = []
        self.snapshots: deque = deque(maxlen=256)
        self.error: Optional[str] = None
        self._commands: deque = deque()
        self._stopping = threading.Event()
        self._started = time.monotonic()
        self._thread: Optional[threading.Thread] = None
        self._peak_rate = 0.0
        if allow_commands:
            self.plots = ("error", "rate", "phase", "force")

    @property
    def controls(self) -> set:
        """What the page may do here: the stop button always; the targets and gains with commands."""
        return {"stop", "targets", "gains"} if self.allow_commands else {"stop"}

    def describe(self) -> str:
        mode = ("commanded: figure8-franka's controller holds the pose" if self.allow_commands
                else "watched, no commands")
        return f"a Franka at {self.ip} through libfranka, {mode}"

    def start(self) -> FrankaSession:
        target = self._command if self.allow_commands else self._watch
        self._thread = threading.Thread(target=target, name="agonist-studio-franka", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Ends the motion (the stop button, then the safe mode settles) or the watching, waits,
        and drops the connection."""
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(30.0)
        self.loop.close()

    @property
    def time(self) -> float:
        return time.monotonic() - self._started

    def snapshot(self) -> Optional[FrankaSnapshot]:
        return self.snapshots[-1] if self.snapshots else None

    def _log(self, what: str) -> None:
        self.events.append(Event(self.time, what))

    def _submit(self, call: Callable[[], object]) -> None:
        if not self.allow_commands or self._thread is None or not self._thread.is_alive():
            call()
        else:
            done = threading.Event()
            self._commands.append((call, done))
            done.wait(5.0)

    # the controls

    def stop(self) -> None:
        """The stop button: the controller's while commanding, else libfranka's stop()."""
        if self.allow_commands:
            self._submit(self.controller.stop)
        else:
            self.loop.robot.stop()
        self._log("stop button")

    def gains(self, task: str, kind: str) -> dict:
        return gains_of(self.config, task, kind)

    def set_gains(self, task: str, kind: str, **fields) -> str:
        """As :meth:`Session.set_gains`: checked as a configuration, then sized by the law."""
        candidate, sized, verdict = checked_gains(self.config, self.plan, "figure8-franka", task, kind, fields)
        self._submit(lambda: retune(self.tasks[task], sized, kind))
        self.config = candidate
        self._log(f"gains: {task}.{kind} {fields} ({verdict})")
        return verdict

    def move_target(self, task: str, position, rotation=None) -> None:
        live_task = self.tasks[task]

        def move() -> None:
            live_task.set_target_position(np.asarray(position, dtype=float))
            if rotation is not None:
                live_task.set_target_rotation(np.asarray(rotation, dtype=float))

        self._submit(move)

    def status(self) -> dict:
        snapshot = self.snapshot()
        status = {"robot_mode": snapshot.robot_mode if snapshot is not None else "connecting",
                  "time_s": self.time, "libfranka_error": self.error}
        if self.allow_commands:
            counts = self.controller.output_stage_counts
            status.update(fault=self.controller.fault_reason.name, safe_phase=self.controller.safe_phase.name,
                          rate_limited_ticks=counts["rate_limited"], saturated_ticks=counts["saturated"],
                          stalled=bool(self.controller.status["stalled"]))
        return status

    # the threads

    def _watch(self) -> None:
        period = 1.0 / WATCH_HZ
        try:
            while not self._stopping.wait(period):
                state = self.loop.state()
                self.snapshots.append(FrankaSnapshot(len(self.snapshots) + 1, self.time, np.array(state.q), 0.0,
                                                     np.array(state.O_F_ext_hat_K[:3]), {},
                                                     getattr(state.robot_mode, "name", str(state.robot_mode))))
        except Exception as error:  # the page shows why the state stopped coming
            self.error = f"{type(error).__name__}: {error}"

    def _command(self) -> None:
        layout = self.controller.telemetry_layout
        ticks = [0]

        def before_tick(_elapsed: float) -> bool:
            while self._commands:
                call, done = self._commands.popleft()
                try:
                    call()
                finally:
                    done.set()
            return self._stopping.is_set()

        def after_tick(record) -> None:
            if len(record.torque) > 1:
                rate = float(np.abs(record.torque[-1] - record.torque[-2]).max()) * 1000.0
                self._peak_rate = max(self._peak_rate, rate)
            ticks[0] += 1
            if ticks[0] % SNAPSHOT_TICKS == 0:
                self.snapshots.append(FrankaSnapshot(ticks[0], self.time, record.q[-1], self._peak_rate,
                                                     record.external_force[-1][:3],
                                                     split_telemetry(record.telemetry[-1], layout), "Move"))
                self._peak_rate = 0.0

        record = self.loop.run(1e9, before_tick, after_tick=after_tick, keep=KEEP_TICKS)
        self.error = record.error

    def _hold_where_it_is(self) -> None:
        """Every task's target where the arm is (the posture it was connected in)."""
        robot = self.controller.robot
        robot.update(self.initial_q)
        for task in self.tasks.values():
            if hasattr(task, "frame"):
                placement = robot.frame_placement(task.frame)
                task.set_target_position(placement.translation)
                if task.rows == 6:
                    task.set_target_rotation(placement.rotation)
            else:
                task.set_target(self.initial_q[:task.rows])
