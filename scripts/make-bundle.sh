#!/usr/bin/env bash
# Makes the board bundle of a cross build (the `bundle` target of the armhf and aarch64 presets):
#   landsight-<version>-<board>/
#     bin/landsight, bin/landsight_bench   (RPATH $ORIGIN/../lib)
#     lib/                                 every shared library they need beyond the board's glibc
#                                          and libstdc++/libgcc_s, from the target's library folders
#     frames/                              the benchmark's sample frame pair (when the build had it)
#     run-bench.sh                         runs the benchmark, writes results/<board>/bench.json
#     BOARD.txt                            what the bundle assumes of the board
# as landsight-<version>-<board>.tar.gz. Libraries are resolved the way the board's loader would:
# DT_NEEDED names, recursively, looked up in the given folders (the sysroot's lib/<triplet>).
# Usage: make-bundle.sh OUT.tar.gz NAME BOARD LIBDIRS(:-separated) FRAMES(:-separated or "")
#                       RUN_BENCH_SCRIPT BINARY...
set -euo pipefail
out="$1" name="$2" board="$3" libdirs="$4" frames="$5" script="$6"
shift 6
[ $# -gt 0 ] || { echo "make-bundle: no binaries" >&2; exit 2; }

# The board's own: glibc (every library of the glibc package) and the compiler's run-time.
provided_by_board() {
  case "$1" in
    ld-linux*.so.* | libc.so.6 | libm.so.6 | libmvec.so.1 | libpthread.so.0 | libdl.so.2 | \
      librt.so.1 | libresolv.so.2 | libutil.so.1 | libanl.so.1 | libBrokenLocale.so.1 | \
      libnss_*.so.* | libthread_db.so.1 | libc_malloc_debug.so.0 | \
      libstdc++.so.6 | libgcc_s.so.1 | libatomic.so.1) return 0 ;;
  esac
  return 1
}

needed() { readelf -d "$1" | sed -n 's/.*(NEEDED).*Shared library: \[\(.*\)\]/\1/p'; }

find_lib() {
  local IFS=: d
  for d in $libdirs; do
    if [ -e "$d/$1" ]; then echo "$d/$1"; return 0; fi
  done
  return 1
}

stage="$(dirname "$out")/$name"
rm -rf "$stage"
mkdir -p "$stage/bin" "$stage/lib"
queue=()
for b in "$@"; do
  cp "$b" "$stage/bin/"
  queue+=("$b")
done
declare -A seen=()
while [ "${#queue[@]}" -gt 0 ]; do
  f="${queue[0]}"
  queue=("${queue[@]:1}")
  for n in $(needed "$f"); do
    if provided_by_board "$n" || [ -n "${seen[$n]:-}" ]; then continue; fi
    seen[$n]=1
    if ! p="$(find_lib "$n")"; then
      echo "make-bundle: '$n' (needed by $(basename "$f")) is in none of $libdirs" >&2
      exit 1
    fi
    cp -L "$p" "$stage/lib/$n"
    queue+=("$p")
  done
done

if [ -n "$frames" ]; then
  mkdir -p "$stage/frames"
  IFS=: read -r -a frame_files <<<"$frames"
  cp "${frame_files[@]}" "$stage/frames/"
fi
cp "$script" "$stage/run-bench.sh"
chmod +x "$stage/run-bench.sh"

# What the board must have: the newest symbol versions of glibc and libstdc++ that any file uses.
max_version() {
  for f in "$stage"/bin/* "$stage"/lib/*; do readelf -V --wide "$f"; done |
    grep -o "Name: $1_[0-9.]*" | sed "s/Name: $1_//" | sort -V | tail -1
}
glibc="$(max_version GLIBC)"
glibcxx="$(max_version GLIBCXX)"
machine="$(readelf -h "$stage/bin/$(basename "$1")" | sed -n 's/.*Machine: *//p')"
cat >"$stage/BOARD.txt" <<EOF
landsight bundle $name ($machine)
Needs on the board: Linux, glibc >= $glibc, libstdc++ with GLIBCXX_$glibcxx (GCC 12's or newer),
libgcc_s. Everything else is in lib/ (${#seen[@]} libraries from Debian 12 $board
packages; bin/ finds them through its RPATH \$ORIGIN/../lib, wherever the folder is unpacked).
OpenCL (aarch64): the board's ICD (/etc/OpenCL/vendors) is used; without one, the opencl backend
is listed as unavailable and its benchmarks are not registered.
Run: ./run-bench.sh BOARD-NAME  ->  results/BOARD-NAME/bench.json (copy it back, then on the
host: python3 scripts/bench-table.py results/BOARD-NAME/bench.json > results/BOARD-NAME/table.md)
EOF

tar -C "$(dirname "$stage")" -czf "$out.tmp" "$name"
mv "$out.tmp" "$out"
rm -rf "$stage"
echo "make-bundle: $out ($(du -h "$out" | cut -f1); ${#seen[@]} libraries; glibc >= $glibc, GLIBCXX_$glibcxx)"
