"""A 10 s figure-of-8 at 1 kHz on the LWR 4+ with the two-task superposition of paper 000 (the
whole loop: sensors, controller, zero-order hold over 4 physics steps, recording), as a ratio
to stepping the same MuJoCo model as long with no controller, one mj_step(m, d, 4) per tick, in
the same run.
The references (postural optimisation) are computed once before and not timed. Run:
python bench/bench_sim.py (--smoke: 0.2 s, once)"""

import json

import mujoco

from agonist.app import registry
from agonist.app.harness.arm_on_path import plan, simulate_rule
from agonist.app.harness.plant_law import plant_from
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.sim import World
from timing import report, scaled

ROUNDS = 3
#: Simulated time [s] (under --smoke: a fifth of a second).
SECONDS = scaled(10.0, 0.2)


def main():
    config = registry.resolve("figure8", {"run.duration_s": SECONDS, "run.rules": ["antagonist"]})
    references = plan(config, Robot.from_mjcf(models.path("kuka_lwr4")))
    _, timestep = plant_from(config["plant"]).timing(references.rate)
    world = World(models.path("kuka_lwr4"), timestep=timestep)
    per_tick = round(1.0 / (references.rate * timestep))
    ticks = len(references.times)
    baseline_name = f"baseline: mj_step(m, d, {per_tick}) x {ticks}, no controller"

    def bare_stepping():
        mujoco.mj_resetData(world.model, world.data)
        for _ in range(ticks):
            mujoco.mj_step(world.model, world.data, per_tick)

    def full_loop():
        simulate_rule(config, references, "antagonist")

    cases = {baseline_name: bare_stepping, "figure-of-8 loop, two-task superposition": full_loop}
    title = f"agonist simulation benchmark: {SECONDS:g} s simulated at 1 kHz ({ticks * per_tick} physics steps)"
    ratios = report(title, cases, ROUNDS, unit="s").ratios
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
