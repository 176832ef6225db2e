"""The measuring loop every Python benchmark shares: interleaved rounds, medians, and ratios to
the first case (the baseline measured in the same run, since this machine is shared and noisy)."""

import statistics
import timeit


def report(title: str, cases: dict, rounds: int, calls: int, unit: str = "us") -> dict:
    """Times each callable of ``cases`` (name -> callable; the first is the baseline) over
    ``rounds`` interleaved rounds of ``calls`` calls, prints the median time and its ratio, and
    returns {name: ratio} for the benchmark's closing JSON line."""
    scale = {"ns": 1e9, "us": 1e6}[unit]
    timings = {name: [] for name in cases}
    for _ in range(rounds):
        for name, call in cases.items():
            timings[name].append(timeit.timeit(call, number=calls) / calls * scale)
    baseline = statistics.median(next(iter(timings.values())))
    print(f"{title}: median of {rounds} rounds of {calls} calls; ratio = time / baseline")
    width = max(len(name) for name in cases) + 2
    print(f"{'call':<{width}} {unit + '/call':>10} {'ratio':>8}")
    ratios = {}
    for name, values in timings.items():
        value = statistics.median(values)
        ratios[name] = round(value / baseline, 3)
        print(f"{name:<{width}} {value:10.1f} {value / baseline:8.2f}")
    return ratios
