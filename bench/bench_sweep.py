"""The sweep engine on a small crank grid (8 runs: standard condition, 2 compositions x 2 nullspace
dimensions x 2 trials, 2 revolutions each): wall time with 1 and 2 local workers, as the
speed-up ratio measured in the same run, and on a local Ray cluster with 2 CPUs (its start-up
included), checking that every backend gives identical numbers. Run: python bench/bench_sweep.py"""

import json
import tempfile
import time
from pathlib import Path

from agonist.sweep import expand, run_sweep


def main():
    points = expand({"case.composition": ["superposition", "identity"], "case.nullspace": [1, 4],
                     "case.trial": [0, 1]}, base={"case.condition": "standard", "run.revolutions": 2})
    timings, tables = {}, {}
    for name, options in (("local, 1 worker", dict(workers=1)), ("local, 2 workers", dict(workers=2)),
                          ("ray, 2 CPUs", dict(workers=2, backend="ray"))):
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            tables[name] = run_sweep("crank", points, Path(folder), progress=False, **options)
            timings[name] = time.perf_counter() - start
    reference = tables["local, 1 worker"]
    metrics = ["radial_rmse_mm", "mean_radius_mm"]
    print(f"agonist sweep benchmark: {len(points)} crank runs; ratio = time / (1 local worker)")
    print(f"{'backend':<20} {'wall [s]':>9} {'ratio':>7}  identical to 1 worker")
    for name, seconds in timings.items():
        same = tables[name][metrics].equals(reference[metrics])
        print(f"{name:<20} {seconds:9.2f} {seconds / timings['local, 1 worker']:7.2f}  {same}")
    print(f"speed-up of 2 local workers over 1: {timings['local, 1 worker'] / timings['local, 2 workers']:.2f}x")
    print(json.dumps({"ratios": {name: round(seconds / timings["local, 1 worker"], 3)
                                 for name, seconds in timings.items()}}))


if __name__ == "__main__":
    main()
