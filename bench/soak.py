"""Soak: an hour of simulated time at 1 kHz on paper 000's figure-of-8 (hardware plant, the
sampled-data law, the antagonist rule), one period planned and repeated, the trace decimated.
It reports the growth of the process's resident memory from the end of the first tenth of the run
to its end, while the loop runs (the compiled loop allocates the whole trace at its start, so what
grows then is the loop's), beside the memory once the trace is handed to Python (which copies its
columns: 21 MiB for 36 000 rows, which a sample after the run had counted as growth), and the
drift of the end-effector RMSE (true state) from the first ten periods to the last ten, both as
ratios. CI runs it with --smoke (10 s simulated); the measuring run takes a few minutes. Run:
python bench/soak.py [--hours H] [--record-every N]"""

import argparse
import json
import threading
import time

import numpy as np

from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import plant_from
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.sim import TargetSchedule, simulate


def resident_bytes() -> int:
    """The process's resident set size [bytes] (Linux)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096


class MemorySampler(threading.Thread):
    """Samples the resident set size every `interval` seconds while the run goes on."""

    def __init__(self, interval: float = 0.5):
        super().__init__(daemon=True)
        self.interval, self.samples, self.running = interval, [], True

    def run(self) -> None:
        while self.running:
            self.sample()
            time.sleep(self.interval)

    def sample(self) -> None:
        """One sample now: (time [s], resident bytes)."""
        self.samples.append((time.perf_counter(), resident_bytes()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0, help="simulated time [h] (default 1)")
    parser.add_argument("--record-every", type=int, default=50, help="record every N ticks (default 50)")
    parser.add_argument("--smoke", action="store_true", help="10 s of simulated time: that it runs")
    args = parser.parse_args()
    if args.smoke:
        args.hours = 10.0 / 3600.0

    config = registry.resolve("figure8-hardware", {"run.periods": 2, "run.rules": ["antagonist"]})
    plant = plant_from(config["plant"])
    path = models.path(config["run"]["robot"])
    robot = Robot.from_mjcf(path)
    plan = arm_on_path.plan(config, robot)
    period = int(round(plan.period * plan.rate))
    last = slice(len(plan.times) - period, len(plan.times))
    ee, elbow, controller, _, _ = arm_on_path.build_controller(config, robot, "antagonist", plan, plant)
    ee_reference = plan.references[config["end_effector"]["frame"]]
    elbow_reference = plan.references[config["elbow"]["frame"]]
    targets = [TargetSchedule(ee, ee_reference.positions[last], plan.track.rotation, ee_reference.velocities[last, :3],
                              ee_reference.velocities[last, 3:], periodic=True),
               TargetSchedule(elbow, elbow_reference.positions[last], velocity=elbow_reference.velocities[last, :3],
                              periodic=True)]
    start = last.start
    q0 = plan.track.q[start]
    dq0 = (plan.track.q[start + 1] - plan.track.q[start - 1]) * plan.rate / 2
    world = plant.world(path, plan.rate)
    duration = args.hours * 3600.0
    sampler = MemorySampler()
    sampler.start()
    began = time.perf_counter()
    trace = simulate(world, controller, plan.rate, duration, q0, dq0, sensors=plant.sensors(config["run"]["seed"]),
                     targets=targets, record_every=args.record_every)
    ended = time.perf_counter()
    wall = ended - began
    sampler.running = False
    sampler.join()
    sampler.sample()  # once the trace is handed to Python (its columns copied into arrays)
    handed = sampler.samples[-1][1]

    # the growth while the loop runs; a run shorter than two intervals ends on the handed sample
    samples = np.array([rss for t, rss in sampler.samples[:-1] if began <= t <= ended])
    if len(samples) < 2:
        samples = np.append(samples, handed)
    early = samples[len(samples) // 10]
    growth = (samples[-1] - early) / early
    ticks = np.round(trace["time"] * plan.rate).astype(int)
    positions, _ = world.frame_poses(ee.frame, trace["q"])
    error = ee_reference.positions[last][ticks % period] - positions
    periods = ticks // period
    count = periods.max() + 1
    per_period = np.array([np.sqrt(np.mean(np.sum(error[periods == p] ** 2, axis=1))) for p in range(count)])
    first, final = per_period[:10].mean(), per_period[-10:].mean()
    drift = abs(final - first) / first
    print(f"agonist soak: {duration / 3600:g} h simulated at {plan.rate:g} Hz ({trace.meta['ticks_completed']} ticks, "
          f"{count} periods of {plan.period:g} s) in {wall:.0f} s wall, recorded every {args.record_every} ticks")
    print(f"resident memory: {early / 2**20:.1f} MiB after the first tenth, {samples[-1] / 2**20:.1f} MiB at the end "
          f"of the run (growth {100 * growth:+.2f} %, goal <= 1 %); {handed / 2**20:.1f} MiB once the trace is "
          f"handed to Python")
    print(f"end-effector RMSE (3-D, true state): first ten periods {first * 1e3:.3f} mm, last ten {final * 1e3:.3f} mm "
          f"(drift {100 * drift:.2f} %, goal <= 5 %); fault: {controller.fault_reason.name}")
    print(json.dumps({"ratios": {"rss growth (end / first tenth - 1)": round(float(growth), 5),
                                 "rmse drift (|last ten / first ten - 1|)": round(float(drift), 5)}}))


if __name__ == "__main__":
    main()
