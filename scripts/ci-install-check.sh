#!/usr/bin/env bash
# Checks the installed package from the outside: installs an already-configured build (default
# `build`, the release preset of scripts/test.sh) into a temporary prefix, then
#   1. compiles every installed header on its own against the prefix alone (no src/ header may
#      leak into the public interface),
#   2. configures, builds and runs examples/cmake-consumer with find_package(landsight),
#   3. compiles and links the same program with `pkg-config --cflags --libs landsight` and runs it.
# Any failure stops the script with a message and a non-zero exit.
# Usage: scripts/ci-install-check.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
fail() { echo "ci-install-check: FAILED: $*" >&2; exit 1; }
[ -f "$build/CMakeCache.txt" ] || fail "'$build' is not a configured build directory (run cmake --preset default)"

cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
[ -n "$cxx" ] || cxx=c++
work=$(mktemp -d "${TMPDIR:-/tmp}/landsight-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
warn=(-std=c++20 -Wall -Wextra -Wpedantic -Werror)

echo "--- install $build into a temporary prefix"
cmake --build "$build" --target landsight_core || fail "building the library"
cmake --install "$build" --prefix "$prefix" >/dev/null || fail "cmake --install"
for f in lib/liblandsight.a include/landsight/config.h include/landsight/fast.h \
         lib/cmake/landsight/landsightConfig.cmake lib/cmake/landsight/landsightConfigVersion.cmake \
         lib/cmake/landsight/landsightTargets.cmake lib/pkgconfig/landsight.pc; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done

export PKG_CONFIG_PATH="$prefix/lib/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
pkg-config --exists --print-errors landsight || fail "pkg-config does not find landsight.pc"
read -r -a pc_cflags <<<"$(pkg-config --cflags landsight)"
read -r -a pc_libs <<<"$(pkg-config --libs landsight)"

echo "--- every installed header compiles on its own"
headers=0
for h in "$prefix"/include/landsight/*.h; do
  name=landsight/$(basename "$h")
  echo "#include <$name>" | "$cxx" "${warn[@]}" "${pc_cflags[@]}" -fsyntax-only -x c++ - \
    || fail "$name does not compile on its own from the install prefix"
  headers=$((headers + 1))
done
echo "$headers headers"

echo "--- find_package(landsight) from examples/cmake-consumer"
cmake -S examples/cmake-consumer -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" >"$work/consumer.log" 2>&1 \
  || { cat "$work/consumer.log" >&2; fail "configuring the consumer"; }
grep 'landsight .*backends' "$work/consumer.log" || true
cmake --build "$work/consumer" || fail "building the consumer"
"$work/consumer/landsight_consumer" || fail "the consumer (CMake build) exited $?"

echo "--- pkg-config --cflags --libs landsight"
"$cxx" "${warn[@]}" -O2 "${pc_cflags[@]}" examples/cmake-consumer/main.cpp -o "$work/consumer-pc" "${pc_libs[@]}" \
  || fail "compiling and linking with pkg-config's flags"
"$work/consumer-pc" || fail "the consumer (pkg-config build) exited $?"

echo "ci-install-check: ok"
