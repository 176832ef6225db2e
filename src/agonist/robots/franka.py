"""Any agonist :class:`~agonist.Controller` on a Franka (FR3 or Panda) through pylibfranka,
Franka Robotics' own Python binding of libfranka (``pip install "agonist[franka]"``).

What the loop does each tick of libfranka's torque control:

- it reads the RobotState: q and dq go to the controller, with a sequence number from the
  robot's time (ms), so that the controller's watchdog sees a stale or repeated state;
- it sends the controller's torque. The arm compensates its own gravity, so the tree must add
  none (``Superposition(..., gravity_compensation=False)``, the default). The controller must
  have an output stage with Franka's rules (:func:`franka_output_stage`: zero torque first and a
  soft start, 1000 N m/s, the arm's torque limits): the loop refuses one without, because libfranka
  aborts on a command that jumps (``controller_torque_discontinuity``), and pylibfranka's
  ``writeOnce`` neither limits the rate nor filters: a 3 N m step sent arrives as a 3 N m step in
  the robot's tau_J_d (measured against franky-sim, pylibfranka 0.21.3; libfranka's callback
  interface does both by default, this one does not).

A libfranka exception (a reflex, a communication violation, the network) ends the run: the
record so far is kept, and :attr:`FrankaRun.error` names libfranka's message. Outside a run
(connecting, reading the state, loading the model) it raises :class:`agonist.RobotError`. Ctrl-C presses
the controller's stop button (:meth:`agonist.Controller.stop`): its safe mode holds the pose, then
settles (docs/guide/stop-and-hold.md), and the motion finishes once it has settled; a second Ctrl-C
calls libfranka's ``stop()``. The arm's own user stop, as libfranka reports it (``robot_mode`` =
``UserStopped``), presses the same button. This software stop is not a safety-rated stop: the user
stop is.

``realtime="enforce"`` (libfranka's ``RealtimeConfig.kEnforce``) is for a real arm on a PREEMPT_RT
kernel with a real-time priority for the process; ``"ignore"`` is for a simulator such as
franky-sim. Tested against franky-sim only (docs/guide/real-robot.md): it enforces no torque-rate
limit, no reflex and no timing rule, so the loop's own record is the judge.
"""

from __future__ import annotations

import contextlib
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from agonist._core import LinearImpedance, SafePhase
from agonist.arm.robot import Robot
from agonist.control import Controller, JointTask, OutputStage
from agonist.errors import ConfigError, RobotError
from agonist.robots.franka_checks import model_differences
from agonist.telemetry import split_telemetry
from agonist.validation import positive, vector

#: libfranka's torque-rate limit (kMaxTorqueRate) [N m/s].
FRANKA_TORQUE_RATE = 1000.0
#: libfranka's control rate [Hz].
FRANKA_RATE_HZ = 1000.0
#: The ways :class:`FrankaLoop` connects: libfranka's RealtimeConfig names.
REALTIME = {"enforce": "kEnforce", "ignore": "kIgnore"}
#: The joint stiffness of :meth:`FrankaLoop.move_to` [N m/rad]: libfranka's joint impedance example's,
#: stiff enough against the joints' static friction (about 1 N m on joints 1-4, 0.25-0.8 N m on 5-7).
MOVE_STIFFNESS = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
#: A quintic's peak speed over its mean (the move's duration from its peak speed).
QUINTIC_PEAK = 1.875


def franka_output_stage(robot: Robot, **options) -> OutputStage:
    """The output stage with Franka's rules: 1 kHz, 1000 N m/s, the arm's torque limits
    (``robot.torque_limits``, 87 / 12 N m on an FR3), a soft start from zero torque. ``options``
    override the other :class:`~agonist.OutputStage` settings."""
    return OutputStage(FRANKA_RATE_HZ, torque_limits=robot.torque_limits, max_torque_rate=FRANKA_TORQUE_RATE,
                       soft_start=True, **options)


#: The columns a FrankaRun records, one row per tick.
RECORDED = ("time", "q", "dq", "torque", "computed", "echoed", "end_effector_pose", "external_force", "compute_s",
            "success_rate", "telemetry")


@dataclass
class FrankaRun:
    """What a run recorded, one row per tick: ``time`` [s] (the robot's), ``q`` [rad], ``dq``
    [rad/s], ``torque`` [N m] (what was sent), ``computed`` [N m] (the controller's: what was sent
    but in a dry run and while stopping), ``echoed`` [N m] (the robot's tau_J_d in that
    tick's state: the last command it received), ``end_effector_pose`` (the robot's O_T_EE, 16
    values column-major as libfranka gives it: ``.reshape(4, 4).T`` is the 4 x 4),
    ``external_force`` (the robot's O_F_ext_hat_K, its estimate of the external wrench on the
    stiffness frame, base frame [N, N m]), ``compute_s``
    (readOnce returned to writeOnce called [s]), ``success_rate`` (libfranka's
    control_command_success_rate), ``telemetry`` (the controller's telemetry vector, split by
    :meth:`columns`); ``error``: libfranka's message if an exception ended the run, else None;
    ``interrupted``: Ctrl-C ended it; ``user_stopped``: the arm reported its user stop;
    ``telemetry_layout``: the controller's."""

    time: list = field(default_factory=list)
    q: list = field(default_factory=list)
    dq: list = field(default_factory=list)
    torque: list = field(default_factory=list)
    computed: list = field(default_factory=list)
    echoed: list = field(default_factory=list)
    end_effector_pose: list = field(default_factory=list)
    external_force: list = field(default_factory=list)
    compute_s: list = field(default_factory=list)
    success_rate: list = field(default_factory=list)
    telemetry: list = field(default_factory=list)
    error: Optional[str] = None
    interrupted: bool = False
    user_stopped: bool = False
    telemetry_layout: list = field(default_factory=list)

    def arrays(self) -> dict:
        """The record as numpy arrays (the telemetry as one ticks x size array)."""
        return {name: np.asarray(getattr(self, name), dtype=float) for name in RECORDED}

    def columns(self) -> dict:
        """The record as a trace's columns: :meth:`arrays` with the telemetry split into the
        simulation's columns (``task.<name>.error``, ``output.safe_mode``, ...)."""
        columns = self.arrays()
        packed = columns.pop("telemetry")
        if len(packed):
            columns.update(split_telemetry(packed, self.telemetry_layout))
        return columns


def _per_axis(value, size: int):
    """One value for every axis, or the value as given (its size is checked by ``vector``)."""
    return np.full(size, float(value)) if np.ndim(value) == 0 else value


def _pylibfranka():
    try:
        import pylibfranka
    except ImportError as error:
        raise ConfigError('FrankaLoop needs pylibfranka: pip install "agonist[franka]"') from error
    return pylibfranka


class FrankaLoop:
    """Runs ``controller`` on the Franka at ``ip`` through libfranka's torque control.

    Args:
        controller: an :class:`~agonist.Controller` with an output stage (:func:`franka_output_stage`).
        ip: the robot's (or the simulator's) address.
        realtime: "enforce" on a real arm, "ignore" against a simulator.
        collision_torque_nm, collision_force_n: libfranka's collision thresholds (lower = upper),
            per joint [N m] (7, or one for all) and per Cartesian axis [N, N m] (6, or one for
            all), given together; None leaves the robot's. Set them above the largest torque and
            force the controller may command.
    """

    def __init__(self, controller: Controller, ip: str, realtime: str = "enforce",
                 collision_torque_nm=None, collision_force_n=None):
        if not isinstance(controller, Controller):
            raise ConfigError(f"FrankaLoop: controller must be an agonist Controller, got {type(controller).__name__}")
        if controller.output_stage is None:
            raise ConfigError("FrankaLoop: the controller needs an output stage with Franka's rules "
                              "(Controller(root, output_stage=franka_output_stage(robot)))")
        if controller.robot.nv != 7:
            raise ConfigError(f"FrankaLoop: a Franka has 7 joints, the controller's robot has {controller.robot.nv}")
        if realtime not in REALTIME:
            raise ConfigError(f"FrankaLoop: realtime must be one of {sorted(REALTIME)}, got {realtime!r}")
        if (collision_torque_nm is None) != (collision_force_n is None):
            raise ConfigError("FrankaLoop: give collision_torque_nm and collision_force_n together, or neither")
        if collision_torque_nm is not None:
            torque = vector("FrankaLoop", "collision_torque_nm", _per_axis(collision_torque_nm, 7), 7, "N m")
            force = vector("FrankaLoop", "collision_force_n", _per_axis(collision_force_n, 6), 6, "N, N m")
            if np.any(torque <= 0) or np.any(force <= 0):
                raise ConfigError(f"FrankaLoop: collision thresholds must be > 0, got {torque.tolist()} N m and "
                                  f"{force.tolist()} N")
        self.controller = controller
        self._franka = _pylibfranka()
        with _libfranka(f"connecting to {ip} (RealtimeConfig {REALTIME[realtime]})"):
            self.robot = self._franka.Robot(str(ip), getattr(self._franka.RealtimeConfig, REALTIME[realtime]))
        if collision_torque_nm is not None:
            with _libfranka("setting the collision thresholds"):
                self.robot.set_collision_behavior(torque.tolist(), torque.tolist(), force.tolist(), force.tolist())

    def close(self) -> None:
        """Drops libfranka's connection: the robot then accepts another (it takes one at a time)."""
        self.robot = None

    def _connected(self) -> None:
        if self.robot is None:
            raise RobotError("FrankaLoop: the connection was closed (close()); connect again with a new FrankaLoop")

    def state(self):
        """The robot's current RobotState (outside a run)."""
        self._connected()
        with _libfranka("reading the state"):
            return self.robot.read_once()

    def recover(self) -> None:
        """libfranka's ``automatic_error_recovery()``: clears a reflex or an error so that the next
        run can start. The loop never calls it on its own: after a reflex, find the cause first."""
        with _libfranka("recovering from an error"):
            self.robot.automatic_error_recovery()

    def model_differences(self, frame: str) -> dict:
        """The robot's own model (``load_model()``) against the controller's at the current state,
        by :func:`agonist.robots.franka_checks.model_differences` (``frame``: the controller's frame
        of libfranka's end-effector)."""
        with _libfranka("loading the robot's model"):
            model = self.robot.load_model()
        return model_differences(model, self.state(), self.controller.robot, frame)

    def move_to(self, goal, peak_speed_rad_s: float = 0.3, settle_s: float = 0.5) -> FrankaRun:
        """Moves the arm from where it is to the posture ``goal`` [rad] along a quintic in joint
        space at ``peak_speed_rad_s`` at most (at least 1 s), then holds it ``settle_s`` [s]: a joint
        impedance K = :data:`MOVE_STIFFNESS`, D = 2 sqrt(K M_jj) per joint (M_jj the model's, the
        smaller at the two postures) through Franka's output stage. Returns the move's record."""
        goal = vector("FrankaLoop.move_to", "goal", goal, 7, "rad")
        positive("FrankaLoop.move_to", "peak_speed_rad_s", peak_speed_rad_s, "rad/s")
        robot = self.controller.robot
        outside = np.flatnonzero((goal < robot.lower_limits) | (goal > robot.upper_limits))
        if outside.size:
            joint = int(outside[0])
            raise ConfigError(f"FrankaLoop.move_to: goal[{joint}] = {goal[joint]:.4g} rad is outside joint "
                              f"'{robot.joint_names[joint]}''s limits [{robot.lower_limits[joint]:.4g}, "
                              f"{robot.upper_limits[joint]:.4g}] rad")
        start = np.array(self.state().q)
        q_before, dq_before = robot.q.copy(), robot.dq.copy()
        inertia = np.full(7, np.inf)
        for q in (start, goal):
            robot.update(q)
            inertia = np.minimum(inertia, np.diag(robot.mass_matrix()))
        robot.update(q_before, dq_before)
        stiffness = np.array(MOVE_STIFFNESS)
        task = JointTask(robot, LinearImpedance(stiffness, 2.0 * np.sqrt(stiffness * inertia)), target=start,
                         name="move")
        span = goal - start
        duration = max(1.0, QUINTIC_PEAK * np.abs(span).max() / peak_speed_rad_s)

        def along(elapsed: float) -> None:
            s = min(elapsed / duration, 1.0)
            shape = s**3 * (10 - 15 * s + 6 * s**2)
            rate = 30 * s**2 * (1 - s) ** 2 / duration
            task.set_target(start + shape * span, velocity=rate * span)

        mover = Controller(task, output_stage=franka_output_stage(robot))
        return self.run(duration + settle_s, along, controller=mover)

    def run(self, duration_s: float, before_tick: Optional[Callable[[float], object]] = None,
            controller: Optional[Controller] = None, dry_run: bool = False, guided=None,
            after_tick: Optional[Callable[[FrankaRun], None]] = None, keep: Optional[int] = None) -> FrankaRun:
        """Torque control for ``duration_s`` [s] of the robot's time; ``before_tick(t)`` is called
        before each command with the time since the start [s] (to move targets); when it returns
        True it presses the stop button, and the run ends once the safe mode has settled (as
        Ctrl-C does). ``controller`` replaces the loop's own for this run (it needs an output
        stage too); ``dry_run`` computes and records every command but sends zero torque.
        ``guided``: a FrameTask of the controller with its admittance set (hand guiding): every
        tick its interaction force is the robot's own estimate, the force part of O_F_ext_hat_K
        (docs/guide/hand-guiding.md). ``after_tick(record)`` is called once each tick's row is
        recorded; ``keep``: the record holds the last this many ticks only (a long run's memory
        stays bounded). Returns the record; an exception of libfranka ends the run early with
        ``error`` set."""
        if guided is not None and getattr(guided, "admittance", None) is None:
            raise ConfigError("FrankaLoop.run: guided must be a FrameTask with its admittance set")
        if not duration_s > 0:
            raise ConfigError(f"FrankaLoop.run: duration_s must be > 0 s, got {duration_s}")
        controller = self.controller if controller is None else controller
        if controller.output_stage is None:
            raise ConfigError("FrankaLoop.run: the controller needs an output stage with Franka's rules")
        self._connected()
        record = FrankaRun(telemetry_layout=controller.telemetry_layout)
        if keep is not None:
            if int(keep) != keep or keep < 1:
                raise ConfigError(f"FrankaLoop.run: keep must be a whole number of ticks >= 1 or None, got {keep!r}")
            for name in RECORDED:
                setattr(record, name, deque(maxlen=int(keep)))
        with _libfranka("starting torque control"):
            control = self.robot.start_torque_control()
        start, stopping = None, False
        try:
            while True:
                state, _ = control.readOnce()
                returned = time.perf_counter()
                q, dq, now = np.array(state.q), np.array(state.dq), state.time.to_sec()
                start = now if start is None else start
                elapsed = now - start
                external = np.array(state.O_F_ext_hat_K)
                try:
                    if state.robot_mode == self._franka.RobotMode.UserStopped and not record.user_stopped:
                        record.user_stopped = True
                        controller.stop()
                    if not stopping and before_tick is not None and before_tick(elapsed) is True:
                        stopping = True
                        controller.stop()
                    if guided is not None:
                        guided.set_interaction_force(external[:3])
                    computed = controller.torque(q, dq, sequence=_sequence(now))
                except KeyboardInterrupt:
                    if stopping:  # a second Ctrl-C: libfranka's stop()
                        raise
                    stopping, record.interrupted = True, True
                    controller.stop()
                    computed = controller.torque(q, dq, sequence=_sequence(now))
                command = np.zeros(7) if dry_run else computed
                settled = controller.safe_phase in (SafePhase.settled, SafePhase.released)
                finished = (elapsed >= duration_s and not stopping) or (stopping and settled)
                torques = self._franka.Torques(command.tolist())
                torques.motion_finished = finished
                compute_s = time.perf_counter() - returned
                control.writeOnce(torques)
                record.compute_s.append(compute_s)
                record.time.append(elapsed)
                record.q.append(q)
                record.dq.append(dq)
                record.torque.append(command)
                record.computed.append(computed)
                record.echoed.append(np.array(state.tau_J_d))
                record.end_effector_pose.append(np.array(state.O_T_EE))
                record.external_force.append(external)
                record.telemetry.append(controller.telemetry_vector.copy())
                record.success_rate.append(state.control_command_success_rate)
                if after_tick is not None:
                    after_tick(record)
                if finished:
                    return record
        except KeyboardInterrupt:
            record.interrupted = True
            self.robot.stop()
        except RuntimeError as error:  # pylibfranka's exceptions are RuntimeErrors (not FrankaExceptions)
            record.error = f"{type(error).__name__}: {error}"
        return record


@contextlib.contextmanager
def _libfranka(action: str):
    """libfranka's exceptions (pylibfranka raises them as RuntimeErrors) as a RobotError naming ``action``."""
    try:
        yield
    except RuntimeError as error:
        raise RobotError(f"{action}: {type(error).__name__}: {error}") from error


def _sequence(now: float) -> int:
    """The watchdog's sequence number of a state at the robot's time ``now`` [s]: its tick."""
    return int(round(now * FRANKA_RATE_HZ))

