#!/bin/sh
# Runs landsight_bench on this board (from the unpacked bundle) and writes
# results/<board>/bench.json beside this script: Google Benchmark's JSON, 7 repetitions with
# median aggregates, the board's name in its context (landsight.board). Bring that folder back
# to the repository and run `python3 scripts/bench-table.py results/<board>/bench.json >
# results/<board>/table.md` there.
# Usage: ./run-bench.sh BOARD [--frames DIR] [benchmark flags...]
#   (later flags win: e.g. --benchmark_repetitions=3 --benchmark_filter=segment)
# The repetitions of all cases run in a random order (random interleaving), so that a busy spell
# of the board slows a little of every case rather than all of a few.
# The benchmark runs on the bundle's sample frames (frames/) unless --frames names others.
# LANDSIGHT_RUNNER, when set, is put before the binary (CI: an emulator, qemu-aarch64 -L ...).
# POSIX sh: boards often have busybox only.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
if [ $# -lt 1 ] || [ -z "$1" ]; then
  echo "usage: $0 BOARD [--frames DIR] [benchmark flags...]" >&2
  exit 2
fi
board="$1"
shift
case "$board" in
  */* | .*) echo "run-bench: the board name '$board' must be a plain folder name" >&2; exit 2 ;;
esac
own_frames=""
for a in "$@"; do
  case "$a" in --frames | --frames=*) own_frames=1 ;; esac
done
if [ -z "$own_frames" ] && [ -d "$here/frames" ]; then set -- "--frames=$here/frames" "$@"; fi
out="$here/results/$board"
mkdir -p "$out"
# shellcheck disable=SC2086  # LANDSIGHT_RUNNER is a command line
LANDSIGHT_BOARD="$board" ${LANDSIGHT_RUNNER:-} "$here/bin/landsight_bench" \
  --benchmark_repetitions=7 --benchmark_min_time=0.5 --benchmark_enable_random_interleaving=true \
  --benchmark_out="$out/bench.json.tmp" --benchmark_out_format=json "$@"
mv "$out/bench.json.tmp" "$out/bench.json"
echo "run-bench: wrote $out/bench.json"
