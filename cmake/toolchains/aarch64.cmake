# Cross build for 64-bit ARM boards (AArch64, NEON always present). Tests run under qemu-aarch64.
# With the arm64 sysroot of `scripts/install-deps.sh --cross arm64`: the full build (CLI,
# landsight_bench, C API, OpenCL backend); without it, the core library and its tests.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(LANDSIGHT_TRIPLET aarch64-linux-gnu)
set(LANDSIGHT_DEB_ARCH arm64)
set(LANDSIGHT_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/sysroot.cmake)
