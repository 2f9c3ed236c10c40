#!/usr/bin/env bash
# The Python module: a fresh virtual environment, `pip install .` (scikit-build-core builds the
# core, the presets and the module; ccache through CMAKE_CXX_COMPILER_LAUNCHER when set), the
# test requirements from PyPI, then pytest on python/tests against the CLI in build/ (the
# release build: cmake --build --preset default --target landsight).
# Usage: scripts/ci-python.sh [VENV_DIR] (default build/venv-python, recreated every run).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${1:-build/venv-python}"

# Debian's own python3 when its venv module is installed (python3-venv, with python3-dev for
# Python.h; scripts/install-deps.sh installs both): on a fresh Debian 12 that is the only
# python, and Debian's python3 without python3-venv cannot make a venv with pip in it.
# Elsewhere, whichever python3 is on PATH.
python=python3
if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import ensurepip, venv' 2>/dev/null; then
  python=/usr/bin/python3
fi
echo "ci-python: $($python --version) ($(command -v $python)), venv $venv"

rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
start=$SECONDS
# LANDSIGHT_CMAKE_ARGS as for scripts/test.sh (CI: -DLANDSIGHT_WERROR=ON); scikit-build-core
# passes CMAKE_ARGS to CMake.
CMAKE_ARGS="${LANDSIGHT_CMAKE_ARGS:-}" "$venv/bin/python" -m pip install -q .
echo "ci-python: pip install . took $((SECONDS - start)) s"
"$venv/bin/python" -m pip install -q pytest numpy opencv-python-headless

if [ ! -x build/landsight ]; then
  echo "ci-python: build/landsight is missing (cmake --preset default && cmake --build --preset default)" >&2
  exit 1
fi
# `import landsight` is the installed package: the sources are in python/landsight, which is
# not on the path. -rs lists every skipped test with its reason.
LANDSIGHT_CLI=build/landsight "$venv/bin/python" -m pytest -q -rs python/tests
