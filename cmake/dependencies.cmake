# Finds the dependencies. The core needs only Eigen (and OpenCL for its backend); everything
# OpenCV-based is optional so that a board build needs nothing else.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# toml++ (header-only) reads presets: the presets library, the CLI, the bindings and the C API.
if(NOT CMAKE_CROSSCOMPILING)
  find_package(tomlplusplus QUIET)
endif()

# OpenCV: CLI, reference tests, benchmark peers. Not searched in cross builds (boards build
# and test the core alone).
set(LANDSIGHT_HAVE_OPENCV OFF)
if(NOT LANDSIGHT_WITH_OPENCV STREQUAL "OFF" AND NOT CMAKE_CROSSCOMPILING)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio video features2d)
  find_package(CLI11 QUIET CONFIG)
  if(OpenCV_FOUND AND CLI11_FOUND AND tomlplusplus_FOUND)
    set(LANDSIGHT_HAVE_OPENCV ON)
  endif()
endif()
if(LANDSIGHT_WITH_OPENCV STREQUAL "ON" AND NOT LANDSIGHT_HAVE_OPENCV)
  message(FATAL_ERROR "LANDSIGHT_WITH_OPENCV=ON but OpenCV, CLI11 or toml++ was not found "
                      "(run scripts/install-deps.sh)")
endif()

# Tests: the system GoogleTest, or its sources for cross builds.
if(LANDSIGHT_BUILD_TESTS)
  if(CMAKE_CROSSCOMPILING)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
    add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  else()
    find_package(GTest REQUIRED)
  endif()
  include(GoogleTest)
endif()

set(LANDSIGHT_HAVE_BENCHMARK OFF)
if(LANDSIGHT_BUILD_BENCH AND NOT CMAKE_CROSSCOMPILING)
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
