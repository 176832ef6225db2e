#!/usr/bin/env bash
# Rewrites every results page of the documentation site (docs/results/NAME.md and its figures)
# by running each experiment of the registry with its packaged configuration and `--docs`.
# Takes about 15 min on 2 cores (crank is most of it). Not run by CI: the pages are committed.
# Usage, from anywhere: bash scripts/docs_results.sh [NAME ...]   (default: every experiment)
set -euo pipefail
cd "$(dirname "$0")/.."
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  mapfile -t names < <(agonist list | awk '{print $1}')
fi
for name in "${names[@]}"; do
  echo "== $name"
  agonist reproduce "$name" --no-progress --force --docs docs/results > /dev/null
done
