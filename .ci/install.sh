#!/usr/bin/env bash
# Set up shipcast on a fresh Debian machine: system libraries for headless (EGL) rendering,
# a virtual environment in .venv, and shipcast installed editable with its test extra.
set -euo pipefail
cd "$(dirname "$0")/.."

# Mesa's EGL (MuJoCo offscreen rendering with MUJOCO_GL=egl on CPU machines)
APT_PKGS="libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libglib2.0-0"
if command -v apt-get >/dev/null 2>&1 && ! dpkg -s $APT_PKGS >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends $APT_PKGS
fi

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e '.[test]'
echo "shipcast installed in $(pwd)/.venv"
