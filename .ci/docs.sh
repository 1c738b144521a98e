#!/usr/bin/env bash
# Build the user guide with warnings as errors (mkdocs --strict), then the validation evidence beside it
# (site/validation-evidence.md: the report's tables recomputed; add --gates / --bench CMD for the rest).
# Needs the docs extra; installed here when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
if ! "$PY" -c "import mkdocs, material, mkdocstrings_handlers.python" 2>/dev/null; then
  "$PY" -m pip install -q -e '.[docs]'
fi
export PYTHONPATH="$PWD/src${PYTHONPATH:+:$PYTHONPATH}"
export NO_MKDOCS_2_WARNING=1
SHIPCAST_CACHE=${SHIPCAST_CACHE:-$(mktemp -d)}
export SHIPCAST_CACHE
"$PY" -m mkdocs build --strict
"$PY" bench/make_validation_doc.py --out site/validation-evidence.md
echo "docs built in $PWD/site"
