#!/usr/bin/env bash
# CI of one ARM preset (armhf or aarch64), everything under qemu-user:
#   1. the full cross build (library, CLI, landsight_bench, C API, tests) and its board bundle;
#   2. the tests under qemu (without the "slow" rendered-scene evaluation; see below);
#   3. the bundle, unpacked in a temporary folder and run there the way a board runs it, but with
#      qemu and only the cross compiler's C library (-L /usr/<triplet>): so every other library
#      must come from the bundle. `landsight --version` and `landsight backends` from it, then its
#      run-bench.sh with a tiny benchmark time: every case checks its output against the scalar
#      backend (or OpenCV) before timing, and scripts/check-bench-json.py fails the run on any
#      mismatch or when a stage has no case on neon. qemu's times mean nothing: not printed.
#      Then scripts/bench-table.py on the bench.json (the round trip's last step; output dropped).
# Needs scripts/install-deps.sh --cross armhf,arm64 (the target sysroots).
# Usage: scripts/ci-arm.sh [--core] armhf|aarch64 [extra cmake -D...]
#   --core: of the tests, only those labelled "core" (the stages, their ports, the pipelines,
#   threads, allocations, and the command's --version and backends): the OpenCV-reference,
#   synthetic-scene and CLI suites run natively in the host build, and under qemu they take
#   most of an hour per board on two cores, which CI cannot spend. The bundle check below still
#   runs the command and every benchmark case on the board's code.
# The rendered-scene evaluation (label "slow", one test of minutes natively) is left out under
# qemu: it exercises no ARM-specific code beyond what the core and CLI tests cover, and would take
# an hour emulated.
set -euo pipefail
cd "$(dirname "$0")/.."
labels=()
if [[ "${1:-}" == "--core" ]]; then labels=(-L core); shift; fi
preset="${1:?usage: scripts/ci-arm.sh [--core] armhf|aarch64}"
shift
case "$preset" in
  armhf) triplet=arm-linux-gnueabihf qemu=qemu-arm ;;
  aarch64) triplet=aarch64-linux-gnu qemu=qemu-aarch64 ;;
  *) echo "ci-arm: unknown preset '$preset'" >&2; exit 2 ;;
esac
t0=$SECONDS
lap() { echo "ci-arm $preset: $* ($((SECONDS - t0)) s)"; }

cmake --preset "$preset" -DLANDSIGHT_WITH_OPENCV=ON "$@" >/dev/null
if ((${#labels[@]})); then
  # Only what the core tests and the bundle need (the bundle builds the CLI and the benchmark).
  cmake --build --preset "$preset" --target landsight_core_tests landsight_thread_tests \
    landsight_alloc_tests bundle
else
  cmake --build --preset "$preset"
  cmake --build --preset "$preset" --target bundle
fi
lap "built"

# OpenCL in the aarch64 build: the ICD loader finds no platform under qemu (the host's ICDs are
# x86 libraries), so the opencl backend is unavailable there and its tests skip with that
# reason; LANDSIGHT_REQUIRE_BACKENDS names the backends whose skipping would be a failure.
# Left out besides the rendered-scene evaluation: LkOpenCv's two agreement sweeps, which compare
# the scalar LK with the *target's* OpenCV: Debian's arm64 OpenCV tracks a few points (6 of
# ~2000) differently by more than their 0.02 px bound; landsight's own ports are held bit-exact
# to scalar by the equivalence tests, which run.
LANDSIGHT_REQUIRE_BACKENDS=scalar,neon ctest --preset "$preset" -j "$(nproc)" "${labels[@]}" \
  -E '^LkOpenCv\.(AgreesAcrossWindowsLevelsAndResolutions|AgreesWithCalcOpticalFlowPyrLkOnRealFrames)$'
lap "tests under $qemu"

bundle="$(ls "build-$preset"/landsight-*-*.tar.gz)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
tar -C "$work" -xzf "$bundle"
dir="$(ls -d "$work"/landsight-*)"
runner="$qemu -L /usr/$triplet"
$runner "$dir/bin/landsight" --version | tee "$work/version.txt"
grep -q "^target: " "$work/version.txt"
$runner "$dir/bin/landsight" backends | tee "$work/backends.txt"
grep -Eq "^neon +yes +yes +fast,lk,fit,texton,segment" "$work/backends.txt"
board="qemu-$preset"
if ! LANDSIGHT_RUNNER="$runner" "$dir/run-bench.sh" "$board" --benchmark_min_time=0.001 \
     --benchmark_repetitions=1 >"$work/bench.log" 2>&1; then
  cat "$work/bench.log"
  exit 1
fi
python3 scripts/check-bench-json.py "$dir/results/$board/bench.json" --require scalar,neon
python3 scripts/bench-table.py "$dir/results/$board/bench.json" >"$work/table.md"
grep -q "board \`$board\`" "$work/table.md"
lap "bundle $(basename "$bundle") ($(du -h "$bundle" | cut -f1)): CLI and benchmark check under $qemu"
