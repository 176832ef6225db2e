#!/usr/bin/env bash
# Builds the documentation site into build/site with warnings as errors:
#   1. a copy of the Python sources with the committed .pyi stubs of the compiled modules
#      (scripts/stubs.sh writes them; tests/test_stubs.py keeps them fresh), for the Python
#      reference (mkdocstrings);
#   2. Doxygen's XML of include/agonist/, rendered into Markdown for the C++ reference;
#   3. mkdocs build --strict.
# Needs: doxygen (apt-get install doxygen) and the
# packages of docs/requirements.txt. Usage, from anywhere: bash scripts/docs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
OUT=build/docs

rm -rf "$OUT/python" "$OUT/doxygen" docs/api/cpp
mkdir -p "$OUT/python" "$OUT/doxygen"

echo "== the Python sources with the stubs of agonist._core and agonist._sim in $OUT/python"
cp -r src/agonist "$OUT/python/agonist"

echo "== the C++ reference: doxygen, then its XML as Markdown in docs/api/cpp"
doxygen Doxyfile
"$PYTHON" scripts/doxygen_markdown.py "$OUT/doxygen/xml" docs/api/cpp

echo "== mkdocs build --strict into build/site"
"$PYTHON" -m mkdocs build --strict --site-dir build/site
