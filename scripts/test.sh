#!/usr/bin/env bash
# Quick start, step 2: build (release preset) and run the whole test suite.
# Extra CMake arguments may be given in LANDSIGHT_CMAKE_ARGS (CI turns warnings into errors).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC2086
cmake --preset default ${LANDSIGHT_CMAKE_ARGS:-} >/dev/null
cmake --build --preset default
ctest --preset default -j "$(nproc)"
