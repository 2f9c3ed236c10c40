#!/usr/bin/env bash
# Installs, from Debian 12's packages, exactly what landsight's build, tests and
# benchmarks need. Idempotent: packages already present are not fetched again.
# Usage (as root): scripts/install-deps.sh [--no-cross]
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
for arg in "$@"; do
  case "$arg" in
    --no-cross) with_cross=0 ;;
    -h|--help) echo "usage: $0 [--no-cross]"; exit 0 ;;
    *) echo "install-deps: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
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

if [ "${#missing[@]}" -eq 0 ]; then
  fetch_textures
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
  exit 1
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >/dev/null
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fetch_textures
