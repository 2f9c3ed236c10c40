#!/usr/bin/env bash
# Runs landsight_bench on this board and writes results/<board>/bench.json (as produced by
# Google Benchmark, 7 repetitions with median aggregates) and results/<board>/table.md (the
# paper-shaped per-stage table, generated from the JSON by scripts/bench-table.py).
# It runs the benchmark with --sweeps: besides the default cases (7 repetitions of at least
# 0.5 s each), the scaling sweeps, the parallel streams and this machine's limits (3 repetitions
# of at least 0.05-0.2 s each, their own settings), for the roofline, throughput and scaling
# sections of table.md and its PNG plots (drawn next to the JSON when $PYTHON, python3 unless
# set, has matplotlib).
# The repetitions of all cases run in a random order (Google Benchmark's random interleaving),
# so that a busy spell of a shared machine slows a little of every case rather than all of a few:
# the ratios measured side by side (backend against backend, landsight against its peers) hold
# better than with each case's repetitions back to back.
# Usage: scripts/run-bench.sh BOARD [--frames DIR] [extra benchmark flags...]
# (--frames DIR: benchmark on the first two images of DIR, at their own size and resized to
# 320x240 and 640x480, instead of the built-in frames.)
set -euo pipefail
cd "$(dirname "$0")/.."
board="${1:?usage: scripts/run-bench.sh BOARD [benchmark flags...]}"
shift
out="results/$board"
mkdir -p "$out"
cmake --preset default >/dev/null
cmake --build --preset default --target landsight_bench
LANDSIGHT_BOARD="$board" build/bench/landsight_bench --sweeps \
  --benchmark_repetitions=7 --benchmark_min_time=0.5 --benchmark_enable_random_interleaving=true \
  --benchmark_out="$out/bench.json.tmp" --benchmark_out_format=json "$@"
mv "$out/bench.json.tmp" "$out/bench.json"
"${PYTHON:-python3}" scripts/bench-table.py "$out/bench.json" > "$out/table.md.tmp"
mv "$out/table.md.tmp" "$out/table.md"
cat "$out/table.md"
