#!/usr/bin/env bash
# CI: build the wheel, install it into a fresh virtual environment and run shipcast from an empty folder,
# far from the checkout, so that only what the wheel carries is found.
#   bash .ci/wheel.sh          the default case (`shipcast run`), the scenario list and the example plugin
#   bash .ci/wheel.sh --all    also every shipped scenario by name (short runs) and the shipped vessels
# PYTHON is the interpreter of the fresh venv (default python3); BUILD_PYTHON builds the wheel (default the
# checkout's .venv from .ci/install.sh, else a build venv of its own); WHEEL_VENV and WHEEL_WORK override the
# venv and the scratch folder (default: fresh temporary folders, removed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
PY=${PYTHON:-python3}
ALL=0; [ "${1:-}" = "--all" ] && ALL=1
WORK=${WHEEL_WORK:-$(mktemp -d)}
VENV=${WHEEL_VENV:-$WORK/venv}
[ -n "${WHEEL_WORK:-}" ] || trap 'rm -rf "$WORK"' EXIT

BPY=${BUILD_PYTHON:-}
if [ -z "$BPY" ]; then
  if [ -x .venv/bin/python ]; then BPY=.venv/bin/python; else "$PY" -m venv "$WORK/buildvenv"; BPY="$WORK/buildvenv/bin/python"; fi
fi
"$BPY" -c "import build" 2>/dev/null || "$BPY" -m pip install -q build
"$BPY" -m build --outdir "$WORK/dist" "$REPO" >"$WORK/build.log" 2>&1 || { tail -20 "$WORK/build.log"; exit 1; }
WHL=$(ls "$WORK"/dist/shipcast-*.whl)
echo "built $(basename "$WHL")"
# the wheel must carry the shipped files: a vessel, a scenario, a sweep, the example
for f in _data/models/dd963/dd963.toml _data/models/s175/s175.mat _data/scenarios/dd963_sry_ss5_model.toml \
         _data/sweeps/operability_example.toml _data/examples/my_estimator.py; do
  "$BPY" -c "import sys, zipfile; sys.exit('shipcast/$f' not in zipfile.ZipFile(sys.argv[1]).namelist())" "$WHL" \
    || { echo "the wheel lacks shipcast/$f"; exit 1; }
done

[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --force-reinstall --no-deps "$WHL"
"$VENV/bin/python" -m pip install -q "$WHL"

EMPTY="$WORK/empty"; rm -rf "$EMPTY"; mkdir -p "$EMPTY"; cd "$EMPTY"
export SHIPCAST_CACHE="$WORK/cache" MUJOCO_GL=${MUJOCO_GL:-egl}
unset SHIPCAST_MODELS PYTHONPATH
SC="$VENV/bin/shipcast"
where=$("$VENV/bin/python" -c "import shipcast.paths as p; print(p.models_dir())")
case "$where" in "$REPO"*) echo "the installed shipcast reads the checkout ($where)"; exit 1;; esac
echo "vessel data from $where"

echo "== shipcast run (the default case)"
"$SC" run --out run_default
"$SC" scenarios
echo "== the example plugin, copied from the installed package"
cp "$("$VENV/bin/python" -c "import shipcast.paths as p; print(p.examples_dir())")/my_estimator.py" .
"$SC" run --estimator my_estimator.py:Smoother --duration 300s --out run_example --no-figures
if [ "$ALL" = 1 ]; then
  for name in $("$SC" scenarios --json | "$VENV/bin/python" -c "import json, sys; print(*json.load(sys.stdin)['scenarios'])"); do
    # 600 s, or the scenario's own duration where its scoring window or an identification needs more
    echo "== shipcast run $name"
    if ! "$SC" run "$name" --duration 600s --out "run_$name" --no-figures >/dev/null 2>"run_$name.err"; then
      echo "   (600 s refused: $(tail -1 "run_$name.err" | cut -c1-160)...; its own duration)"
      "$SC" run "$name" --out "run_$name" --no-figures >/dev/null 2>"run_$name.err" || { tail -3 "run_$name.err"; exit 1; }
    fi
  done
  echo "== the shipped vessels"
  "$SC" vessel info "$("$VENV/bin/python" -c "import shipcast.paths as p; print(p.model_file('s175', 's175.mat'))")"
  "$SC" filter --group sway-roll-yaw --speed 15.5ft/s --heading 45deg --hs 10ft --wm 0.72 >/dev/null
  "$VENV/bin/python" -c "from shipcast.testbench.campaign.sweep import load_sweep; s = load_sweep('operability_example'); print('sweep', s.name, len(s.cases), 'cases')"
fi
echo "wheel check passed in ${SECONDS} s"
