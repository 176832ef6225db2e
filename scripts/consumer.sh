#!/usr/bin/env bash
# The installable C++ package: installs the `cpp` component of a build tree (headers, the
# agonist::core and agonist::model targets, the package config and version files, the MJCF
# models) into a fresh prefix, builds examples/consumer against it with find_package(agonist),
# runs its two programs and checks that they print what the same rungs print in the tree.
# Usage: scripts/consumer.sh TREE PYTHON
#   TREE    a configured and built CMake tree of this repository (the wheel's tree will do: its
#           C++ package is left out of the wheel and installed here by component), with
#           AGONIST_BUILD_EXAMPLES=ON
#   PYTHON  the Python whose cmeel prefix holds the Eigen and Pinocchio the tree was built with
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 2 ]; then
  echo "usage: $0 TREE PYTHON" >&2
  exit 2
fi
TREE=$1
PYTHON=$2
JOBS=${JOBS:-2}
# inside the tree, at the same place in every clone: the compiler cache (scripts/test.sh) then
# hits the consumer's objects too, where a new temporary folder per run missed them all
work=$(cd "$TREE" && pwd)/consumer-check
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
build=$work/build

# step NAME LOG COMMAND...: runs the command with its output in LOG (shown when it fails) and
# prints how long it took.
step() {
  local name=$1 log=$2 start stop
  shift 2
  start=$(date +%s.%N)
  if ! "$@" >"$log" 2>&1; then
    cat "$log" >&2
    echo "FAILED: $name" >&2
    exit 1
  fi
  stop=$(date +%s.%N)
  awk -v name="$name" -v start="$start" -v stop="$stop" 'BEGIN { printf "== %s: %.1f s\n", name, stop - start }'
}

dependencies=$("$PYTHON" -m cmeel cmake)
step "install the C++ package (component cpp) from $TREE" "$work/install.log" \
  cmake --install "$TREE" --component cpp --prefix "$prefix"
step "configure examples/consumer with find_package(agonist)" "$work/configure.log" \
  cmake -S examples/consumer -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix;$dependencies"
grep -- '-- agonist .* from' "$work/configure.log"
step "build examples/consumer" "$work/build.log" cmake --build "$build" --parallel "$JOBS"
for program in 02_fic_axis 04_nullspace_projection; do
  if ! diff -u --label "$program (in the tree)" --label "$program (against the installed package)" \
       <("$TREE/examples/$program") <("$build/$program"); then
    echo "FAILED: $program built against the installed package prints something else" >&2
    exit 1
  fi
  echo "== $program against the installed package: the same output as in the tree"
done
