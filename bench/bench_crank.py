"""Paper 002's crank at its 200 Hz on the iiwa 7, the hand on the radial spring-damper (the whole
loop: sensors with noise, the superposition, the zero-order hold over 4 physics steps with the
constraint's force refreshed at each, recording), as a ratio to stepping the same MuJoCo world
as long with no controller, one mj_step(m, d, 4) per tick, in the same run; beside it the same
run in the Python loop (a before_tick callable keeps it there), which the crank took before its
constraint was C++. Each case's world and controller are built before it is timed. Run:
python bench/bench_crank.py (--smoke: one short round)"""

import json

import mujoco

from agonist.app import registry
from agonist.app.studies import paper002
from agonist.sim import simulate
from timing import SMOKE, report, scaled

ROUNDS = 3
#: Revolutions of the crank (its minimum under --smoke); 13 s each.
REVOLUTIONS = scaled(4, 2)


def crank_setups(rounds: int) -> list:
    config = registry.resolve("crank", {"run.revolutions": REVOLUTIONS, "case.composition": "superposition",
                                        "case.constrained": True, "case.condition": "fast" if SMOKE else "standard"})
    return [paper002.crank_setup(config) for _ in range(rounds)]


def timed_run(setups: list, loop: str):
    """A callable that simulates the next of ``setups`` in the loop named."""
    def run():
        setup = setups.pop()
        if loop == "compiled":
            trace = setup.simulate()
        else:
            trace = simulate(setup.world, setup.controller, setup.rate, setup.duration, setup.start,
                             sensors=setup.sensors, before_tick=setup.circle)
        assert trace.meta["loop"] == loop
    return run


def main():
    rounds = scaled(ROUNDS, 1)
    setups, python_setups = crank_setups(rounds), crank_setups(rounds)
    world = setups[0].world
    steps = round(1.0 / (setups[0].rate * world.timestep))
    ticks = round(setups[0].duration * setups[0].rate)
    baseline_name = f"baseline: mj_step(m, d, {steps}) x {ticks}, the crank's world, no controller"

    def bare_stepping():
        mujoco.mj_resetData(world.model, world.data)
        for _ in range(ticks):
            mujoco.mj_step(world.model, world.data, steps)

    cases = {baseline_name: bare_stepping, "crank loop, constrained, superposition": timed_run(setups, "compiled"),
             "the same in the Python loop": timed_run(python_setups, "python")}
    title = f"agonist crank benchmark: {REVOLUTIONS} revolutions at 200 Hz ({ticks * steps} physics steps)"
    ratios = report(title, cases, rounds, unit="s").ratios
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
