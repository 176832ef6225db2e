"""The sweep engine on the default crank grid: wall time with 1 and 2 local workers and on a local
Ray cluster with 2 CPUs, as ratios to the 1-worker time measured in the same run, and the
speed-up of 2 local workers over 1, checking that every backend gives the same table.

The grid is the one ``agonist reproduce crank`` sweeps (crank.toml's [sweep]: 6 compositions x
2 nullspaces x 3 conditions x constraint off/on x 3 trials = 216 runs of 5 revolutions, about
12 min of CPU here, too long to time several times). By default the benchmark takes every
11th of its points, 20 runs that hold every value of every field (3-4 runs per composition,
6-7 per condition and per trial, 9-11 per nullspace and per constraint setting), so the mix of
short (fast) and long (standard, low-stiffness, constrained) runs is the grid's; ``--every 1``
times the whole grid.

The 1-worker run is ``run_sweep(workers=1)``: the points one after another in this process, with
BLAS and OpenMP on one thread as in each worker of a pool. It pays no pool start-up and no
pickling, so it is the stricter baseline (a pool of one would only add those costs). The
2-worker run is a pool of 2 persistent processes (forked when the engine finds it safe; the
start method is printed), its start-up included; the Ray run includes starting Ray.

The machine is shared: the local cases run in the order 1, 2, 2, 1 workers, so that a load that
drifts during the benchmark weighs on both alike. Each run prints the 1-minute load average at
its start (above 0, other work shared the 2 cores) and, for the local runs, the cores it got:
the CPU time of this process and its pool's workers over the wall time (1 and 2 on an idle
machine). Linux's scheduler shares the cores between sessions first (autogroups), so while
another session keeps the cores busy a local pool gets no more CPU than one worker does, and the
speed-up measured then says nothing of the engine. A case's time is the mean of its runs.

Run: python bench/bench_sweep.py [--every N] [--smoke] (--smoke: two points of two revolutions,
1 and 2 local workers once, no Ray). It ends with one JSON line,
{"ratios": {case: time / 1-worker time, ..., "speed-up of 2 local workers over 1": x}}."""

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from agonist.app import registry
from agonist.app.studies.paper002 import grid
from agonist.app.sweep import local_start_method

BASELINE, PARALLEL, RAY = "local, 1 worker", "local, 2 workers", "ray, 2 CPUs"
OPTIONS = {BASELINE: dict(workers=1), PARALLEL: dict(workers=2), RAY: dict(workers=2, backend="ray")}
ORDER = (BASELINE, PARALLEL, PARALLEL, BASELINE, RAY)
SPEED_UP = "speed-up of 2 local workers over 1"


def benchmark_points(every: int) -> list:
    """Every ``every``-th point of the default crank grid, in the grid's order."""
    return grid(registry.resolve("crank"))[::every]


def cpu_seconds() -> float:
    """CPU time [s] of this process and of its children that have ended (a local pool's workers,
    once the sweep has shut them down; not Ray's, which are the Ray daemons' children)."""
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def time_run(points: list, name: str) -> tuple:
    """``(wall time [s], table, the 1-minute load average at the start, cores used)`` of one
    sweep of ``points`` as case ``name``, into a fresh folder."""
    with tempfile.TemporaryDirectory() as folder:
        load, cpu_start = os.getloadavg()[0], cpu_seconds()
        start = time.perf_counter()
        table = registry.sweep_point("crank").sweep(points, Path(folder), progress=False, **OPTIONS[name])
        wall = time.perf_counter() - start
        return wall, table, load, (cpu_seconds() - cpu_start) / wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, default=11, metavar="N", help="time every N-th point of the grid")
    parser.add_argument("--smoke", action="store_true", help="two short points, once: that it runs, not its ratios")
    arguments = parser.parse_args()
    every = arguments.every
    points = benchmark_points(every)
    order = ORDER
    if arguments.smoke:
        points = [{**point, "run.revolutions": 2} for point in points[:2]]
        order = (BASELINE, PARALLEL)
    print(f"agonist sweep benchmark: {len(points)} crank runs (1 in {every} points of the default grid); "
          f"local workers start by: {local_start_method()}")
    print(f"{'run':<20} {'wall [s]':>9} {'load at start':>14} {'cores used':>11}  identical to the first run")
    seconds, reference = {name: [] for name in OPTIONS}, None
    for name in order:
        wall, table, load, cores = time_run(points, name)
        reference = table if reference is None else reference
        seconds[name].append(wall)
        cores_text = "n/a" if name == RAY else f"{cores:.2f}"
        print(f"{name:<20} {wall:9.2f} {load:14.2f} {cores_text:>11}  {table.equals(reference)}")
    mean = {name: statistics.mean(walls) for name, walls in seconds.items() if walls}
    ratios = {name: round(mean[name] / mean[BASELINE], 3) for name in mean}
    print(f"\n{'case':<20} {'mean wall [s]':>14} {'ratio':>7}   (ratio = time / ({BASELINE}))")
    for name in mean:
        print(f"{name:<20} {mean[name]:14.2f} {ratios[name]:7.2f}")
    pairs = ", ".join(f"{one / two:.2f}x" for one, two in zip(seconds[BASELINE], seconds[PARALLEL]))
    speed_up = mean[BASELINE] / mean[PARALLEL]
    print(f"{SPEED_UP}: {speed_up:.2f}x (run by run: {pairs})")
    print(json.dumps({"ratios": {**ratios, SPEED_UP: round(speed_up, 3)}}))


if __name__ == "__main__":
    main()
