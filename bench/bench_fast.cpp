// fast/<backend>/<W>x<H> for every available backend, and the peer opencv/fast/<W>x<H>:
// threshold 20 with NMS (the paper's setting) on the same real frame. Every case first checks
// that its corner set equals the scalar reference and reports an error instead of a time if not.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include <opencv2/features2d.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/fast.h"

namespace landsight::bench {
namespace {

std::vector<Corner> scalar_corners(const Image& img, const FastParams& params) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(img.shape(), params);
  const auto c = fast->run(img.view());
  return {c.begin(), c.end()};
}

void fast_backend(benchmark::State& state, Backend backend, int w, int h) {
  const Image& img = frame_pair(w, h).first;
  const FastParams params;  // threshold 20, NMS
  auto fast = make_fast(backend);
  fast->configure(img.shape(), params);
  const auto first = fast->run(img.view());
  if (std::vector<Corner>(first.begin(), first.end()) != scalar_corners(img, params)) {
    state.SkipWithError("corners differ from fast/scalar");
    return;
  }
  std::size_t n = 0;
  for (auto _ : state) {
    const auto corners = fast->run(img.view());
    n = corners.size();
    benchmark::DoNotOptimize(corners.data());
  }
  state.counters["corners"] = static_cast<double>(n);
  state.counters["pixels/s"] =
      benchmark::Counter(static_cast<double>(w) * h, benchmark::Counter::kIsIterationInvariantRate);
}

void opencv_fast(benchmark::State& state, int w, int h) {
  const Image& img = frame_pair(w, h).first;
  const cv::Mat mat(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()));
  std::vector<cv::KeyPoint> kps;
  cv::FAST(mat, kps, 20, true, cv::FastFeatureDetector::TYPE_9_16);
  std::vector<Corner> theirs;
  for (const auto& k : kps)
    theirs.push_back({static_cast<int>(k.pt.x), static_cast<int>(k.pt.y), static_cast<int>(k.response)});
  std::sort(theirs.begin(), theirs.end(),
            [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  if (theirs != scalar_corners(img, FastParams{})) {
    state.SkipWithError("cv::FAST differs from fast/scalar");
    return;
  }
  for (auto _ : state) {
    cv::FAST(mat, kps, 20, true, cv::FastFeatureDetector::TYPE_9_16);
    benchmark::DoNotOptimize(kps.data());
  }
  state.counters["corners"] = static_cast<double>(kps.size());
  state.counters["pixels/s"] =
      benchmark::Counter(static_cast<double>(w) * h, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

void register_fast_benchmarks() {
  for (auto [w, h] : resolutions()) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (Backend b : stage_ports("fast")) {
      if (!backend_status(b).available) continue;
      auto* bm = benchmark::RegisterBenchmark(
          ("fast/" + std::string(backend_name(b)) + "/" + size).c_str(),
          [b, w = w, h = h](benchmark::State& s) { fast_backend(s, b, w, h); });
      bm->Unit(benchmark::kMicrosecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
    benchmark::RegisterBenchmark(("opencv/fast/" + size).c_str(),
                                 [w = w, h = h](benchmark::State& s) { opencv_fast(s, w, h); })
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace landsight::bench
