// segment/<backend>/<W>x<H>/<mode>: the sliding-window roughness map (window 50, stride 4, 50
// patches per window in sampled mode: the paper's settings) of a real 3-channel frame, for every
// backend that is available here (OpenCL in real time: its work runs on the device's threads). Checked first: scalar's exact map's window 0 equals its
// histogram recomputed from the stage's own label grid, and every other backend's map (and, in
// exact mode, label grid) equals scalar's bit for bit; a mismatch is reported as an error
// instead of a time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "landsight/segment.h"

namespace landsight::bench {
namespace {

struct Reference {
  std::vector<float> map;
  std::vector<std::uint16_t> labels;
  std::string error;  // empty when scalar passed its own check
};

const Reference& scalar_reference(int w, int h, SegmentMode mode) {
  static Reference cache[2];
  static bool done[2] = {false, false};
  const int slot = mode == SegmentMode::exact ? 0 : 1;
  Reference& r = cache[slot];
  if (done[slot]) return r;
  done[slot] = true;
  const AppearanceData& d = appearance_data(w, h);
  auto stage = make_segment(Backend::scalar);
  SegmentParams params;
  params.mode = mode;
  stage->configure(d.colour.shape(), d.dictionary, d.regression, params);
  r.map.assign(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols, 0.0f);
  stage->run(d.colour.view(), r.map);
  r.labels.assign(stage->labels().begin(), stage->labels().end());
  if (mode == SegmentMode::exact) {
    const int p = d.dictionary.patch_size, grid_w = w - p + 1, inner = params.window - p + 1;
    double sum = 0;
    for (int y = 0; y < inner; ++y)
      for (int x = 0; x < inner; ++x) sum += d.regression.weights[r.labels[y * grid_w + x]];
    const double expected = d.regression.intercept + sum / (inner * inner);
    if (std::fabs(r.map[0] - expected) > 1e-5 * std::fabs(expected)) {
      r.error = "scalar exact map differs from its label grid's box sum";
    }
  }
  return r;
}

void segment_backend(benchmark::State& state, Backend backend, int w, int h, SegmentMode mode) {
  const AppearanceData& d = appearance_data(w, h);
  const Reference& ref = scalar_reference(w, h, mode);
  if (!ref.error.empty()) {
    state.SkipWithError(ref.error.c_str());
    return;
  }
  auto stage = make_segment(backend);
  SegmentParams params;
  params.mode = mode;
  stage->configure(d.colour.shape(), d.dictionary, d.regression, params);
  std::vector<float> map(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
  stage->run(d.colour.view(), map);
  if (map != ref.map) {
    state.SkipWithError((stage->name() + ": map differs from segment/scalar").c_str());
    return;
  }
  const auto labels = stage->labels();
  if (!std::equal(labels.begin(), labels.end(), ref.labels.begin(), ref.labels.end())) {
    state.SkipWithError((stage->name() + ": label grid differs from segment/scalar").c_str());
    return;
  }
  for (auto _ : state) {
    stage->run(d.colour.view(), map);
    benchmark::DoNotOptimize(map.data());
  }
  state.counters["windows"] = static_cast<double>(map.size());
  state.counters["positions/s"] = benchmark::Counter(
      static_cast<double>((w - d.dictionary.patch_size + 1) * (h - d.dictionary.patch_size + 1)),
      benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

void register_segment_benchmarks() {
  for (Backend b : stage_ports("segment")) {
    if (!backend_status(b).available) continue;
    for (SegmentMode m : {SegmentMode::exact, SegmentMode::sampled}) {
      auto* bm = benchmark::RegisterBenchmark(("segment/" + std::string(backend_name(b)) + "/320x240/" +
                                               std::string(segment_mode_name(m)))
                                                  .c_str(),
                                              [b, m](benchmark::State& s) { segment_backend(s, b, 320, 240, m); });
      bm->Unit(benchmark::kMillisecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
  }
#if LANDSIGHT_BENCH_FAISS
  register_segment_faiss_benchmarks();  // the peer, listed after the rows it is the peer of
#endif
}

}  // namespace landsight::bench
