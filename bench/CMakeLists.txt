# landsight_bench: every stage x backend x resolution, with OpenCV peers in the same binary.
add_executable(landsight_bench
  bench_main.cpp
  bench_frames.cpp
  bench_fast.cpp
  bench_lk.cpp
  bench_fit.cpp
  bench_appearance_data.cpp
  bench_texton.cpp
  bench_segment.cpp
  bench_ssl.cpp
  bench_pipeline.cpp
  bench_judge.cpp
  bench_scaling.cpp
  bench_throughput.cpp
  bench_limits.cpp
  work.cpp
)
target_link_libraries(landsight_bench PRIVATE landsight_io benchmark::benchmark)
target_include_directories(landsight_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(landsight_bench PRIVATE LANDSIGHT_SHARED_DATA="${LANDSIGHT_SHARED_DATA}")
landsight_set_warnings(landsight_bench)
# The faiss peer of exact segmentation, when faiss was found (cmake/dependencies.cmake).
if(LANDSIGHT_HAVE_FAISS)
  target_sources(landsight_bench PRIVATE bench_segment_faiss.cpp)
  target_link_libraries(landsight_bench PRIVATE faiss OpenMP::OpenMP_CXX)
  target_compile_definitions(landsight_bench PRIVATE LANDSIGHT_BENCH_FAISS=1)
endif()

# --frames: a missing folder is a clear error; real frames given by folder run and are named in
# the context (Google Benchmark prints it on stderr).
if(BUILD_TESTING OR LANDSIGHT_BUILD_TESTS)
  add_test(NAME bench.frames_missing_folder
           COMMAND landsight_bench --frames ${CMAKE_CURRENT_BINARY_DIR}/no-such-folder)
  set_tests_properties(bench.frames_missing_folder PROPERTIES
                       PASS_REGULAR_EXPRESSION "no-such-folder': no such folder")
  # The work counts of work.h against hand-worked numbers.
  add_executable(landsight_bench_work_test work_test.cpp work.cpp)
  target_include_directories(landsight_bench_work_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  landsight_set_warnings(landsight_bench_work_test)
  add_test(NAME bench.work_counts COMMAND landsight_bench_work_test)
  # The sweeps are registered with --sweeps only (a plain run stays as short as it was).
  add_test(NAME bench.sweeps_listed COMMAND landsight_bench --sweeps --benchmark_list_tests)
  set_tests_properties(bench.sweeps_listed PROPERTIES PASS_REGULAR_EXPRESSION
                       "scaling/segment/scalar/1280x960/exact.*throughput/flow/auto/320x240/1streams.*limits/memory/triad/dram")
  add_test(NAME bench.sweeps_not_by_default COMMAND landsight_bench --benchmark_list_tests)
  set_tests_properties(bench.sweeps_not_by_default PROPERTIES FAIL_REGULAR_EXPRESSION "scaling/|throughput/|limits/")
  # scripts/bench-table.py's arithmetic (fps, roofline shares, the boards page) on hand-written
  # JSON with known answers.
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    add_test(NAME bench.table_script
             COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/tests/test_bench_table.py)
  endif()
  if(EXISTS ${LANDSIGHT_SHARED_DATA}/ris-downward/frames)
    add_test(NAME bench.frames_from_folder
             COMMAND landsight_bench --frames ${LANDSIGHT_SHARED_DATA}/ris-downward/frames
                     --benchmark_filter=^fast/scalar/320x240$ --benchmark_min_time=0.01
                     --benchmark_format=json)
    set_tests_properties(bench.frames_from_folder PROPERTIES
                         PASS_REGULAR_EXPRESSION "frames: 00600.png, 00601.png \\(320x240\\)\".*fast/scalar/320x240")
  endif()
endif()
