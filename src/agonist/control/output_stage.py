"""The output stage: what stands between a controller and a real torque interface.

A torque interface refuses commands that are not finite, beyond the joint torque limits, or that
change faster than it allows (libfranka: 1000 N m/s per joint), and it stops when the controller
stops answering. The :class:`OutputStage` runs after the composition, in C++, in this order: the
non-finite guard, the stale-state watchdog, saturation at the torque limits, and the torque rate
limiter with a soft start. Any fault, or the stop button, puts it in a latched safe mode until
``reset()``: on the hold torque (g(q), or zero on an interface that compensates gravity itself)
it holds the pose of the fault with a joint impedance, then lets the spring go, with joint
damping throughout. See docs/theory.md, "The output stage" and "The safe mode:
hold, then settle".
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from agonist import _core
from agonist.arm.robot import Robot
from agonist.errors import ConfigError
from agonist.validation import number, positive, vector, whole

#: The fields of :attr:`Controller.output_stage_counts`, in order.
COUNT_FIELDS = ("ticks", "non_finite", "repeated_state", "stale", "saturated", "rate_limited", "safe_mode", "stalled")
#: The fields of :attr:`Controller.status`.
STATUS_FIELDS = ("limiter_active", "stalled")


def counts_dict(counts) -> dict:
    """An ``OutputStageCounts`` as a dict of ints."""
    return {field: int(getattr(counts, field)) for field in COUNT_FIELDS}


def status_dict(status) -> dict:
    """An ``OutputStatus`` as a dict of bools."""
    return {field: bool(getattr(status, field)) for field in STATUS_FIELDS}


class OutputStage:
    """The options of an output stage; a :class:`~agonist.Controller` given one builds its own.

    Args:
        rate_hz: the control rate [Hz] (T = 1 / rate_hz).
        torque_limits: |tau| limits per joint [N m]; default the robot's ``torque_limits``.
        max_torque_rate: r_max [N m/s]; |tau_k - tau_{k-1}| <= r_max T (libfranka's 1000).
        stale_ticks: N_stale, the ticks without a new state sequence number before safe mode;
            default ceil(10 ms / T), at least 10 (fewer would trip by chance under 20 % loss).
        safe_damping: D_safe per joint [N m s/rad]; default 0.1 s x the torque limits.
        soft_start: ramp the first command from zero at the rate limit.
        stall_error: the ``stalled`` status's bound on the frame tasks' largest error coordinate
            [m or rad].
        stall_speed: its bound on every |dq| [rad/s] (about 5 sigma of the velocity noise).
        stall_time: how long both must hold [s].
        sustained_limit_time, sustained_limit_share: sustained rate limiting is a fault
            (sustained_rate_limit): the rate limiter's share of the ticks, averaged over about
            sustained_limit_time [s], above sustained_limit_share (1 disables it); the soft
            start's ramp does not count.
        predict_lost_states: a state whose sequence number did not advance (a lost packet) is
            replaced by the prediction from the last fresh one, q + dq T per missed tick
            (docs/theory.md, "Dropped packets"), and in the safe mode a lost, frozen or
            non-finite one by the model's dead reckoning; False gives the tree the repeated
            state. The watchdog counts the repeats either way.
        hold_time: how long [s] the safe mode holds the pose of the fault q_h with
            K_hold (q_h - q) - D_safe dq on the hold torque (0: no hold).
        settle_time: over how long [s] it then ramps K_hold to zero (> 0).
        hold_stiffness: K_hold per joint [N m/rad]; default the torque limits / 0.5 rad.
        interface_compensates_gravity: the torque interface adds g(q) itself (libfranka, KUKA
            FRI; the hardware plant). False (the papers' plant, a Kinova Gen3 in torque mode):
            the safe mode holds with the model's g(q), whatever the tree does.
        reckoning_time: the longest [s] the safe mode holds on the dead-reckoned state (no
            measurement: a frozen or lost stream) before it releases the arm to the interface's
            brakes (``SafePhase.released``); an estimate drifts from the arm, fastest where
            gravity pulls it away.
    """

    def __init__(self, rate_hz: float, torque_limits=None, max_torque_rate: float = 1000.0,
                 stale_ticks: Optional[int] = None, safe_damping=None, soft_start: bool = True,
                 stall_error: float = 0.01, stall_speed: float = 5e-3, stall_time: float = 0.5,
                 sustained_limit_time: float = 0.25, sustained_limit_share: float = 0.5,
                 predict_lost_states: bool = True, hold_time: float = 2.0, settle_time: float = 1.0,
                 hold_stiffness=None, interface_compensates_gravity: bool = True, reckoning_time: float = 0.05):
        owner = "OutputStage"
        self.rate_hz = positive(owner, "rate_hz", rate_hz, "Hz")
        self.stale_ticks = None if stale_ticks is None else whole(owner, "stale_ticks", stale_ticks, 1)
        self.torque_limits = self._array(torque_limits, "torque_limits [N m]")
        self.safe_damping = self._array(safe_damping, "safe_damping [N m s/rad]")
        self.max_torque_rate = number(owner, "max_torque_rate [N m/s]", max_torque_rate)
        self.soft_start = bool(soft_start)
        self.stall_error = number(owner, "stall_error [m or rad]", stall_error)
        self.stall_speed = number(owner, "stall_speed [rad/s]", stall_speed)
        self.stall_time = number(owner, "stall_time [s]", stall_time)
        self.sustained_limit_time = number(owner, "sustained_limit_time [s]", sustained_limit_time)
        self.sustained_limit_share = number(owner, "sustained_limit_share", sustained_limit_share)
        if not isinstance(predict_lost_states, bool):
            raise ConfigError(f"{owner}: predict_lost_states must be True or False, got {predict_lost_states!r}")
        self.predict_lost_states = predict_lost_states
        self.hold_time = number(owner, "hold_time [s]", hold_time)
        self.settle_time = number(owner, "settle_time [s]", settle_time)
        self.hold_stiffness = self._array(hold_stiffness, "hold_stiffness [N m/rad]")
        if not isinstance(interface_compensates_gravity, bool):
            raise ConfigError(f"{owner}: interface_compensates_gravity must be True or False, "
                              f"got {interface_compensates_gravity!r}")
        self.interface_compensates_gravity = interface_compensates_gravity
        self.reckoning_time = number(owner, "reckoning_time [s]", reckoning_time)
        # The C++ stage checks every field: build one now, on placeholder limits when the robot's
        # are not known yet, so a bad value is refused here rather than by the Controller.
        sizes = [values.size for values in (self.safe_damping, self.hold_stiffness) if values is not None]
        placeholder = np.ones(sizes[0] if sizes else 1)
        self._build(placeholder if self.torque_limits is None else self.torque_limits)

    @staticmethod
    def _array(values, field: str) -> Optional[np.ndarray]:
        """Per-joint values as a flat array of any size (the C++ stage checks the size and the range)."""
        return None if values is None else vector("OutputStage", field, values, None, require_finite=False)

    @property
    def period(self) -> float:
        """T [s]."""
        return 1.0 / self.rate_hz

    def build(self, robot: Robot) -> _core.OutputStage:
        """The C++ stage for ``robot`` (its torque limits unless torque_limits was given), for a
        loop that runs the stage itself (``apply(torque, dq, sequence, hold_torque)``)."""
        if self.torque_limits is not None:
            return self._build(vector("OutputStage", "torque_limits", self.torque_limits, robot.nv, "N m",
                                      require_finite=False))
        limits = robot.torque_limits
        unlimited = [name for name, limit in zip(robot.model.joint_names, limits) if not math.isfinite(limit)]
        if unlimited:
            raise ConfigError(f"OutputStage: torque_limits [N m] must be finite, but the robot has none for "
                              f"{', '.join(unlimited)}: pass torque_limits=...")
        return self._build(limits)

    def _build(self, limits: np.ndarray) -> _core.OutputStage:
        return _core.OutputStage(self.period, limits, self.max_torque_rate, 0 if self.stale_ticks is None else
                                 int(self.stale_ticks), self.safe_damping, self.soft_start, self.stall_error,
                                 self.stall_speed, self.stall_time, self.sustained_limit_time,
                                 self.sustained_limit_share, self.hold_time, self.settle_time, self.hold_stiffness,
                                 self.interface_compensates_gravity, self.reckoning_time)

    def __repr__(self) -> str:
        return (f"OutputStage(rate_hz={self.rate_hz:g}, max_torque_rate={self.max_torque_rate:g}, "
                f"stale_ticks={self.stale_ticks}, soft_start={self.soft_start})")
