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

echo "== Python tests (pytest)"
"$PYTHON" -m pytest -q tests
