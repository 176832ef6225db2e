"""The sweep engine on the default crank grid: wall time with 1 and 2 local workers and on a local
Ray cluster with 2 CPUs, as ratios to the 1-worker time measured in the same run, and the
speed-up of 2 local workers over 1, checking that every backend gives the same table.

The grid is the one ``agonist reproduce crank`` sweeps (crank.toml's [sweep]: 6 compositions x
2 nullspaces x 3 conditions x constraint off/on x 3 trials = 216 runs of 5 revolutions, about
15 min on one core here, too long to time three times). By default the benchmark takes every
7th of its points, 31 runs that hold every value of every field (5-6 runs per composition,
10-11 per condition and per trial, 15-16 per nullspace and per constraint setting), so the mix
of short (fast) and long (standard, low-stiffness, constrained) runs is the grid's;
``--every 1`` times the whole grid.

The 1-worker run is ``run_sweep(workers=1)``: the points one after another in this process, with
BLAS and OpenMP on one thread as in each worker of a pool. It pays no pool start-up and no
pickling, so it is the stricter baseline (a pool of one would only add those costs). The
2-worker run is a pool of 2 persistent processes (forked when the engine finds it safe; the
start method is printed), its start-up included; the Ray run includes starting Ray.

Run: python bench/bench_sweep.py [--every N]. It ends with one JSON line,
{"ratios": {case: time / 1-worker time, ..., "speed-up of 2 local workers over 1": x}}."""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from agonist.experiments import registry
from agonist.experiments.paper002 import grid
from agonist.sweep import local_start_method, run_sweep

BASELINE = "local, 1 worker"
CASES = {BASELINE: dict(workers=1), "local, 2 workers": dict(workers=2), "ray, 2 CPUs": dict(workers=2, backend="ray")}
SPEED_UP = "speed-up of 2 local workers over 1"


def benchmark_points(every: int) -> list:
    """Every ``every``-th point of the default crank grid, in the grid's order."""
    return grid(registry.resolve("crank"))[::every]


def time_case(points: list, options: dict) -> tuple:
    """``(wall time [s], table, the machine's 1-minute load average when it started)`` of one
    sweep of ``points`` into a fresh folder (a load above 0 means other work shared the 2 cores)."""
    with tempfile.TemporaryDirectory() as folder:
        load = os.getloadavg()[0]
        start = time.perf_counter()
        table = run_sweep("crank", points, Path(folder), progress=False, **options)
        return time.perf_counter() - start, table, load


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, default=7, metavar="N", help="time every N-th point of the grid")
    every = parser.parse_args().every
    points = benchmark_points(every)
    timings, tables, loads = {}, {}, {}
    for name, options in CASES.items():
        if name == "local, 2 workers":
            print(f"local workers start by: {local_start_method()}")
        timings[name], tables[name], loads[name] = time_case(points, options)
    print(f"agonist sweep benchmark: {len(points)} crank runs (1 in {every} points of the default grid); "
          f"ratio = time / ({BASELINE})")
    print(f"{'backend':<20} {'wall [s]':>9} {'ratio':>7} {'load at start':>14}  identical to 1 worker")
    for name, seconds in timings.items():
        same = tables[name].equals(tables[BASELINE])
        print(f"{name:<20} {seconds:9.2f} {seconds / timings[BASELINE]:7.2f} {loads[name]:14.2f}  {same}")
    speed_up = timings[BASELINE] / timings["local, 2 workers"]
    print(f"{SPEED_UP}: {speed_up:.2f}x")
    ratios = {name: round(seconds / timings[BASELINE], 3) for name, seconds in timings.items()}
    print(json.dumps({"ratios": {**ratios, SPEED_UP: round(speed_up, 3)}}))


if __name__ == "__main__":
    main()
