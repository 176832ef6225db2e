#!/usr/bin/env bash
# Runs every test. One CMake build tree (build/tree) builds the Python extension, the C++
# GoogleTest suite, the examples and the benchmark once, as the package is installed; then it
# runs ctest, checks that the C++ and Python examples print the same results, and runs pytest.
# Usage, from anywhere: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
JOBS=${JOBS:-2}

TREE=build/tree

echo "== the build requirements (the build runs in this environment, so that the tests link the same Pinocchio)"
"$PYTHON" -m pip install --quiet --disable-pip-version-check scikit-build-core nanobind cmeel-eigen \
  cmeel-urdfdom-headers "pin==4.1.0" "mujoco==4.1.0"

echo "== building and installing agonist, its C++ tests, examples and benchmark in $TREE"
CMAKE_BUILD_PARALLEL_LEVEL=$JOBS "$PYTHON" -m pip install --quiet --disable-pip-version-check --no-build-isolation \
  ".[test]" -C build-dir="$TREE" -C cmake.define.AGONIST_BUILD_TESTS=ON -C cmake.define.AGONIST_BUILD_EXAMPLES=ON \
  -C cmake.define.AGONIST_BUILD_BENCH=ON

echo "== C++ tests (ctest)"
ctest --test-dir "$TREE" --output-on-failure --parallel "$JOBS"

echo "== examples: C++ and Python print the same trajectory"
diff <("$TREE"/fic_mass) <("$PYTHON" examples/fic_mass.py)
echo "identical output"

echo "== examples: the figure-of-8 loop in C++ (no Python) and in Python give the same RMSE"
plan=$(mktemp)
python_rmse=$("$PYTHON" examples/figure8_plan.py --duration 2 --out "$plan")
cpp_output=$("$TREE"/figure8_loop "$plan")
rm -f "$plan"
echo "$cpp_output" | grep latency_us
"$PYTHON" - "$python_rmse" "$cpp_output" <<'EOF'
import sys

def rmse(output):
    rows = [line.split() for line in output.splitlines() if line.startswith("rmse_mm ")]
    return {row[1].split("=")[1]: [float(field.split("=")[1]) for field in row[2:]] for row in rows}

python, cpp = (rmse(output) for output in sys.argv[1:])
if not python or python.keys() != cpp.keys():
    sys.exit(f"the laws differ: Python {sorted(python)}, C++ {sorted(cpp)}")
worst = max(abs(a - b) for law in python for a, b in zip(python[law], cpp[law]))
print(f"largest RMSE difference {worst:.3g} mm over the laws {', '.join(python)} (tolerance 1e-6 mm)")
sys.exit(0 if worst <= 1e-6 else 1)
EOF

echo "== Python tests (pytest)"
"$PYTHON" -m pytest -q tests
