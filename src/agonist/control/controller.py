"""The per-tick root: one C++ call per control tick over a whole tree of tasks and compositions.

A :class:`Controller` passes each tick's context (the model updated with the measured q, dq,
and the readings beside them, such as the world's force reading) down the tree, so every node
sees the same state however deeply it is nested. Its output is always finite: on any bad input
or a fault of a part it returns the safe output (the model's g(q) of the last good tick when the
tree compensates gravity, zero otherwise) and latches a :class:`~agonist.FaultReason`.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from agonist import _core
from agonist._core import FaultReason
from agonist.control.output_stage import OutputStage, counts_dict, status_dict
from agonist.control.tasks import Task
from agonist.errors import ConfigError
from agonist.telemetry import split_telemetry

# The reasons that are a programming error rather than a fault of the robot: torque() raises them.
_RAISED_REASONS = (FaultReason.missing_target, FaultReason.missing_reading)


def _nodes(node) -> list:
    """The node and every part below it, in tree order."""
    found = [node]
    for part in getattr(node, "parts", lambda: [])():
        found.extend(_nodes(part))
    return found


class Controller:
    """Runs a tree (a task or a composition) once per tick.

    Args:
        root: the tree's root; every part must be built on the same Robot.
        output_stage: an :class:`~agonist.OutputStage` (its options) to pass every command
            through: saturation, the torque rate limit, the stale-state watchdog and the latched
            safe mode. Without one the torque is the composition's, as in the papers.

    ``torque(q, dq, force=None, sequence=0)`` returns the joint torque [N m]. A task without a
    target or a force feedback without a force reading raise ConfigError (a programming error,
    not a fault of the robot); every other failure is a latched ``fault_reason``.
    """

    def __init__(self, root, output_stage: Optional[OutputStage] = None, _borrowed: bool = False):
        self.root = None if _borrowed else root
        self.robot = root.robot
        self._nodes = _nodes(root)
        for node in self._nodes:
            if getattr(node, "robot", self.robot) is not self.robot:
                raise ConfigError("Controller: every task must use the same Robot")
        self._python_tasks = [node for node in self._nodes if isinstance(node, Task)]
        if output_stage is not None and not isinstance(output_stage, OutputStage):
            raise ConfigError(f"Controller: output_stage must be an OutputStage, got {type(output_stage).__name__}")
        if output_stage is not None and _borrowed:
            raise ConfigError("Controller: a borrowing controller takes no output stage")
        self.output_stage = output_stage
        if output_stage is not None:
            self._tick = _core.Controller(self.robot.model, root, output_stage.build(self.robot),
                                          output_stage.predict_lost_states)
        elif _borrowed:
            self._tick = _core.Controller._borrowing(self.robot.model, root)
        else:
            self._tick = _core.Controller(self.robot.model, root)
        self._layout = [tuple(slot) for slot in self._tick.telemetry_layout]
        self._sequence = 0

    def torque(self, q, dq, force: Optional[float] = None, sequence: Optional[int] = None) -> np.ndarray:
        """Joint torques [N m] for the measured q [rad] and dq [rad/s]; always finite.

        ``force`` is the world's force reading where it has one (force feedback, paper 001
        Alg. 2); ``sequence`` numbers the measurement (the output stage's watchdog reads it: a
        repeated number is a repeated state); None counts every call as a new measurement."""
        if sequence is None:
            self._sequence += 1
            sequence = self._sequence
        tau = self._tick.torque(q, dq, None if force is None else float(force), int(sequence))
        if self._python_tasks:
            self._raise_python_errors()
        self.raise_configuration_fault()
        return tau

    def compiled_tick(self) -> Optional[_core.Controller]:
        """The C++ root that a compiled loop ticks with no Python in between (agonist.sim's
        loop), or None when a task of the tree is written in Python."""
        return None if self._python_tasks else self._tick

    def raise_configuration_fault(self) -> None:
        """Raises ConfigError when the last tick latched a programming error rather than a fault
        of the robot (a task with no target, force feedback with no reading), and clears it."""
        reason = self._tick.fault_reason
        if reason in _RAISED_REASONS:
            self._tick.clear_fault()
            self._raise_for(reason)

    def _raise_python_errors(self) -> None:
        """A task written in Python that raised during the tick: raise its exception here."""
        for node in self._python_tasks:
            error = node.error_raised
            if error is not None:
                node.error_raised = None
                raise error

    def _raise_for(self, reason: FaultReason) -> None:
        for node in self._nodes:
            if node.fault_reason == reason and hasattr(node, "_require_target"):
                node._require_target()
        if reason == FaultReason.missing_reading:
            raise ConfigError("ForceFeedback: the world has no force sensor (torque() got no force reading)")
        raise ConfigError(f"Controller: a task has no target ({reason.name})")

    @property
    def fault_reason(self) -> FaultReason:
        """The latched reason (``FaultReason.none`` while healthy)."""
        return self._tick.fault_reason

    @property
    def fault(self) -> bool:
        """True once a tick fell back to the safe output (latched until reset)."""
        return self._tick.fault_reason != FaultReason.none

    def reset(self) -> None:
        """Clears the fault (and the output stage's safe mode) and resets every law's state."""
        self._tick.reset()

    def stop(self) -> None:
        """The stop button: latches ``FaultReason.stop_requested`` (an earlier fault keeps its
        reason). With an output stage the arm holds the pose of the stop, then settles to the
        hold torque (see :class:`~agonist.OutputStage`); cleared only by :meth:`reset`."""
        self._tick.stop()

    def set_force_observer(self, task, gain: float = 40.0, bias_time: float = 0.3, damping: float = 0.01,
                           period: Optional[float] = None,
                           interface_compensates_gravity: Optional[bool] = None) -> None:
        """Hand guiding on the model's estimate (docs/theory.md, "Hand guiding"): every tick a
        momentum observer estimates the external force at ``task``'s controlled point from the
        commands this controller sent and the measured state, and sets it as the task's
        interaction force (its admittance must be set: ``task.set_admittance``). ``gain`` K_O
        [1/s]; over the first ``bias_time`` [s], after the estimate has settled (6 / K_O), it is
        averaged as its bias (leave the arm alone then; more than 6 / K_O + the period, or 0);
        ``damping`` is the least squares' lambda; ``period`` [s] defaults to the output stage's,
        ``interface_compensates_gravity`` to its setting (True without one). On a Franka, set
        the task's interaction force from ``O_F_ext_hat_K`` instead."""
        stage = self.output_stage
        if period is None:
            if stage is None:
                raise ConfigError("Controller.set_force_observer: period [s] is needed without an output stage")
            period = stage.period
        if interface_compensates_gravity is None:
            interface_compensates_gravity = True if stage is None else stage.interface_compensates_gravity
        self._tick.set_force_observer(task, gain, bias_time, damping, float(period),
                                      bool(interface_compensates_gravity))

    @property
    def safe_phase(self) -> _core.SafePhase:
        """The output stage's safe-mode phase: ``none`` while healthy (or without a stage),
        ``hold``, ``settle``, ``settled``, or ``released`` (to the interface's brakes: a loop
        that sees it leaves torque mode; the simulation locks the joints)."""
        return self._tick.safe_phase

    def restart_output_stage(self) -> None:
        """The output stage starts over: a new soft start and counts from zero."""
        self._tick.restart_output_stage()

    @property
    def output_stage_counts(self) -> Optional[dict]:
        """How many ticks each stage of the output stage acted on (``ticks``, ``non_finite``,
        ``repeated_state``, ``stale``, ``saturated``, ``rate_limited``, ``safe_mode``,
        ``stalled``); None without an output stage. A limiter that acts often hides a bad law."""
        counts = self._tick.output_stage_counts
        return None if counts is None else counts_dict(counts)

    @property
    def status(self) -> Optional[dict]:
        """The warnings of the last tick, which latch nothing: ``limiter_active`` (the saturation
        or the rate limiter acted) and ``stalled`` (a frame task's error above stall_error with
        every |dq| below stall_speed for stall_time); None without an output stage. Both are
        also in the telemetry (``output.limiter_active``, ``output.stalled``)."""
        status = self._tick.output_status
        return None if status is None else status_dict(status)

    @property
    def stored_energy(self) -> float:
        """The sum of the laws' storage functions at the last tick [J] (docs/theory.md, "Energy")."""
        return self._tick.stored_energy

    @property
    def telemetry_vector(self) -> np.ndarray:
        """This tick's telemetry as one float vector (a view into the C++ buffer, no copy): a
        recorder writes it once per tick and splits it with ``telemetry_layout`` afterwards."""
        return self._tick.telemetry

    @property
    def telemetry_layout(self) -> list:
        """(name, offset, size, boolean, scalar) per block of ``telemetry_vector``."""
        return self._layout

    def telemetry(self) -> dict:
        """Every task's telemetry, keyed ``task.<name>.<field>`` (a repeated name gets ``#2``...):
        target and measured coordinates, error [m, rad], the storage [J] and the reference power
        h . v_d [W]; for an FIC also, per axis, the phase (diverging), x_max (peak_error),
        K_c (convergence_stiffness) and the force h [N, N m]."""
        return split_telemetry(self._tick.telemetry, self._layout)
