cmake_minimum_required(VERSION 3.25)
project(landsight VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options. AUTO = on when the toolchain/dependency is there; ON = fail if it is not.
set(LANDSIGHT_WITH_SIMD AUTO CACHE STRING "Build the SIMD backends (sse41/avx2 on x86, neon on ARM): AUTO, ON, OFF")
set(LANDSIGHT_WITH_OPENCL AUTO CACHE STRING "Build the OpenCL backend: AUTO, ON, OFF")
set(LANDSIGHT_DEFAULT_BACKEND auto CACHE STRING
    "Backend of every stage when neither --backend nor LANDSIGHT_BACKEND names one: auto (per stage, the fastest port on the machine), scalar, sse41, avx2, neon or opencl")
set(LANDSIGHT_WITH_OPENCV AUTO CACHE STRING "Build the CLI, the OpenCV reference tests and peers: AUTO, ON, OFF")
option(LANDSIGHT_BUILD_TESTS "Build the tests" ON)
option(LANDSIGHT_BUILD_BENCH "Build the benchmarks" ON)
option(LANDSIGHT_WERROR "Treat warnings as errors" OFF)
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
if(NOT LANDSIGHT_DEFAULT_BACKEND MATCHES "^(auto|scalar|sse41|avx2|neon|opencl)$")
  message(FATAL_ERROR "LANDSIGHT_DEFAULT_BACKEND='${LANDSIGHT_DEFAULT_BACKEND}': use auto, scalar, sse41, avx2, neon or opencl")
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
set(LANDSIGHT_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(cmake/config.h.in ${LANDSIGHT_GENERATED_DIR}/landsight/config.h @ONLY)

set(LANDSIGHT_KERNELS kernels/common.clh kernels/fast.cl kernels/lk.cl kernels/fit.cl kernels/texton.cl
    kernels/segment.cl)
set(LANDSIGHT_PRESETS presets/paper.toml presets/ardrone2.toml)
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
  scenes/indoor/09-lobby.toml)
landsight_embed_files(landsight_embedded_scenes ${LANDSIGHT_GENERATED_DIR}/embedded_scenes.cpp
                      ${LANDSIGHT_SCENES})

# ---------------------------------------------------------------------------------------------
# Core library: standard library + Eigen (+ OpenCL). Builds for a board; no OpenCV here.
add_library(landsight_core STATIC
  src/core/image.cpp
  src/core/backend_registry.cpp
  src/core/cpu_features.cpp
  src/core/corner_select.cpp
  src/core/pyramid.cpp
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
  src/pipeline/ssl_loop.cpp
  src/learn/regression.cpp
  src/learn/naive_bayes.cpp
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
  PUBLIC include ${LANDSIGHT_GENERATED_DIR}
  PRIVATE src backends)
target_link_libraries(landsight_core PUBLIC Eigen3::Eigen)
landsight_set_warnings(landsight_core)
# The scalar reference must give the same floating-point results on x86 and ARM.
target_compile_options(landsight_core PRIVATE -ffp-contract=off)
landsight_add_backends(landsight_core)

# ---------------------------------------------------------------------------------------------
# Presets (toml++, header-only): no OpenCV, so the bindings and the C API can read them on a board.
if(tomlplusplus_FOUND)
  add_library(landsight_presets STATIC src/io/preset_file.cpp)
  target_include_directories(landsight_presets PUBLIC src)
  target_link_libraries(landsight_presets PUBLIC landsight_core PRIVATE tomlplusplus::tomlplusplus)
  landsight_set_warnings(landsight_presets)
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

  # The paper's experiments on rendered scenes and real data (`landsight eval`).
  find_package(nlohmann_json 3 REQUIRED)
  add_library(landsight_eval STATIC
    src/eval/scene_record.cpp
    src/eval/appearance_eval.cpp
    src/eval/real_sequence.cpp
    src/eval/experiments.cpp
    src/eval/plot.cpp
    src/eval/report.cpp
    src/eval/eval_parts.cpp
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

if(LANDSIGHT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LANDSIGHT_BUILD_BENCH AND LANDSIGHT_HAVE_BENCHMARK)
  add_subdirectory(bench)
endif()
