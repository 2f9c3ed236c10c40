# Cross build for 32-bit ARM boards with NEON and hard float (Cortex-A9 class, as the paper's
# AR.Drone 2 / Bebop). Tests run under qemu-arm. With the armhf sysroot of
# `scripts/install-deps.sh --cross armhf`: the full build (CLI, landsight_bench, C API; no OpenCL);
# without it, the core library and its tests.
set(CMAKE_SYSTEM_PROCESSOR armv7-a)
set(LANDSIGHT_TRIPLET arm-linux-gnueabihf)
set(LANDSIGHT_DEB_ARCH armhf)
set(LANDSIGHT_QEMU qemu-arm)
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a9 -mfpu=neon -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a9 -mfpu=neon -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/sysroot.cmake)
