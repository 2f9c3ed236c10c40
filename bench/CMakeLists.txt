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
)
target_link_libraries(landsight_bench PRIVATE landsight_io benchmark::benchmark)
target_include_directories(landsight_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(landsight_bench PRIVATE LANDSIGHT_SHARED_DATA="${LANDSIGHT_SHARED_DATA}")
landsight_set_warnings(landsight_bench)
