#!/usr/bin/env bash
# Runs every test. One wheel is built, once: its CMake tree (build/tree) also builds the C++
# GoogleTest suite, the examples and the benchmark. The wheel is installed here with the app and
# the test tools and the linters; then ruff and mypy, ctest, the examples ladder (C++ and Python
# print the same results), the C++ package built against from outside the tree, the library
# alone in a fresh virtual environment, the documentation site (strict), and pytest with coverage
# (on two workers; the tests paced by a simulated robot's clock after them, alone). Each step is
# a function below, run in the order of STEPS at the end: a new step is a new function and a new
# entry there.
# Usage, from anywhere: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
JOBS=${JOBS:-2}

TREE=build/tree
DIST=build/dist
LIBRARY_VENV=build/venv-library-only
# the library's dependencies as wheels, kept between runs (pip's own cache keeps no downloads here)
WHEELHOUSE=${AGONIST_WHEELHOUSE:-${XDG_CACHE_HOME:-$HOME/.cache}/agonist/wheelhouse}
PIP=("$PYTHON" -m pip --disable-pip-version-check)
# compiles are cached between runs where ccache is installed (CMake reads the launcher from the
# environment): paths relative to the clone, so that a clone in another folder hits the same entries
if command -v ccache >/dev/null; then
  export CMAKE_CXX_COMPILER_LAUNCHER=ccache CMAKE_C_COMPILER_LAUNCHER=ccache CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true
fi
WHEEL=""

build_requirements() {
  echo "== the build requirements (the build runs in this environment, so that the tests link the same Pinocchio)"
  "${PIP[@]}" install --quiet scikit-build-core nanobind cmeel-eigen cmeel-urdfdom-headers "pin==4.1.0" "mujoco==4.1.0"
}

build_wheel() {
  echo "== building the agonist wheel once, in $TREE (with the C++ tests, examples and benchmark), into $DIST"
  rm -f "$DIST"/agonist-*.whl
  CMAKE_BUILD_PARALLEL_LEVEL=$JOBS "${PIP[@]}" wheel --quiet --no-build-isolation --no-deps -w "$DIST" . \
    -C build-dir="$TREE" -C cmake.define.AGONIST_BUILD_TESTS=ON -C cmake.define.AGONIST_BUILD_EXAMPLES=ON \
    -C cmake.define.AGONIST_BUILD_BENCH=ON
  WHEEL=$(ls "$DIST"/agonist-*.whl)
  echo "built $WHEEL"
}

install_wheel() {
  echo "== installing $WHEEL with the app, the arms, the test tools, the linters, the Franka loop's robot and the studio ([test,experiments,robots,ray,lint,franka,studio])"
  # example-robot-data is large: its wheel is downloaded once into the wheelhouse and installed from there
  if ! ls "$WHEELHOUSE"/example_robot_data-*.whl >/dev/null 2>&1; then
    "${PIP[@]}" download --quiet --no-deps --dest "$WHEELHOUSE" "example-robot-data>=4"
  fi
  "${PIP[@]}" install --quiet --find-links "$WHEELHOUSE" "$WHEEL[test,experiments,robots,ray,lint,franka,studio]"
  "${PIP[@]}" install --quiet --no-deps --force-reinstall "$WHEEL"  # this build, even at an installed version
}

cpp_tests() {
  echo "== C++ tests (ctest)"
  ctest --test-dir "$TREE" --output-on-failure --parallel "$JOBS"
}

examples() {
  echo "== examples: every rung of the ladder in C++ and Python prints the same (scripts/examples.sh)"
  bash scripts/examples.sh "$TREE" "$PYTHON"
}

cpp_package() {
  echo "== the installable C++ package: examples/consumer built against find_package(agonist) (scripts/consumer.sh)"
  JOBS=$JOBS bash scripts/consumer.sh "$TREE" "$PYTHON"
}

library_only() {
  echo "== the library alone: the wheel and its own dependencies in a fresh virtual environment ($LIBRARY_VENV)"
  local start=$SECONDS
  rm -rf "$LIBRARY_VENV"
  # a venv without system site packages; this environment's pip installs into it (no ensurepip)
  if ! { "${PIP[@]}" download --quiet -d "$WHEELHOUSE" "$WHEEL" && rm -f "$WHEELHOUSE"/agonist-*.whl &&
         "$PYTHON" -m venv --without-pip "$LIBRARY_VENV" &&
         "${PIP[@]}" --python "$LIBRARY_VENV"/bin/python install --quiet --no-index --find-links "$WHEELHOUSE" \
           "$WHEEL" &&
         "$LIBRARY_VENV"/bin/python tests/library_only.py; }; then
    echo "== FAILED: the library alone (the wheel in $LIBRARY_VENV, tests/library_only.py)" >&2
    return 1
  fi
  echo "the library-only install and check took $((SECONDS - start)) s"
}

lint() {
  echo "== lint: ruff over the Python sources, tests, benchmarks and examples; mypy over the library"
  "$PYTHON" -m ruff check src tests bench examples
  "$PYTHON" -m mypy
}

docs() {
  echo "== the documentation site: the sources with their stubs, Doxygen, mkdocs build --strict (scripts/docs.sh)"
  "${PIP[@]}" install --quiet -r docs/requirements.txt
  PYTHON=$PYTHON bash scripts/docs.sh
}

python_tests() {
  echo "== Python tests (pytest) on $JOBS workers, then the paced ones (a loop on franky-sim's clock) alone, with the coverage of the installed package"
  "$PYTHON" -m pytest -q tests -m "not paced" -n "$JOBS" --cov=agonist --cov-report=
  "$PYTHON" -m pytest -q tests -m paced --cov=agonist --cov-append --cov-report=term:skip-covered
}

STEPS=(build_requirements build_wheel install_wheel lint cpp_tests examples cpp_package library_only docs python_tests)
for step in "${STEPS[@]}"; do
  "$step"
done
