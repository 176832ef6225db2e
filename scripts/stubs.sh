#!/usr/bin/env bash
# Writes the type stubs of the compiled modules, src/agonist/_core.pyi and _sim.pyi, with
# nanobind's stub generator from the agonist that Python imports (installed, or src/ on
# PYTHONPATH with the built modules copied in). Run it after a change to src/bindings/; the
# test suite compares the committed stubs with a fresh run (tests/test_stubs.py).
# Usage, from anywhere: bash scripts/stubs.sh [OUT_DIR]   (default: src/agonist)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
OUT=${1:-src/agonist}
for module in _core _sim; do
  "$PYTHON" -m nanobind.stubgen -q --include-private --pattern-file scripts/stubs.patterns \
    -m "agonist.$module" -o "$OUT/$module.pyi"
done
