cmake_minimum_required(VERSION 3.25)
project(landsight VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options. AUTO = on when the toolchain/dependency is there; ON = fail if it is not.
set(LANDSIGHT_WITH_SIMD AUTO CACHE STRING "Build the SIMD backends (sse41/avx2/avx512 on x86, neon on ARM): AUTO, ON, OFF")
set(LANDSIGHT_WITH_OPENCL AUTO CACHE STRING "Build the OpenCL backend: AUTO, ON, OFF")
set(LANDSIGHT_DEFAULT_BACKEND auto CACHE STRING
    "Backend of every stage when neither --backend nor LANDSIGHT_BACKEND names one: auto (per stage, the fastest port on the machine), scalar, sse41, avx2, avx512, neon or opencl")
set(LANDSIGHT_WITH_OPENCV AUTO CACHE STRING "Build the CLI, the OpenCV reference tests and peers: AUTO, ON, OFF")
set(LANDSIGHT_WITH_FAISS AUTO CACHE STRING "Add the faiss peer (IndexFlatL2) of exact segmentation to the benchmark: AUTO, ON, OFF")
option(LANDSIGHT_BUILD_TESTS "Build the tests" ON)
option(LANDSIGHT_BUILD_BENCH "Build the benchmarks" ON)
option(LANDSIGHT_WERROR "Treat warnings as errors" OFF)
option(LANDSIGHT_BUILD_FUZZERS
       "Build only the libFuzzer targets of the parsers (fuzz/) and the libraries they need (clang)" OFF)
# The Python module alone: the core, the presets and the module, nothing that needs OpenCV (no
# CLI, tests or benchmarks). On by default under scikit-build (`pip install .`), which defines
# SKBUILD; pyproject.toml holds that build's settings.
if(DEFINED SKBUILD)
  set(_python_default ON)
else()
  set(_python_default OFF)
endif()
option(LANDSIGHT_BUILD_PYTHON "Build only the Python module (core, presets, module)" ${_python_default})
if(LANDSIGHT_BUILD_PYTHON)
  set(LANDSIGHT_BUILD_TESTS OFF)
  set(LANDSIGHT_BUILD_BENCH OFF)
  set(LANDSIGHT_WITH_OPENCV OFF)
  # The static libraries end up inside a shared module.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
set(LANDSIGHT_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real test data (ris-downward, paparazzi-ssl); tests that need it are skipped when absent")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(cmake/flags.cmake)
include(cmake/dependencies.cmake)
include(cmake/backends.cmake)
if(NOT LANDSIGHT_DEFAULT_BACKEND MATCHES "^(auto|scalar|sse41|avx2|avx512|neon|opencl)$")
  message(FATAL_ERROR "LANDSIGHT_DEFAULT_BACKEND='${LANDSIGHT_DEFAULT_BACKEND}': use auto, scalar, sse41, avx2, avx512, neon or opencl")
endif()

# ---------------------------------------------------------------------------------------------
# Generated headers: config.h (what was compiled in) and the embedded OpenCL kernels.
find_package(Git QUIET)
set(LANDSIGHT_GIT_REVISION "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short HEAD
                  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                  OUTPUT_VARIABLE _rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _rev)
    set(LANDSIGHT_GIT_REVISION "${_rev}")
  endif()
endif()
set(LANDSIGHT_CXX_FLAGS_SUMMARY "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_build_type_upper}}")
string(STRIP "${LANDSIGHT_CXX_FLAGS_SUMMARY}" LANDSIGHT_CXX_FLAGS_SUMMARY)
string(REGEX REPLACE "  +" " " LANDSIGHT_CXX_FLAGS_SUMMARY "${LANDSIGHT_CXX_FLAGS_SUMMARY}")
set(LANDSIGHT_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(cmake/config.h.in ${LANDSIGHT_GENERATED_DIR}/landsight/config.h @ONLY)

set(LANDSIGHT_KERNELS kernels/common.clh kernels/fast.cl kernels/lk.cl kernels/fit.cl kernels/texton.cl
    kernels/segment.cl)
set(LANDSIGHT_PRESETS presets/landsight.toml presets/paper.toml presets/ardrone2.toml)
include(cmake/embed.cmake)
landsight_embed_files(landsight_embedded_kernels ${LANDSIGHT_GENERATED_DIR}/embedded_kernels.cpp
                      ${LANDSIGHT_KERNELS})
landsight_embed_files(landsight_embedded_presets ${LANDSIGHT_GENERATED_DIR}/embedded_presets.cpp
                      ${LANDSIGHT_PRESETS})
# The scenes of the evaluation and the demo (synthetic flights), built into `landsight` so that
# `landsight demo` and `landsight eval` need no files beside the binary.
set(LANDSIGHT_SCENES
  scenes/demo.toml
  scenes/outdoor/01-meadow-cars.toml scenes/outdoor/02-gravel-trees.toml
  scenes/outdoor/03-parking-lot.toml scenes/outdoor/04-farmyard.toml scenes/outdoor/05-park.toml
  scenes/outdoor/06-rocky-field.toml scenes/outdoor/07-orchard.toml
  scenes/outdoor/08-construction.toml scenes/outdoor/09-village.toml
  scenes/indoor/01-office-tables.toml scenes/indoor/02-kitchen-chairs.toml
  scenes/indoor/03-living-room.toml scenes/indoor/04-warehouse.toml scenes/indoor/05-library.toml
  scenes/indoor/06-workshop.toml scenes/indoor/07-classroom.toml scenes/indoor/08-gym.toml
  scenes/indoor/09-lobby.toml
  scenes/hard/quarry.toml scenes/hard/studio.toml)
if(NOT LANDSIGHT_BUILD_PYTHON)
  landsight_embed_files(landsight_embedded_scenes ${LANDSIGHT_GENERATED_DIR}/embedded_scenes.cpp
                        ${LANDSIGHT_SCENES})
endif()

# ---------------------------------------------------------------------------------------------
# Core library: standard library + Eigen (+ OpenCL). Builds for a board; no OpenCV here.
add_library(landsight_core STATIC
  src/core/image.cpp
  src/core/backend_registry.cpp
  src/core/cpu_features.cpp
  src/core/corner_select.cpp
  src/core/pyramid.cpp
  src/core/resample.cpp
  src/core/window_count_map.cpp
  src/core/params.cpp
  src/core/ransac_samples.cpp
  src/core/patches.cpp
  src/core/segment_params.cpp
  src/core/stage_checks.cpp
  src/learn/dictionary_learning.cpp
  src/core/embedded_files.cpp
  src/pipeline/flow_geometry.cpp
  src/pipeline/flow_pipeline.cpp
  src/pipeline/landing.cpp
  src/pipeline/judge.cpp
  src/pipeline/ssl_loop.cpp
  src/learn/regression.cpp
  src/learn/naive_bayes.cpp
  src/learn/novelty.cpp
  src/learn/metrics.cpp
  src/learn/model_file.cpp
  src/learn/paparazzi_format.cpp
  src/core/atomic_write.cpp
  src/core/crc32.cpp
  backends/scalar/fast_scalar.cpp
  backends/scalar/lk_scalar.cpp
  backends/scalar/fit_scalar.cpp
  backends/scalar/texton_scalar.cpp
  backends/scalar/segment_scalar.cpp
  ${LANDSIGHT_GENERATED_DIR}/embedded_kernels.cpp
  ${LANDSIGHT_GENERATED_DIR}/embedded_presets.cpp
)
target_include_directories(landsight_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${LANDSIGHT_GENERATED_DIR}>
  PRIVATE src backends)
# Installed as liblandsight.a (-llandsight), imported as landsight::landsight (cmake/install.cmake).
set_target_properties(landsight_core PROPERTIES OUTPUT_NAME landsight)
# The public headers need C++20 (std::span, defaulted comparisons): consumers get it with the target.
target_compile_features(landsight_core PUBLIC cxx_std_20)
target_link_libraries(landsight_core PUBLIC Eigen3::Eigen)
landsight_set_warnings(landsight_core)
# The scalar reference must give the same floating-point results on x86 and ARM.
target_compile_options(landsight_core PRIVATE -ffp-contract=off)
landsight_add_backends(landsight_core)

# ---------------------------------------------------------------------------------------------
# Presets (toml++, header-only): no OpenCV, so the bindings and the C API can read them on a board.
if(tomlplusplus_FOUND)
  add_library(landsight_presets STATIC src/io/preset_file.cpp)
  target_include_directories(landsight_presets PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
  target_link_libraries(landsight_presets PUBLIC landsight_core PRIVATE tomlplusplus::tomlplusplus)
  landsight_set_warnings(landsight_presets)
endif()

# ---------------------------------------------------------------------------------------------
# C API (include/landsight/landsight.h, C99; C++ inside): what an autopilot module links.
option(LANDSIGHT_BUILD_EXAMPLES "Build the C example (examples/c)" ON)
if(TARGET landsight_presets AND NOT LANDSIGHT_BUILD_PYTHON AND NOT LANDSIGHT_BUILD_FUZZERS)
  add_library(landsight_c STATIC
    src/capi/capi_common.cpp
    src/capi/capi_flow.cpp
    src/capi/capi_judge.cpp
  )
  target_include_directories(landsight_c PRIVATE src)  # include/ comes with landsight_core
  target_link_libraries(landsight_c PUBLIC landsight_core landsight_presets)
  landsight_set_warnings(landsight_c)
  if(LANDSIGHT_BUILD_EXAMPLES)
    add_subdirectory(examples/c)
  endif()
endif()

# ---------------------------------------------------------------------------------------------
# I/O library and CLI (OpenCV for image/video files; CLI11).
if(LANDSIGHT_HAVE_OPENCV)
  add_library(landsight_io STATIC
    src/io/image_io.cpp
    src/io/sequence.cpp
    src/io/flight_log.cpp
    src/io/sample_sequence.cpp
    src/io/raw_frame.cpp
    src/io/segment_map.cpp
  )
  target_include_directories(landsight_io PUBLIC src)
  target_link_libraries(landsight_io PUBLIC landsight_presets ${OpenCV_LIBS} tomlplusplus::tomlplusplus)
  target_include_directories(landsight_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
  landsight_set_warnings(landsight_io)

  # Synthetic flights (renderer, textures, scenes): OpenCV reads photographs and writes frames.
  add_library(landsight_synth STATIC
    src/synth/texture.cpp
    src/synth/procedural_texture.cpp
    src/synth/gimp_pattern.cpp
    src/synth/scene.cpp
    src/synth/render.cpp
    src/synth/flight.cpp
    src/synth/builtin_scenes.cpp
    ${LANDSIGHT_GENERATED_DIR}/embedded_scenes.cpp
  )
  target_link_libraries(landsight_synth PUBLIC landsight_io)
  target_compile_definitions(landsight_synth PRIVATE
    LANDSIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  landsight_set_warnings(landsight_synth)
endif()

# The fuzz build has the parsers' libraries only: the evaluation and the CLI are no parsers.
if(LANDSIGHT_HAVE_OPENCV AND NOT LANDSIGHT_BUILD_FUZZERS)
  # The paper's experiments on rendered scenes and real data (`landsight eval`).
  find_package(nlohmann_json 3 REQUIRED)
  add_library(landsight_eval STATIC
    src/eval/scene_record.cpp
    src/eval/appearance_eval.cpp
    src/eval/real_sequence.cpp
    src/eval/experiments.cpp
    src/eval/scoring.cpp
    src/eval/plot.cpp
    src/eval/report.cpp
    src/eval/eval_parts.cpp
    src/eval/novelty_eval.cpp
    src/eval/height_eval.cpp
    src/eval/defaults_eval.cpp
  )
  target_link_libraries(landsight_eval PUBLIC landsight_synth nlohmann_json::nlohmann_json)
  landsight_set_warnings(landsight_eval)

  add_executable(landsight
    src/cli/main.cpp
    src/cli/cli_common.cpp
    src/cli/corner_detect.cpp
    src/cli/cmd_backends.cpp
    src/cli/cmd_corners.cpp
    src/cli/cmd_track.cpp
    src/cli/cmd_flow.cpp
    src/cli/cmd_sample.cpp
    src/cli/appearance_common.cpp
    src/cli/ssl_driver.cpp
    src/cli/cmd_train.cpp
    src/cli/cmd_predict.cpp
    src/cli/cmd_segment.cpp
    src/cli/cmd_run.cpp
    src/cli/cmd_model.cpp
    src/cli/overlay.cpp
    src/cli/cmd_synth.cpp
    src/cli/cmd_eval.cpp
    src/cli/cmd_demo.cpp
  )
  target_link_libraries(landsight PRIVATE landsight_io landsight_synth landsight_eval CLI11::CLI11
                        nlohmann_json::nlohmann_json)
  landsight_set_warnings(landsight)
endif()

if(LANDSIGHT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(LANDSIGHT_BUILD_PYTHON)
  if(NOT TARGET landsight_presets)
    message(FATAL_ERROR "LANDSIGHT_BUILD_PYTHON: the module reads presets with toml++, which was not "
                        "found (Debian: libtomlplusplus-dev; scripts/install-deps.sh)")
  endif()
  add_subdirectory(python)
endif()
if(LANDSIGHT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LANDSIGHT_BUILD_BENCH AND LANDSIGHT_HAVE_BENCHMARK)
  add_subdirectory(bench)
endif()

# The board bundle of the ARM presets (`--target bundle`).
include(cmake/bundle.cmake)

# Install rules (library, headers, CMake package, pkg-config file), after every target exists.
# Not in the Python module's build: its wheel holds the module alone (python/CMakeLists.txt).
if(NOT LANDSIGHT_BUILD_PYTHON)
  include(cmake/install.cmake)
endif()
