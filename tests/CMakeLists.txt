# Test executables:
#   landsight_core_tests       core only (no OpenCV): runs on the ARM builds under qemu too
#   landsight_alloc_tests      run() allocates nothing after configure() (own operator new)
#   landsight_reference_tests  scalar stages and backends against OpenCV on real images
#   landsight_cli_tests        the landsight command, including bad input
#   landsight_thread_tests     pipelines and stages in several threads at once (the thread-safety
#                              rule); small, so the `tsan` preset builds only this one
set(_test_defs LANDSIGHT_SHARED_DATA="${LANDSIGHT_SHARED_DATA}")

add_library(landsight_test_support STATIC test_support.cpp)
target_include_directories(landsight_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(landsight_test_support PUBLIC landsight_core GTest::gtest)
target_compile_definitions(landsight_test_support PUBLIC ${_test_defs})

add_executable(landsight_core_tests
  test_registry.cpp
  test_fast_synthetic.cpp
  test_fast_equivalence.cpp
  test_select.cpp
  test_lk_synthetic.cpp
  test_lk_equivalence.cpp
  test_fit.cpp
  test_fit_equivalence.cpp
  test_flow_geometry.cpp
  test_flow_pipeline.cpp
  test_regression.cpp
  test_naive_bayes.cpp
  test_novelty.cpp
  test_metrics.cpp
  test_landing.cpp
  test_texton.cpp
  test_segment.cpp
  test_segment_equivalence.cpp
  test_dictionary_learning.cpp
  test_model_file.cpp
  test_paparazzi_format.cpp
  test_ssl_loop.cpp
  test_judge.cpp
)
target_link_libraries(landsight_core_tests PRIVATE landsight_test_support GTest::gtest_main)
target_include_directories(landsight_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
# test_lk_equivalence.cpp calls the lk kernels directly (simd/lk_driver.h).
target_include_directories(landsight_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/backends)
landsight_set_warnings(landsight_core_tests)
if(LANDSIGHT_HAVE_OPENCL)
  target_sources(landsight_core_tests PRIVATE test_opencl_runtime.cpp)
  target_include_directories(landsight_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/backends)
endif()
# Label "core": the suite the ARM CI runs under qemu (scripts/ci-arm.sh --core).
gtest_discover_tests(landsight_core_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS core)

# Its own binary, not part of landsight_core_tests: the ThreadSanitizer build (preset `tsan`,
# scripts/ci-tsan.sh) compiles only it and what it links, and it decodes the real frames it runs
# on with OpenCV where that is present (a board build without OpenCV skips those tests).
add_executable(landsight_thread_tests test_threads.cpp)
target_link_libraries(landsight_thread_tests PRIVATE landsight_test_support GTest::gtest_main)
if(LANDSIGHT_HAVE_OPENCV)
  target_link_libraries(landsight_thread_tests PRIVATE landsight_io)
  target_compile_definitions(landsight_thread_tests PRIVATE LANDSIGHT_TEST_IMAGE_IO=1)
else()
  target_compile_definitions(landsight_thread_tests PRIVATE LANDSIGHT_TEST_IMAGE_IO=0)
endif()
landsight_set_warnings(landsight_thread_tests)
gtest_discover_tests(landsight_thread_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS core)

add_executable(landsight_alloc_tests test_no_alloc.cpp)
target_link_libraries(landsight_alloc_tests PRIVATE landsight_test_support)
if(TARGET landsight_c)
  target_link_libraries(landsight_alloc_tests PRIVATE landsight_c)
  target_compile_definitions(landsight_alloc_tests PRIVATE LANDSIGHT_HAVE_CAPI=1)
endif()
landsight_set_warnings(landsight_alloc_tests)
# This binary replaces the global operator new/delete (with malloc/free). Libraries that pair
# their own allocation with it (PoCL's compiler) then look mismatched to AddressSanitizer,
# so that one check is off here; the sanitizer build's other checks stay on.
gtest_discover_tests(landsight_alloc_tests DISCOVERY_TIMEOUT 120
  PROPERTIES LABELS core ENVIRONMENT "ASAN_OPTIONS=alloc_dealloc_mismatch=0:detect_leaks=0")

if(LANDSIGHT_HAVE_OPENCV)
  add_executable(landsight_reference_tests
    test_fast_opencv.cpp
    test_lk_opencv.cpp
    test_flow_ris.cpp
    test_ssl_ris.cpp
    test_texton_fit_ris.cpp
    test_ports_ris.cpp
    test_flow_resident.cpp
    test_resample_opencv.cpp
  )
  target_link_libraries(landsight_reference_tests PRIVATE landsight_test_support landsight_io
                        GTest::gtest_main)
  # The C API against the library it wraps (frames read with OpenCV, hence this binary).
  if(TARGET landsight_c)
    target_sources(landsight_reference_tests PRIVATE test_capi.cpp)
    target_link_libraries(landsight_reference_tests PRIVATE landsight_c)
  endif()
  landsight_set_warnings(landsight_reference_tests)
  gtest_discover_tests(landsight_reference_tests DISCOVERY_TIMEOUT 120)

  add_executable(landsight_synth_tests test_synth_texture.cpp test_synth_scene.cpp
                 test_synth_render.cpp test_synth_flight.cpp)
  target_link_libraries(landsight_synth_tests PRIVATE landsight_test_support landsight_synth
                        GTest::gtest_main)
  landsight_set_warnings(landsight_synth_tests)
  gtest_discover_tests(landsight_synth_tests DISCOVERY_TIMEOUT 120)

  # The evaluation: fast unit tests of its parts, and the rendered-scene experiments the issue
  # asks for (labelled "slow": minutes under the sanitizers, so that build skips them; the
  # release run has them).
  add_executable(landsight_eval_tests test_eval_splits.cpp test_eval_scoring.cpp test_eval_height.cpp
                 test_eval_defaults.cpp)
  target_link_libraries(landsight_eval_tests PRIVATE landsight_test_support landsight_eval
                        GTest::gtest_main)
  landsight_set_warnings(landsight_eval_tests)
  gtest_discover_tests(landsight_eval_tests DISCOVERY_TIMEOUT 120)
  add_executable(landsight_eval_scene_tests test_eval_scenes.cpp)
  target_link_libraries(landsight_eval_scene_tests PRIVATE landsight_test_support landsight_eval
                        GTest::gtest_main)
  landsight_set_warnings(landsight_eval_scene_tests)
  # One ctest entry, one process: its tests share one evaluation of the 18 scenes (minutes),
  # which discovered per-test entries would each recompute in their own process.
  add_test(NAME EvalBuiltinScenes COMMAND landsight_eval_scene_tests)
  set_tests_properties(EvalBuiltinScenes PROPERTIES LABELS slow TIMEOUT 3600
                       SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

  add_executable(landsight_cli_tests test_cli.cpp test_cli_appearance.cpp test_cli_backends.cpp test_cli_eval.cpp test_io.cpp
                 test_raw_frame.cpp test_segment_map.cpp)
  target_link_libraries(landsight_cli_tests PRIVATE landsight_test_support landsight_io
                        nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(landsight_cli_tests PRIVATE
    LANDSIGHT_CLI="$<TARGET_FILE:landsight>")
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _runner)
    target_compile_definitions(landsight_cli_tests PRIVATE LANDSIGHT_CLI_RUNNER="${_runner}")
  endif()
  add_dependencies(landsight_cli_tests landsight)
  landsight_set_warnings(landsight_cli_tests)
  gtest_discover_tests(landsight_cli_tests DISCOVERY_TIMEOUT 120)

  # The command itself (under the emulator in the ARM builds): its version, and its backends
  # with what `auto` picks: the build's SIMD port for every stage.
  add_test(NAME cli.version COMMAND landsight --version)
  set_tests_properties(cli.version PROPERTIES
                       PASS_REGULAR_EXPRESSION "^landsight ${PROJECT_VERSION} \\(git [^)]+\\)\n.*target: ${CMAKE_SYSTEM_PROCESSOR}")
  add_test(NAME cli.backends COMMAND landsight backends)
  if(LANDSIGHT_HAVE_NEON)
    set(_port neon)
  elseif(LANDSIGHT_HAVE_AVX2)
    set(_port "(avx2|sse41|scalar)")  # avx2 only where the CPU has it
  else()
    set(_port scalar)
  endif()
  set(_picks "")
  foreach(stage IN ITEMS fast lk fit texton segment)
    if(stage STREQUAL "segment" AND LANDSIGHT_HAVE_AVX512)
      string(APPEND _picks "  ${stage} +(avx512|${_port}) .*")  # avx512 where the CPU has it
    else()
      string(APPEND _picks "  ${stage} +${_port} .*")
    endif()
  endforeach()
  set_tests_properties(cli.version cli.backends PROPERTIES LABELS core)
  set_tests_properties(cli.backends PROPERTIES
                       PASS_REGULAR_EXPRESSION "scalar +yes +yes +fast,lk,fit,texton,segment .*auto picks[^\n]*\n${_picks}")
endif()
