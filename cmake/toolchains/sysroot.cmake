# Shared part of the ARM toolchain files: the Debian cross compiler's own C library
# (/usr/<triplet>, from the *-cross packages) for the core build, and, when present, the target
# sysroot that `scripts/install-deps.sh --cross <arch>` unpacks (OpenCV, Google Benchmark, toml++,
# GoogleTest and, on arm64, the OpenCL loader, with everything they link) for the full build:
# the CLI, landsight_bench, the C API and the tests of the CLI.
# Expects LANDSIGHT_TRIPLET (aarch64-linux-gnu) and LANDSIGHT_DEB_ARCH (arm64).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${LANDSIGHT_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${LANDSIGHT_TRIPLET}-g++)
# Libraries of the target live in lib/<triplet> (Debian multiarch layout).
set(CMAKE_LIBRARY_ARCHITECTURE ${LANDSIGHT_TRIPLET})

# Where the sysroot is: -DLANDSIGHT_SYSROOT=..., else $LANDSIGHT_SYSROOTS/<arch>, else the folder
# install-deps.sh uses. The toolchain file is read again by every try_compile: the environment
# carries the choice there.
if(NOT LANDSIGHT_SYSROOT)
  if(DEFINED ENV{LANDSIGHT_SYSROOT_${LANDSIGHT_DEB_ARCH}})
    set(LANDSIGHT_SYSROOT "$ENV{LANDSIGHT_SYSROOT_${LANDSIGHT_DEB_ARCH}}")
  elseif(DEFINED ENV{LANDSIGHT_SYSROOTS})
    set(LANDSIGHT_SYSROOT "$ENV{LANDSIGHT_SYSROOTS}/${LANDSIGHT_DEB_ARCH}")
  else()
    set(LANDSIGHT_SYSROOT "/opt/landsight/sysroot/${LANDSIGHT_DEB_ARCH}")
  endif()
endif()
set(ENV{LANDSIGHT_SYSROOT_${LANDSIGHT_DEB_ARCH}} "${LANDSIGHT_SYSROOT}")

set(CMAKE_FIND_ROOT_PATH /usr/${LANDSIGHT_TRIPLET})
set(_ls_emulator_root /usr/${LANDSIGHT_TRIPLET})
if(EXISTS "${LANDSIGHT_SYSROOT}/usr/lib/${LANDSIGHT_TRIPLET}")
  set(LANDSIGHT_HAVE_SYSROOT ON)
  list(PREPEND CMAKE_FIND_ROOT_PATH "${LANDSIGHT_SYSROOT}")
  # The compiler keeps its own C library and headers; the sysroot adds the libraries' headers and
  # the libraries. The linker resolves the libraries' own dependencies (GDAL behind imgcodecs,
  # ...) in the sysroot: in lib/<triplet>, and in usr/lib, where Debian's packages that are not
  # multiarch (GDAL's HDF4, OGDI, Armadillo) put theirs.
  set(_ls_lib "${LANDSIGHT_SYSROOT}/usr/lib/${LANDSIGHT_TRIPLET}")
  set(LANDSIGHT_SYSROOT_LIBRARY_DIRS
      "${_ls_lib}" "${LANDSIGHT_SYSROOT}/lib/${LANDSIGHT_TRIPLET}" "${LANDSIGHT_SYSROOT}/usr/lib")
  string(REPLACE ";" ":" _ls_dirs "${LANDSIGHT_SYSROOT_LIBRARY_DIRS}")
  set(_ls_link "-Wl,-rpath-link,${_ls_dirs}")
  set(CMAKE_EXE_LINKER_FLAGS_INIT "${_ls_link}")
  set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_ls_link}")
  # pkg-config (the install check's consumers) reads the target's .pc files only.
  set(ENV{PKG_CONFIG_LIBDIR} "${_ls_lib}/pkgconfig:${LANDSIGHT_SYSROOT}/usr/share/pkgconfig")
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${LANDSIGHT_SYSROOT}")
  set(_ls_emulator_root "${LANDSIGHT_SYSROOT}")
else()
  set(LANDSIGHT_HAVE_SYSROOT OFF)
  set(ENV{PKG_CONFIG_LIBDIR} "/usr/${LANDSIGHT_TRIPLET}/lib/pkgconfig")
endif()

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
# Eigen, CLI11 and nlohmann_json are header-only and architecture independent: the host's package
# configs do; the others are found in the sysroot first.
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# Tests run under qemu-user, with the sysroot as the target's root (its loader, glibc, libstdc++
# and libraries) when there is one.
set(CMAKE_CROSSCOMPILING_EMULATOR ${LANDSIGHT_QEMU};-L;${_ls_emulator_root})
