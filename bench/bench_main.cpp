// landsight_bench: registers every stage x backend x resolution and the OpenCV peers, and
// records the context a board comparison needs (board, compiler, flags, revision, devices).
// OpenCV runs single-threaded (cv::setNumThreads(0)) so that peers and landsight, both
// single-threaded per call, are compared like for like.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include <opencv2/core.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/backend.h"
#include "landsight/config.h"

int main(int argc, char** argv) {
  using namespace landsight;
  cv::setNumThreads(0);
  const char* board = std::getenv("LANDSIGHT_BOARD");
  benchmark::AddCustomContext("landsight.board", board ? board : "unnamed");
  benchmark::AddCustomContext("landsight.revision", LANDSIGHT_GIT_REVISION);
  benchmark::AddCustomContext("landsight.compiler", LANDSIGHT_COMPILER);
  benchmark::AddCustomContext("landsight.flags", LANDSIGHT_BUILD_FLAGS);
  benchmark::AddCustomContext("landsight.processor", LANDSIGHT_TARGET_PROCESSOR);
  benchmark::AddCustomContext("landsight.frames", bench::frame_pair(320, 240).source);
  benchmark::AddCustomContext("opencv.version", CV_VERSION);
  benchmark::AddCustomContext("opencv.threads", "1");
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    benchmark::AddCustomContext("backend." + std::string(backend_name(b)),
                                std::string(s.available ? "available: " : "unavailable: ") + s.detail);
  }
  bench::register_fast_benchmarks();
  bench::register_lk_benchmarks();
  bench::register_fit_benchmarks();
  bench::register_texton_benchmarks();
  bench::register_segment_benchmarks();
  bench::register_ssl_benchmarks();
  bench::register_pipeline_benchmarks();
  bench::register_judge_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
