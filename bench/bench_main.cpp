// landsight_bench: registers every stage x backend x resolution and the OpenCV peers, and
// records the context a board comparison needs (board, compiler, flags, revision, devices).
// `--frames DIR` (or --frames=DIR) benchmarks on the first two images of DIR instead of the
// built-in frames: at their own size and resized to 320x240 and 640x480.
// `--sweeps` adds the cases that a plain run leaves out to keep it short: the scaling sweeps
// (scaling/...), the parallel streams (throughput/...) and this machine's limits (limits/...),
// each at 3 repetitions of at least 0.05-0.2 s whatever the command line says; about three
// more minutes. scripts/run-bench.sh passes it.
// OpenCV runs single-threaded (cv::setNumThreads(0)) so that peers and landsight, both
// single-threaded per call, are compared like for like.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/backend.h"
#include "landsight/config.h"
#include "landsight/error.h"

int main(int argc, char** argv) {
  using namespace landsight;
  cv::setNumThreads(0);
  // --frames is ours; every other argument goes on to Google Benchmark.
  std::vector<char*> args;
  bool sweeps = false;
  for (int i = 0; i < argc; ++i) {
    const char* a = argv[i];
    std::string dir;
    if (std::strcmp(a, "--sweeps") == 0) {
      sweeps = true;
      continue;
    }
    if (std::strcmp(a, "--frames") == 0) {
      if (i + 1 >= argc) {
        std::cerr << "landsight_bench: --frames needs a folder\n";
        return 2;
      }
      dir = argv[++i];
    } else if (std::strncmp(a, "--frames=", 9) == 0) {
      dir = a + 9;
    } else {
      args.push_back(argv[i]);
      continue;
    }
    try {
      bench::use_frames_from(dir);
    } catch (const Error& e) {
      std::cerr << "landsight_bench: " << e.what() << '\n';
      return 2;
    }
  }
  argc = static_cast<int>(args.size());
  args.push_back(nullptr);
  argv = args.data();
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
  benchmark::AddCustomContext("landsight.sweeps", sweeps ? "on" : "off");
  if (sweeps) {
    bench::register_scaling_benchmarks();
    bench::register_throughput_benchmarks();
    bench::register_limit_benchmarks();
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
