"""Every Python benchmark still runs: each once with ``--smoke`` (a few iterations, a short run),
ending with its one JSON line of ratios. Their ratios are measured by hand, never asserted."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"
SCRIPTS = sorted(path.name for path in BENCH.glob("*.py") if path.name != "timing.py")


@pytest.mark.parametrize("script", [pytest.param(name, marks=pytest.mark.paced) if name == "bench_franka.py" else name
                                    for name in SCRIPTS])
def test_the_benchmark_runs_and_ends_with_its_ratios(script):
    if script == "bench_franka.py":
        from extras import needed

        needed("pylibfranka")
        needed("franky_sim")
    search_path = os.pathsep.join(filter(None, [str(BENCH), os.environ.get("PYTHONPATH")]))
    environment = {**os.environ, "PYTHONPATH": search_path}
    done = subprocess.run([sys.executable, str(BENCH / script), "--smoke"], cwd=BENCH, env=environment,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    last = done.stdout.strip().splitlines()[-1]
    ratios = json.loads(last)["ratios"]
    assert ratios and all(isinstance(value, (int, float)) for value in ratios.values()), last
