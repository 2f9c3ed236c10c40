# libFuzzer targets of landsight's parsers: fuzz/<name>_fuzzer.cpp, one executable each.
# Built by the `fuzz` preset (clang; the libraries with -fsanitize=fuzzer-no-link plus the
# sanitizers, these with -fsanitize=fuzzer, which brings libFuzzer's main). scripts/ci-fuzz.sh
# runs them on fuzz/corpus/<name>/ and replays fuzz/regressions/<name>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LANDSIGHT_BUILD_FUZZERS needs clang (libFuzzer); use the `fuzz` preset")
endif()

function(landsight_add_fuzzer name)
  add_executable(${name}_fuzzer ${name}_fuzzer.cpp)
  target_link_libraries(${name}_fuzzer PRIVATE ${ARGN})
  # src/ for the internal headers (core/crc32.h); the fuzz folder for fuzz_support.h.
  target_include_directories(${name}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/src
                             ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  landsight_set_warnings(${name}_fuzzer)
endfunction()

landsight_add_fuzzer(model landsight_core)
landsight_add_fuzzer(paparazzi landsight_core)
if(TARGET landsight_presets)
  landsight_add_fuzzer(preset landsight_presets)
  landsight_add_fuzzer(preset_override landsight_presets)
endif()
if(LANDSIGHT_HAVE_OPENCV)
  landsight_add_fuzzer(flight_log landsight_io)
  landsight_add_fuzzer(raw_frame landsight_io)
  landsight_add_fuzzer(scene landsight_synth)
  landsight_add_fuzzer(gimp_pattern landsight_synth)
endif()
