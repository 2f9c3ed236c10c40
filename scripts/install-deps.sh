#!/usr/bin/env bash
# Installs, from Debian 12's packages, exactly what landsight's build, tests and
# benchmarks need. Idempotent: packages already present are not fetched again.
# Usage (as root): scripts/install-deps.sh [--no-cross] [--cross armhf,arm64]
#   --no-cross         no ARM cross compilers and no qemu-user
#   --cross ARCHES     also the target libraries of the full ARM builds (CLI, benchmark, C API):
#                      one sysroot per Debian architecture, see cross_sysroot() below.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build ccache
  libeigen3-dev
  libgtest-dev googletest libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
  ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers pocl-opencl-icd clinfo
  libopencv-dev
  libfaiss-dev libopenblas0-pthread  # the benchmark's peer of exact segmentation, on an optimised BLAS (optional in the build; ~13 MB more to fetch)
  clang libclang-rt-14-dev
  python3-venv python3-dev
)
cross_packages=(
  g++-arm-linux-gnueabihf g++-aarch64-linux-gnu qemu-user
)

with_cross=1
sysroot_arches=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-cross) with_cross=0 ;;
    --cross|--cross=*)
      if [ "$1" = --cross ]; then list="${2:?install-deps: --cross needs a list (armhf,arm64)}"; shift
      else list="${1#--cross=}"; fi
      IFS=, read -r -a sysroot_arches <<<"$list"
      for a in "${sysroot_arches[@]}"; do
        case "$a" in armhf|arm64) ;; *) echo "install-deps: --cross: '$a' is not armhf or arm64" >&2; exit 2 ;; esac
      done ;;
    -h|--help) echo "usage: $0 [--no-cross] [--cross armhf,arm64]"; exit 0 ;;
    *) echo "install-deps: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
if [ "${#sysroot_arches[@]}" -gt 0 ] && [ "$with_cross" = 0 ]; then
  echo "install-deps: --cross needs the cross compilers (drop --no-cross)" >&2; exit 2
fi
if [ "$with_cross" = 1 ]; then packages+=("${cross_packages[@]}"); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The renderer's texture photographs (Debian packages downloaded, not installed; optional: the
# renderer falls back to procedural textures, and fetch-textures.sh says why it failed).
fetch_textures() {
  "$(dirname "${BASH_SOURCE[0]}")/fetch-textures.sh" || true
}

# The target libraries of a full ARM build, as a sysroot of Debian 12's packages of that
# architecture, unpacked (dpkg-deb -x) into $LANDSIGHT_SYSROOTS/<arch> (default
# /opt/landsight/sysroot/<arch>; cmake/toolchains/*.cmake look there).
# Why not `dpkg --add-architecture` and apt-get install: OpenCV's imgcodecs links GDAL and GDCM,
# whose Debian 12 packages (libgdal32, gdal-plugins, libgdcm-dev, libarmadillo11, ...) are not
# Multi-Arch: same, so the arm64 or armhf imgcodecs cannot be installed beside the host's OpenCV
# (apt removes libopencv-dev); and Multi-Arch: same packages must match the host's versions to the
# byte, so apt would also upgrade ~100 host packages. A private sysroot changes nothing on the host.
# The package list is resolved by apt itself against an empty package database of the target
# architecture (its own lists, cache and status under <sysroot>/.apt), so the sysroot holds the
# whole dependency closure (glibc, libstdc++ and all) and nothing else.
# Measured (deb.debian.org, 2 shared cores, --no-install-recommends): arm64 177 MB downloaded,
# 670 MB unpacked, 46-69 s; armhf 173 MB downloaded, 530 MB unpacked, 88 s. Without --cross
# none of it is downloaded.
cross_packages_for() {
  local arch="$1"
  local p=(
    libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-features2d-dev
    libopencv-video-dev libopencv-videoio-dev
    libbenchmark-dev libgtest-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  )
  # The aarch64 build has the OpenCL backend (an aarch64 board may have a GPU with an ICD).
  if [ "$arch" = arm64 ]; then p+=(ocl-icd-opencl-dev opencl-clhpp-headers); fi
  echo "${p[@]}"
}

cross_sysroot() {
  local arch="$1" root="${LANDSIGHT_SYSROOTS:-/opt/landsight/sysroot}/$1"
  local want
  # The stamp names the layout too (3: without the C library's headers, with the BLAS and
  # LAPACK links), so a change rebuilds.
  want="layout 3: $(cross_packages_for "$arch")"
  if [ -f "$root/.landsight-packages" ] && [ "$(cat "$root/.landsight-packages")" = "$want" ]; then
    return 0
  fi
  echo "install-deps: building the $arch sysroot in $root" >&2
  local t0=$SECONDS state="$root/.apt"
  rm -rf "$root"
  mkdir -p "$state/lists/partial" "$state/cache/archives/partial"
  : >"$state/status"
  local opts=(
    -o "APT::Architecture=$arch" -o "APT::Architectures=$arch"
    -o "Dir::State=$state" -o "Dir::State::Lists=$state/lists" -o "Dir::State::status=$state/status"
    -o "Dir::Cache=$state/cache" -o "Dir::Cache::archives=$state/cache/archives"
    -o Debug::NoLocking=1 -o APT::Sandbox::User=root
  )
  apt-get "${opts[@]}" update -qq >/dev/null
  local pkgs
  read -r -a pkgs <<<"$(cross_packages_for "$arch")"
  apt-get "${opts[@]}" install -y -qq --download-only --no-install-recommends "${pkgs[@]}" >/dev/null
  local bytes
  bytes=$(du -cb "$state/cache/archives/"*.deb | tail -1 | cut -f1)
  # The C library's and the compiler's development files come from the cross compiler
  # (/usr/<triplet>): a second copy of glibc's headers on the include path would mix two sets.
  # Their run-time libraries (libc6, libstdc++6, ...) stay: qemu runs the tests on them.
  for deb in "$state/cache/archives/"*.deb; do
    case "$(basename "$deb")" in
      libc6-dev_* | linux-libc-dev_* | libcrypt-dev_* | libnsl-dev_* | libtirpc-dev_* | \
        libstdc++-*-dev_* | libgcc-*-dev_*) continue ;;
    esac
    dpkg-deb -x "$deb" "$root"
  done
  # Absolute symbolic links (libfoo.so -> /lib/<triplet>/libfoo.so.1) would point into the
  # host: make them relative, inside the sysroot.
  find "$root" -type l -lname '/*' | while read -r link; do
    target="$(readlink "$link")"
    ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$root$target")" "$link"
  done
  # What the packages' maintainer scripts would have done: the BLAS and LAPACK alternatives
  # (libblas.so.3 -> blas/libblas.so.3), which OpenCV's core links.
  for alt in blas/libblas.so.3 lapack/liblapack.so.3; do
    for f in "$root"/usr/lib/*/"$alt"; do
      [ -e "$f" ] && ln -sfn "$alt" "$(dirname "$(dirname "$f")")/$(basename "$alt")"
    done
  done
  rm -rf "$state/cache/archives/"*.deb "$state/lists"
  echo "$want" >"$root/.landsight-packages"
  echo "install-deps: $arch sysroot: $((bytes / 1000000)) MB of packages, $((SECONDS - t0)) s" >&2
}

if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "install-deps: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
    exit 1
  fi
  echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
for arch in "${sysroot_arches[@]}"; do cross_sysroot "$arch"; done
fetch_textures
