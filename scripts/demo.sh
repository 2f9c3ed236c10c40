#!/usr/bin/env bash
# Quick start, step 1: install what is missing (and fetch the texture photographs), build, and
# run the main job on built-in data: `landsight demo` renders a flight over obstacles, learns the
# appearance model from the flow's roughness, then judges the hover by appearance alone.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset default >/dev/null
# Only the command itself: the tests and the benchmark are built by scripts/test.sh.
cmake --build --preset default --target landsight
build/landsight demo -o "${LANDSIGHT_DEMO_DIR:-build/demo}"
