// segment/scalar/<W>x<H>/<mode>: the sliding-window roughness map (window 50, stride 4, 50
// patches per window in sampled mode) of a real 3-channel frame. Checked first: the exact
// map's window 0 equals its histogram recomputed from the stage's own label grid.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "landsight/segment.h"

namespace landsight::bench {
namespace {

void segment_scalar(benchmark::State& state, int w, int h, SegmentMode mode) {
  const AppearanceData& d = appearance_data(w, h);
  auto stage = make_segment(Backend::scalar);
  SegmentParams params;
  params.mode = mode;
  stage->configure(d.colour.shape(), d.dictionary, d.regression, params);
  std::vector<float> map(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
  stage->run(d.colour.view(), map);
  if (mode == SegmentMode::exact) {
    const int p = d.dictionary.patch_size, grid_w = w - p + 1, inner = params.window - p + 1;
    const auto labels = stage->labels();
    double sum = 0;
    for (int y = 0; y < inner; ++y)
      for (int x = 0; x < inner; ++x) sum += d.regression.weights[labels[y * grid_w + x]];
    const double expected = d.regression.intercept + sum / (inner * inner);
    if (std::fabs(map[0] - expected) > 1e-5 * std::fabs(expected)) {
      state.SkipWithError("exact map differs from its label grid's box sum");
      return;
    }
  }
  for (auto _ : state) {
    stage->run(d.colour.view(), map);
    benchmark::DoNotOptimize(map.data());
  }
  state.counters["windows"] = static_cast<double>(map.size());
}

}  // namespace

void register_segment_benchmarks() {
  for (SegmentMode m : {SegmentMode::exact, SegmentMode::sampled}) {
    benchmark::RegisterBenchmark(
        ("segment/scalar/320x240/" + std::string(segment_mode_name(m))).c_str(),
        [m](benchmark::State& s) { segment_scalar(s, 320, 240, m); })
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace landsight::bench
