// Each benchmark file registers its cases here; bench_main.cpp calls them before running.
#pragma once

#include <utility>
#include <vector>

namespace landsight::bench {


void register_fast_benchmarks();
void register_lk_benchmarks();
void register_fit_benchmarks();
void register_texton_benchmarks();
void register_segment_benchmarks();
void register_segment_faiss_benchmarks();  // bench_segment_faiss.cpp, when LANDSIGHT_BENCH_FAISS
void register_ssl_benchmarks();
void register_pipeline_benchmarks();
void register_judge_benchmarks();
// With --sweeps only: the scaling sweeps, the parallel streams and this machine's limits.
void register_scaling_benchmarks();
void register_throughput_benchmarks();
void register_limit_benchmarks();

}  // namespace landsight::bench
