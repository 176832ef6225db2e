#!/usr/bin/env bash
# Runs the examples ladder (examples/README.md) in C++ and Python and fails loudly when the two
# languages disagree:
#   rungs 01-06  the C++ program and its Python twin print identical output (diff);
#   rung 07      the figure-of-8 replayed in C++ gives the RMSE lines the Python run printed,
#                to the printed precision (1e-9 mm);
#   rung 08      (Python) your own arm from a URDF (example-robot-data's Panda and UR5) moves its
#                hand with designed gains and no fault.
# Usage: scripts/examples.sh TREE PYTHON
#   TREE    a CMake build tree of this repository configured with AGONIST_BUILD_EXAMPLES=ON and
#           built (its examples are TREE/examples/NN_name)
#   PYTHON  a Python with agonist installed, with the reproduction app for rung 07
#           (pip install ".[experiments]")
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 2 ]; then
  echo "usage: $0 TREE PYTHON" >&2
  exit 2
fi
TREE=$1
PYTHON=$2
RUNGS=(01_profile 02_fic_axis 03_arm_superposition 04_nullspace_projection 05_force_feedback 06_faults)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Seconds since the epoch, with milliseconds.
now() { date +%s.%N; }
elapsed() { awk -v start="$1" -v stop="$2" 'BEGIN { printf "%.2f s", stop - start }'; }

require_binary() {
  if [ ! -x "$TREE/examples/$1" ]; then
    echo "FAILED: $TREE/examples/$1 is missing: configure $TREE with -DAGONIST_BUILD_EXAMPLES=ON and build it" >&2
    exit 1
  fi
}

failed=()
for rung in "${RUNGS[@]}"; do
  require_binary "$rung"
  start=$(now)
  "$TREE/examples/$rung" >"$work/$rung.cpp.txt"
  middle=$(now)
  "$PYTHON" "examples/$rung.py" >"$work/$rung.py.txt"
  stop=$(now)
  if diff -u --label "$rung.py" --label "$rung (C++)" "$work/$rung.py.txt" "$work/$rung.cpp.txt"; then
    echo "== $rung: C++ and Python print the same $(wc -l <"$work/$rung.cpp.txt") lines" \
         "(C++ $(elapsed "$start" "$middle"), Python $(elapsed "$middle" "$stop"))"
  else
    echo "FAILED: $rung: the C++ and Python outputs above differ" >&2
    failed+=("$rung")
  fi
done

rung=07_figure8_replay
require_binary "$rung"
start=$(now)
"$PYTHON" "examples/$rung.py" --duration 2 --out "$work/plan.bin" >"$work/$rung.py.txt"
middle=$(now)
"$TREE/examples/$rung" "$work/plan.bin" >"$work/$rung.cpp.txt"
stop=$(now)
grep '^rmse_mm ' "$work/$rung.py.txt" >"$work/$rung.py.rmse"
grep '^rmse_mm ' "$work/$rung.cpp.txt" >"$work/$rung.cpp.rmse"
grep -E '^(latency_us|output_stage) ' "$work/$rung.cpp.txt" || true
if [ -s "$work/$rung.py.rmse" ] &&
   diff -u --label "$rung.py" --label "$rung (C++)" "$work/$rung.py.rmse" "$work/$rung.cpp.rmse"; then
  echo "== $rung: the C++ replay prints the RMSE lines of the Python run," \
       "$(wc -l <"$work/$rung.py.rmse") laws (Python $(elapsed "$start" "$middle"), C++ $(elapsed "$middle" "$stop"))"
else
  echo "FAILED: $rung: the RMSE lines differ (or the Python run printed none)" >&2
  failed+=("$rung")
fi

rung=08_your_arm
for arm in panda ur5; do
  start=$(now)
  file=$("$PYTHON" -c "from agonist import models; print(models.resolve('$arm'))")
  "$PYTHON" "examples/$rung.py" "$file" >"$work/$rung.$arm.txt"
  stop=$(now)
  if grep -q '^final error .*fault none, .*all finite True$' "$work/$rung.$arm.txt"; then
    echo "== $rung ($arm): $(tail -n 1 "$work/$rung.$arm.txt") (Python $(elapsed "$start" "$stop"))"
  else
    cat "$work/$rung.$arm.txt"
    echo "FAILED: $rung ($arm): the move latched a fault or gave a non-finite torque" >&2
    failed+=("$rung ($arm)")
  fi
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "FAILED: ${#failed[@]} rung(s) of the examples ladder: ${failed[*]}" >&2
  exit 1
fi
echo "== the examples ladder: every rung agrees in C++ and Python, and rung 08 moves both arms"
