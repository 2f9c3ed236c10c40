#!/usr/bin/env bash
# Builds the libFuzzer targets of the parsers (CMake preset `fuzz`: clang, ASan + UBSan), replays
# every saved crash input of fuzz/regressions/<name>/ once, then fuzzes each target for a bounded
# time from its seed corpus fuzz/corpus/<name>/ (on a temporary copy: the tree is not modified).
# Fails on any crash, sanitizer report, non-landsight exception, timeout or memory blow-up.
# Usage: scripts/ci-fuzz.sh [seconds per target, default 20] [target ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
shift || true

# Warnings are the gcc builds' gate; clang's own extra ones must not fail a crash search.
cmake --preset fuzz -DLANDSIGHT_WERROR=OFF >/dev/null
cmake --build --preset fuzz

targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then
  for exe in build-fuzz/fuzz/*_fuzzer; do
    [ -x "$exe" ] && targets+=("$(basename "$exe" _fuzzer)")
  done
fi
if [ "${#targets[@]}" -eq 0 ]; then
  echo "ci-fuzz: no fuzz targets were built" >&2
  exit 1
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# Leaks are reported by LeakSanitizer at exit as crashes too; a parser that throws must not leak.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
common=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -print_final_stats=1)

for name in "${targets[@]}"; do
  exe="build-fuzz/fuzz/${name}_fuzzer"
  [ -x "$exe" ] || { echo "ci-fuzz: no target '$name' ($exe)" >&2; exit 1; }
  regressions="fuzz/regressions/$name"
  if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
    echo "=== $name: replaying $(ls "$regressions" | wc -l) regression inputs"
    "$exe" "${common[@]}" "$regressions"/* 2>"$work/$name.replay.log" ||
      { tail -n 60 "$work/$name.replay.log" >&2; echo "ci-fuzz: $name failed on a regression input" >&2; exit 1; }
  fi
  echo "=== $name: fuzzing for $seconds s"
  mkdir -p "$work/$name/corpus" "$work/$name/artifacts"
  cp -r "fuzz/corpus/$name/." "$work/$name/corpus/"
  if ! "$exe" "${common[@]}" -max_total_time="$seconds" -artifact_prefix="$work/$name/artifacts/" \
      "$work/$name/corpus" 2>"$work/$name.log"; then
    tail -n 60 "$work/$name.log" >&2
    mkdir -p fuzz-artifacts
    cp "$work/$name/artifacts/"* fuzz-artifacts/ 2>/dev/null || true
    echo "ci-fuzz: $name crashed; the input is in fuzz-artifacts/ (add it to $regressions/)" >&2
    exit 1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$work/$name.log" | sed "s/^/  /"
done
echo "ci-fuzz: ${#targets[@]} targets, no crash"
