"""What first makes the output stage act (docs/theory.md, "Compliant at the interface"): the first
tick after the soft start on which the saturation or the rate limiter changed the command, and the
kind of event behind it, read from the trace on that tick and the tick before:

- ``saturation``: some joint's command sits at its torque limit;
- ``dropped packet``: the measured state repeated the last one (or the controller predicted it);
- ``contact``: an obstacle touches the arm;
- ``push``: a push acts (or ended on the tick before);
- ``target step``: a task's commanded target jumped by more than its path allows;
- ``exit at e = 0``, ``entry to convergence``, ``turn back``, ``rest switch``: an FIC axis's phase
  changed (an exit whose error crossed zero or came within 5 % of x_max is the exit at the
  target; one with the error rate inside the rest band is the rest switch; any other exit is a
  turn back);
- ``demand``: none of these: the law's force rate itself (or the noise through it) passed the
  limit.

The first match in that order names the event; the FIC axis that switched is named too.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

#: The kinds, in the order they are tested.
EVENT_KINDS = ("saturation", "dropped packet", "contact", "push", "target step", "exit at e = 0",
               "entry to convergence", "rest switch", "turn back", "demand")
#: An exit whose |e| is under this share of |x_max| counts as the exit at the target.
EXIT_SHARE = 0.05
#: A commanded target that moves more than this many times its median step in a tick has jumped.
STEP_FACTOR = 20.0


def first_limiter_event(trace, torque_limits, start_s: float, rest_band: float = 1e-2) -> Optional[dict]:
    """The first tick at or after ``start_s`` [s] with ``output.limiter_active`` and what caused it
    (see the module): ``{"time_s", "kind", "task", "axis"}`` (task and axis name the FIC axis
    for a phase switch, else None), or None when the limiter never acted. ``rest_band`` [m/s or
    rad/s] tells a rest switch from a turn back."""
    if "output.limiter_active" not in trace:
        return None
    time = np.asarray(trace["time"])
    acted = np.flatnonzero(np.asarray(trace["output.limiter_active"], bool) & (time >= start_s))
    if acted.size == 0:
        return None
    k = int(acted[0])
    event = {"time_s": float(time[k]), "task": None, "axis": None}
    previous = max(k - 1, 0)
    command = np.asarray(trace["torque_command"])
    limits = np.asarray(torque_limits, float)
    if np.any(np.abs(command[k]) >= limits * (1 - 1e-9)):
        return {**event, "kind": "saturation"}
    measured = np.asarray(trace["q_measured"])
    predicted = np.asarray(trace["output.predicted_state"], bool) if "output.predicted_state" in trace else None
    repeated = np.array_equal(measured[k], measured[previous])
    if k > 0 and (repeated or (predicted is not None and predicted[previous:k + 1].any())):
        return {**event, "kind": "dropped packet"}
    if "contact_force" in trace and np.asarray(trace["contact_force"])[k] > 0.0:
        return {**event, "kind": "contact"}
    if "push_force" in trace and np.any(np.linalg.norm(np.asarray(trace["push_force"])[previous:k + 1], axis=1) > 0.0):
        return {**event, "kind": "push"}
    for name in (column for column in trace.columns if column.endswith(".target_position")):
        target = np.asarray(trace[name])
        steps = np.linalg.norm(np.diff(target, axis=0), axis=1)
        usual = float(np.median(steps)) if len(steps) else 0.0
        if k > 0 and steps[k - 1] > STEP_FACTOR * max(usual, 1e-9):
            return {**event, "kind": "target step", "task": name.split(".")[1]}
    switch = _phase_switch(trace, k, rest_band)
    if switch is not None:
        return {**event, **switch}
    return {**event, "kind": "demand"}


def _phase_switch(trace, k: int, rest_band: float) -> Optional[dict]:
    """The first FIC axis whose phase changed between ticks k - 1 and k, and how."""
    if k == 0:
        return None
    for column in trace.columns:
        if not column.endswith(".diverging"):
            continue
        task = column.split(".")[1]
        diverging = np.asarray(trace[column], bool)
        changed = np.flatnonzero(diverging[k] != diverging[k - 1])
        if changed.size == 0:
            continue
        axis = int(changed[0])
        if not diverging[k, axis]:
            return {"kind": "entry to convergence", "task": task, "axis": axis}
        error = np.asarray(trace[f"task.{task}.error"])
        peak = np.asarray(trace[f"task.{task}.peak_error"])[k - 1, axis]
        crossed = error[k, axis] * error[k - 1, axis] <= 0.0 or abs(error[k, axis]) <= EXIT_SHARE * abs(peak)
        if crossed:
            return {"kind": "exit at e = 0", "task": task, "axis": axis}
        period = float(trace["time"][k] - trace["time"][k - 1])
        error_rate = (error[k, axis] - error[k - 1, axis]) / period
        return {"kind": "rest switch" if abs(error_rate) < rest_band else "turn back", "task": task, "axis": axis}
    return None
