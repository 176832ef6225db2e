"""agonist.sim.live.LiveLoop: the compiled loop run without an end gives the trace simulate()
gives on the same run (it is the same loop, chunked), keeps a ring of the last seconds in time
order, takes pushes, new periodic targets and calls between its chunks, and reports a failing
call in its future without stopping."""

import time

import numpy as np
import pytest

from agonist import sim
from agonist.errors import ConfigError
from agonist.sim.live import LiveLoop
from test_compiled_loop import Q0, RATE, arm_run, circle_run


def run_until(live: LiveLoop, ticks: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while live.ticks < ticks:
        assert live.error is None, live.error
        assert time.monotonic() < deadline, f"the loop made {live.ticks} of {ticks} ticks"
        time.sleep(0.005)


def periodic(schedule):
    return sim.TargetSchedule(schedule.task, periodic=True, **schedule.parts())


def test_the_live_loop_records_what_simulate_records_on_the_same_run():
    sensors = dict(position_noise=1e-5, velocity_noise=1e-3, delay=1, drop_rate=0.05, seed=3)
    reference = arm_run("compiled", sensors=sim.SensorModel(**sensors))
    world, controller, schedules = circle_run()
    live = LiveLoop(world, controller, RATE, Q0, sensors=sim.SensorModel(**sensors),
                    targets=[periodic(schedule) for schedule in schedules], history=2.0, chunk=7, paced=False)
    with live:
        run_until(live, len(reference))
        live.submit(lambda: None).result(timeout=10)  # a chunk boundary: no tick runs during the copy below
        trace = live.trace().result(timeout=10)
    first = trace["time"] <= reference["time"][-1] + 0.5 / RATE
    assert first.sum() == len(reference)
    for name in reference.columns:
        np.testing.assert_allclose(trace[name][first], reference[name], rtol=1e-12, atol=1e-12, err_msg=name)


def test_the_ring_keeps_the_last_seconds_in_time_order():
    world, controller, schedules = circle_run()
    with LiveLoop(world, controller, RATE, Q0, targets=[schedules[1], periodic(schedules[0])], history=0.3,
                  paced=False) as live:
        run_until(live, 1000)
        trace = live.trace().result(timeout=10)
    steps = np.diff(trace["time"])
    assert len(trace) == 300 and np.allclose(steps, 1.0 / RATE)
    assert trace.meta["first_tick"] == round(trace["time"][0] * RATE) >= 700


def test_a_push_acts_from_the_next_chunk_and_a_new_path_starts_at_its_first_row():
    world, controller, schedules = circle_run()
    ee = schedules[0].task
    still = [sim.TargetSchedule(ee, schedules[0].position[0], schedules[0].rotation), schedules[1]]
    with LiveLoop(world, controller, RATE, Q0, targets=still, history=5.0, paced=False) as live:
        run_until(live, 200)
        live.push("link4", [0.0, 30.0, 0.0], 0.05).result(timeout=10)
        pushed_by = live.ticks
        start = live.follow([periodic(schedules[0]), schedules[1]]).result(timeout=10)
        run_until(live, start + 500)
        trace = live.trace().result(timeout=10)
    tick = np.round(trace["time"] * RATE).astype(int)
    pushed = np.linalg.norm(trace["push_force"], axis=1)
    # 50 ticks from the chunk it was given at (one more where t_k rounds below the push's end)
    assert pushed[tick < 200].max() == 0.0 and pushed[tick > pushed_by + 51].max() == 0.0
    assert np.isclose(pushed.max(), 30.0) and np.count_nonzero(pushed) == pytest.approx(50, abs=1)
    moving = tick >= start
    target = trace["task.flange.target_position"][moving]
    row = tick[moving] - start
    np.testing.assert_allclose(target, schedules[0].position[row % len(schedules[0].position)], atol=1e-12)


def test_a_failing_call_lands_in_its_future_and_the_loop_goes_on():
    world, controller, schedules = circle_run()
    with LiveLoop(world, controller, RATE, Q0, targets=[schedules[1], periodic(schedules[0])], paced=False) as live:
        failed = live.submit(lambda: 1 / 0)
        with pytest.raises(ZeroDivisionError):
            failed.result(timeout=10)
        before = live.ticks
        run_until(live, before + 100)
        assert live.error is None and live.running


def test_bad_input_is_refused_with_the_field():
    world, controller, schedules = circle_run()
    with pytest.raises(ConfigError, match="periodic or of one row"):
        LiveLoop(world, controller, RATE, Q0, targets=schedules)
    with pytest.raises(ConfigError, match="chunk"):
        LiveLoop(world, controller, RATE, Q0, chunk=0)
    with pytest.raises(ConfigError, match="history"):
        LiveLoop(world, controller, RATE, Q0, history=-1.0)
    with pytest.raises(ConfigError, match="compiled"):
        LiveLoop(world, object(), RATE, Q0)
    live = LiveLoop(world, controller, RATE, Q0, targets=[schedules[1], periodic(schedules[0])])
    with pytest.raises(ConfigError, match="force"):
        live.push("link4", [1.0, 2.0], 0.1)
    with pytest.raises(ConfigError, match="duration"):
        live.push("link4", [1.0, 2.0, 3.0], 0.0)


def test_the_snapshots_energy_balance_is_the_traces():
    from agonist.app.analysis import energy_balance

    world, controller, schedules = circle_run()
    with LiveLoop(world, controller, RATE, Q0, targets=[schedules[1], periodic(schedules[0])], history=2.0,
                  paced=False) as live:
        run_until(live, 1500)
        live.submit(lambda: None).result(timeout=10)
        trace = live.trace().result(timeout=10)
        snapshots = list(live.snapshots)
    balance = energy_balance(trace, gravity_compensated=True)
    excess = balance.total - balance.bound  # what the loop injected, from the trace's first tick
    row_of = {round(t * RATE): row for row, t in enumerate(trace["time"])}
    shown = [(row_of[s.tick - 1], s.energy_balance) for s in snapshots if s.tick - 1 in row_of]
    rows, values = np.array([row for row, _ in shown]), np.array([value for _, value in shown])
    assert len(rows) > 50 and np.ptp(trace["energy_controller"]) > 1e-3  # the circle moves the storage
    # the injection the analysis finds on the trace, up to a constant (the balance's start)
    difference = values - excess[rows]
    assert np.ptp(difference) < 1e-9 + 1e-6 * np.abs(excess).max()
