#!/usr/bin/env bash
# Quick start, step 1: install what is missing, build, and run the main job on built-in
# sample data (a rendered flight over a procedural texture: lateral motion and a slow descent).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset default >/dev/null
cmake --build --preset default
sample="${LANDSIGHT_SAMPLE_DIR:-build/sample-flight}"
build/landsight sample "$sample"
build/landsight flow "$sample/frames" --log "$sample/log.csv" -o "$sample/flow.csv"
echo "per-frame roughness and divergence: $sample/flow.csv" >&2
head -n 6 "$sample/flow.csv"
build/landsight run "$sample/frames" --log "$sample/log.csv" -o "$sample/run"
echo "self-supervised loop, per-frame decisions: $sample/run/frames.csv" >&2
head -n 6 "$sample/run/frames.csv"
