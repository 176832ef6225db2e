"""What first made the output stage act (agonist.app.analysis.first_limiter_event), on small traces
built here: each kind of event is named on the tick the limiter first acts, in the module's
order, and none before the start time."""

import numpy as np
import pytest

from agonist.app.analysis import EVENT_KINDS, first_limiter_event
from agonist.sim import Trace

TICKS, RATE = 20, 1000.0
LIMITS = np.array([10.0, 10.0])


def trace(acting_at=10, **changes):
    """A still 2-joint run whose limiter acts from tick ``acting_at`` on; ``changes`` replace columns."""
    rng = np.random.default_rng(0)
    columns = {
        "time": np.arange(TICKS) / RATE,
        "output.limiter_active": np.arange(TICKS) >= acting_at,
        "torque_command": np.full((TICKS, 2), 1.0),
        "q_measured": rng.normal(size=(TICKS, 2)),
        "contact_force": np.zeros(TICKS),
        "push_force": np.zeros((TICKS, 3)),
        "task.ee.target_position": np.tile([0.6, 0.0, 0.5], (TICKS, 1)) + 1e-4 * np.arange(TICKS)[:, None],
        "task.ee.diverging": np.ones((TICKS, 3), bool),
        "task.ee.error": np.full((TICKS, 3), 0.004),
        "task.ee.peak_error": np.full((TICKS, 3), 0.005),
    }
    columns.update(changes)
    return Trace(columns, {})


def column(name, at, value, base=None):
    values = np.array(trace()[name] if base is None else base, copy=True)
    values[at] = value
    return values


def kind(run, start_s=0.0):
    event = first_limiter_event(run, LIMITS, start_s)
    return None if event is None else event["kind"]


def test_each_kind_is_named_on_the_first_tick_the_limiter_acts():
    assert kind(trace()) == "demand"
    assert kind(trace(torque_command=column("torque_command", 10, [10.0, 0.0]))) == "saturation"
    measured = trace()["q_measured"].copy()
    measured[10] = measured[9]
    assert kind(trace(q_measured=measured)) == "dropped packet"
    assert kind(trace(contact_force=column("contact_force", 10, 3.0))) == "contact"
    assert kind(trace(push_force=column("push_force", 9, [50.0, 0, 0]))) == "push"
    stepped = trace()["task.ee.target_position"].copy()
    stepped[10:, 1] += 0.3
    assert kind(trace(**{"task.ee.target_position": stepped})) == "target step"


@pytest.mark.parametrize("error_before, error_now, expected", [
    (0.0002, -0.0001, "exit at e = 0"),  # crossed the target
    (0.0040, 0.0041, "turn back"),  # moving out again, fast
    (0.0040, 0.004000001, "rest switch"),  # inside the rest band
])
def test_a_switch_back_to_divergence_is_told_by_where_and_how_fast(error_before, error_now, expected):
    diverging = np.ones((TICKS, 3), bool)
    diverging[9, 1] = False
    error = np.full((TICKS, 3), 0.004)
    error[9, 1], error[10, 1] = error_before, error_now
    event = first_limiter_event(trace(**{"task.ee.diverging": diverging, "task.ee.error": error}), LIMITS, 0.0)
    assert event["kind"] == expected and event["task"] == "ee" and event["axis"] == 1


def test_an_entry_into_convergence_and_the_start_time():
    diverging = np.ones((TICKS, 3), bool)
    diverging[10:, 2] = False
    assert kind(trace(**{"task.ee.diverging": diverging})) == "entry to convergence"
    assert kind(trace(acting_at=3), start_s=0.01) == "demand", "acts before the start do not count"
    assert first_limiter_event(trace(acting_at=TICKS), LIMITS, 0.0) is None
    assert first_limiter_event(trace(acting_at=5), LIMITS, 0.0)["time_s"] == pytest.approx(0.005)
    assert set(EVENT_KINDS) >= {"demand", "saturation", "push", "exit at e = 0"}
