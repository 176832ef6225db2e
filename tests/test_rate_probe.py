"""The rate bound's 1-D probe (docs/theory.md, "The rate bound"): a 2 kg axis at 1 kHz with one
tick of delay behind a force-rate limit of 2000 N/s (1000 N m/s at a 0.5 m lever), driven by the
C++ FIC under the continuous rule with the hold. A profile whose demand stays within the limit
rides through a push and comes back; Table 1's end-effector profile widened to 67.5 mm, which
demands 4.5 times the limit, is caught in a limit cycle by the same push; without the limit it
rides through too (the limit, not the law, makes the cycle)."""

import numpy as np
import pytest

import agonist as ag
from agonist.design import force_rate_demand

MASS = 2.0  # [kg]
RATE = 1000.0  # [Hz]
LIMIT = 2000.0  # [N/s]
SUBSTEPS = 4


def probe(profile, push_n: float, limit=LIMIT, seconds=3.0):
    """(largest |x| [m], |x| at the end [m], share of ticks the limiter acted on) after a push of
    ``push_n`` [N] for 0.3 s from 0.5 s, the target at x = 0 (e = -x)."""
    period = 1.0 / RATE
    fic = ag.FractalImpedance([profile], rule="continuous", hold_period=period, delay_ticks=1, rest_band=1e-2)
    fic.configure(0, restart_rate=0.25 * LIMIT)
    x = v = command = 0.0
    history = [(0.0, 0.0), (0.0, 0.0)]  # the state at the start of ticks k - 1 and k: one tick of delay
    limited, largest = 0, 0.0
    ticks = int(seconds * RATE)
    for k in range(ticks):
        x_measured, v_measured = history[0]
        force = fic.update([-x_measured], [-v_measured], [v_measured])[0]
        step = force - command
        if limit is not None and abs(step) > limit * period:
            step, limited = np.copysign(limit * period, step), limited + 1
        command += step
        for j in range(SUBSTEPS):
            t = (k + j / SUBSTEPS) * period
            external = push_n if 0.5 <= t < 0.8 else 0.0
            v += (command + external) / MASS * period / SUBSTEPS
            x += v * period / SUBSTEPS
        history = [history[1], (x, v)]
        largest = max(largest, abs(x))
    return largest, abs(x), limited / ticks


SIZED = (5000.0, 0.005, 0.2, 60.0)  # K_0, x_0, x_b, F_max: within the limit on 2 kg
WIDENED = (5000.0, 0.005, 0.0675, 150.0)  # Table 1's end-effector, band widened for sampling


def test_the_two_profiles_demand_what_the_probe_assumes():
    assert force_rate_demand(ag.Sigmoid(*SIZED), MASS)[0] < LIMIT
    assert force_rate_demand(ag.Sigmoid(*WIDENED), MASS)[0] > 4 * LIMIT


@pytest.mark.parametrize("push_n", [20.0, 60.0, 90.0])
def test_a_profile_within_the_limit_rides_through_a_push(push_n):
    largest, final, share = probe(ag.Sigmoid(*SIZED), push_n)
    assert share < 0.02, f"the limiter acted on {100 * share:.1f} % of the ticks"
    assert final < 1e-3, f"not back: {1e3 * final:.2f} mm at the end"
    free_largest, _, _ = probe(ag.Sigmoid(*SIZED), push_n, limit=None)
    assert largest == pytest.approx(free_largest, rel=0.05), "the limit barely changes how far the push takes it"


def test_a_profile_beyond_the_limit_is_caught_in_a_limit_cycle_that_the_limit_makes():
    largest, final, share = probe(ag.Sigmoid(*WIDENED), 60.0)
    assert share > 0.3 and final > 0.01, (share, final)
    _, free_final, _ = probe(ag.Sigmoid(*WIDENED), 60.0, limit=None)
    assert free_final < 1e-3, "without the limit the same push rides through"
