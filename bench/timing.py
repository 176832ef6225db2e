"""The measuring loop every Python benchmark shares: interleaved rounds, medians, and ratios to
the first case (the baseline measured in the same run, since this machine is shared and noisy)."""

import statistics
import sys
import timeit
from typing import NamedTuple

#: ``--smoke`` on a benchmark's command line: it runs once, briefly, to show that it still runs (CI
#: does this for every benchmark); its ratios then mean nothing.
SMOKE = "--smoke" in sys.argv[1:]


def scaled(full, smoke):
    """``full`` for a measuring run, ``smoke`` under ``--smoke``."""
    return smoke if SMOKE else full

#: Per unit: seconds to the unit, and the decimals printed.
UNITS = {"ns": (1e9, 1), "us": (1e6, 1), "s": (1.0, 3)}


class Report(NamedTuple):
    ratios: dict  #: name -> median / the baseline's median, for the closing JSON line
    medians: dict  #: name -> median time per call [the report's unit]


def report(title: str, cases: dict, rounds: int, calls: int = 1, unit: str = "us") -> Report:
    """Times each callable of ``cases`` (name -> callable; the first is the baseline) over
    ``rounds`` interleaved rounds of ``calls`` calls (one of one under ``--smoke``) and prints the
    median time per call [unit: ns, us or s] and its ratio."""
    scale, decimals = UNITS[unit]
    rounds, calls = scaled(rounds, 1), scaled(calls, 1)
    timings = {name: [] for name in cases}
    for _ in range(rounds):
        for name, call in cases.items():
            timings[name].append(timeit.timeit(call, number=calls) / calls * scale)
    medians = {name: statistics.median(values) for name, values in timings.items()}
    baseline = next(iter(medians.values()))
    print(f"{title}: median of {rounds} rounds of {calls} call{'s' if calls > 1 else ''}; ratio = time / baseline")
    width = max(len(name) for name in cases) + 2
    print(f"{'call':<{width}} {unit + '/call':>10} {'ratio':>8}")
    for name, value in medians.items():
        print(f"{name:<{width}} {value:10.{decimals}f} {value / baseline:8.2f}")
    return Report({name: round(value / baseline, 3) for name, value in medians.items()}, medians)
