# Finds the dependencies. The core needs only Eigen (and OpenCL for its backend); everything
# OpenCV-based is optional so that a board build needs nothing else.
# Cross builds (cmake/toolchains/*.cmake) find the rest in the target sysroot that
# `scripts/install-deps.sh --cross <arch>` unpacks; without it they build the core alone.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(_ls_full_cross OFF)
if(CMAKE_CROSSCOMPILING AND LANDSIGHT_HAVE_SYSROOT)
  set(_ls_full_cross ON)
endif()
# toml++ reads presets: the presets library, the CLI, the bindings and the C API. (Debian builds
# it as a shared library, libtomlplusplus.so.3.)
if(NOT CMAKE_CROSSCOMPILING OR _ls_full_cross)
  find_package(tomlplusplus QUIET)
endif()

# OpenCV's modules as imported targets, from the sysroot. Debian ships OpenCVConfig.cmake only in
# libopencv-dev, which depends on every module (contrib, dnn, Qt highgui, ...): the sysroot holds
# the modules landsight uses, so they are found here, by name, like the config would.
function(landsight_find_cross_opencv)
  find_path(LANDSIGHT_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
  find_path(LANDSIGHT_OPENCV_ARCH_INCLUDE_DIR opencv2/cvconfig.h
            PATH_SUFFIXES ${CMAKE_LIBRARY_ARCHITECTURE}/opencv4 opencv4)
  if(NOT LANDSIGHT_OPENCV_INCLUDE_DIR OR NOT LANDSIGHT_OPENCV_ARCH_INCLUDE_DIR)
    return()
  endif()
  set(libs "")
  foreach(m IN ITEMS core imgproc imgcodecs videoio video features2d)
    find_library(LANDSIGHT_OPENCV_${m}_LIBRARY opencv_${m})
    if(NOT LANDSIGHT_OPENCV_${m}_LIBRARY)
      return()
    endif()
    if(NOT TARGET opencv_${m})
      add_library(opencv_${m} SHARED IMPORTED GLOBAL)
      set_target_properties(opencv_${m} PROPERTIES IMPORTED_LOCATION "${LANDSIGHT_OPENCV_${m}_LIBRARY}")
    endif()
    list(APPEND libs opencv_${m})
  endforeach()
  file(STRINGS "${LANDSIGHT_OPENCV_INCLUDE_DIR}/opencv2/core/version.hpp" _v
       REGEX "#define CV_VERSION_(MAJOR|MINOR|REVISION) ")
  string(REGEX REPLACE ".*MAJOR +([0-9]+).*MINOR +([0-9]+).*REVISION +([0-9]+).*" "\\1.\\2.\\3" _v "${_v}")
  set(OpenCV_FOUND ON PARENT_SCOPE)
  set(OpenCV_VERSION "${_v}" PARENT_SCOPE)
  set(OpenCV_LIBS ${libs} PARENT_SCOPE)
  set(OpenCV_INCLUDE_DIRS "${LANDSIGHT_OPENCV_INCLUDE_DIR}" "${LANDSIGHT_OPENCV_ARCH_INCLUDE_DIR}" PARENT_SCOPE)
endfunction()

# OpenCV: CLI, reference tests, benchmark peers.
set(LANDSIGHT_HAVE_OPENCV OFF)
if(NOT LANDSIGHT_WITH_OPENCV STREQUAL "OFF")
  if(NOT CMAKE_CROSSCOMPILING)
    find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio video features2d)
  elseif(_ls_full_cross)
    landsight_find_cross_opencv()
  endif()
  find_package(CLI11 QUIET CONFIG)
  if(OpenCV_FOUND AND CLI11_FOUND AND tomlplusplus_FOUND)
    set(LANDSIGHT_HAVE_OPENCV ON)
  endif()
endif()
if(LANDSIGHT_WITH_OPENCV STREQUAL "ON" AND NOT LANDSIGHT_HAVE_OPENCV)
  if(CMAKE_CROSSCOMPILING)
    message(FATAL_ERROR "LANDSIGHT_WITH_OPENCV=ON but OpenCV, CLI11 or toml++ was not found in the "
                        "target sysroot '${LANDSIGHT_SYSROOT}' (run scripts/install-deps.sh --cross armhf,arm64)")
  endif()
  message(FATAL_ERROR "LANDSIGHT_WITH_OPENCV=ON but OpenCV, CLI11 or toml++ was not found "
                      "(run scripts/install-deps.sh)")
endif()
if(CMAKE_CROSSCOMPILING AND NOT LANDSIGHT_HAVE_OPENCV)
  message(STATUS "landsight: core build only (no CLI, benchmark or C API): the target sysroot "
                 "'${LANDSIGHT_SYSROOT}' is absent or incomplete (scripts/install-deps.sh --cross armhf,arm64)")
endif()

# Tests: the system GoogleTest (the target's, in a cross build with a sysroot), or its sources
# for a cross build without one.
if(LANDSIGHT_BUILD_TESTS)
  if(CMAKE_CROSSCOMPILING AND NOT _ls_full_cross)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
    add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  else()
    find_package(GTest REQUIRED)
  endif()
  include(GoogleTest)
endif()

set(LANDSIGHT_HAVE_BENCHMARK OFF)
if(LANDSIGHT_BUILD_BENCH AND (NOT CMAKE_CROSSCOMPILING OR _ls_full_cross))
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND LANDSIGHT_HAVE_OPENCV)
    set(LANDSIGHT_HAVE_BENCHMARK ON)
  endif()
endif()

# faiss: only the benchmark's peer of exact segmentation (bench/bench_segment_faiss.cpp); never
# needed to build or test. Its package config does not look for the OpenMP it links, so that is
# found first.
set(LANDSIGHT_HAVE_FAISS OFF)
if(LANDSIGHT_HAVE_BENCHMARK AND NOT LANDSIGHT_WITH_FAISS STREQUAL "OFF")
  find_package(OpenMP QUIET COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    find_package(faiss CONFIG QUIET)
    if(TARGET faiss)
      set(LANDSIGHT_HAVE_FAISS ON)
    endif()
  endif()
endif()
if(LANDSIGHT_WITH_FAISS STREQUAL "ON" AND NOT LANDSIGHT_HAVE_FAISS)
  message(FATAL_ERROR "LANDSIGHT_WITH_FAISS=ON but faiss (with OpenMP) or the benchmark was not "
                      "found (libfaiss-dev, libbenchmark-dev: scripts/install-deps.sh)")
endif()
