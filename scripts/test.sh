#!/usr/bin/env bash
# Runs every test: installs the package with its test requirements (and the headers that
# Pinocchio's CMake config asks for when the C++ tests build on the model layer), builds and runs the C++
# GoogleTest suite (ctest), builds the C++ example and checks that it prints exactly what the
# Python example prints, and runs pytest. Usage, from anywhere: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
JOBS=${JOBS:-2}

echo "== installing agonist with its test requirements"
"$PYTHON" -m pip install --quiet --disable-pip-version-check ".[test]" cmeel-eigen cmeel-urdfdom-headers

echo "== building the C++ tests, example and benchmark"
cmake -S . -B build/tests -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE="$(command -v "$PYTHON")" \
  -DAGONIST_BUILD_TESTS=ON -DAGONIST_BUILD_EXAMPLES=ON -DAGONIST_BUILD_BENCH=ON >/dev/null
cmake --build build/tests --parallel "$JOBS"

echo "== C++ tests (ctest)"
ctest --test-dir build/tests --output-on-failure --parallel "$JOBS"

echo "== examples: C++ and Python print the same trajectory"
diff <(build/tests/fic_mass) <("$PYTHON" examples/fic_mass.py)
echo "identical output"

echo "== examples: the figure-of-8 loop in C++ (no Python) and in Python give the same RMSE"
plan=$(mktemp)
python_rmse=$("$PYTHON" examples/figure8_plan.py --duration 2 --out "$plan")
cpp_output=$(build/tests/figure8_loop "$plan")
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
