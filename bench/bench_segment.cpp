// segment/<backend>/<W>x<H>/<mode>: the sliding-window roughness map (window 50, stride 4, 50
// patches per window in sampled mode: the paper's settings) of a real 3-channel frame with the
// paper's 30 textons, for every backend that is available here (OpenCL in real time: its work
// runs on the device's threads); .../exact/50-textons with the landsight preset's 50, and
// .../exact/sqrt-features with a regression in sqrt(q). Checked first: scalar's exact map's
// window 0 equals its histogram recounted from the stage's own label grid, and every other
// backend's map (and, in exact mode, label grid) equals scalar's bit for bit; a mismatch is
// reported as an error instead of a time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <utility>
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

// What a case segments with: the mode, the dictionary size, what the regression is linear in.
struct Variant {
  SegmentMode mode = SegmentMode::exact;
  int textons = 30;
  RegressionFeatures features = RegressionFeatures::histogram;
  auto key() const { return std::make_tuple(static_cast<int>(mode), textons, static_cast<int>(features)); }
};

LinearRegression regression_of(const AppearanceData& d, const Variant& v) {
  LinearRegression r = d.regression;
  r.features = v.features;
  return r;
}

// Per variant: one reference for all the cases (every case is 320x240).
const Reference& scalar_reference(int w, int h, const Variant& v) {
  static std::map<decltype(v.key()), Reference> cache;
  if (const auto it = cache.find(v.key()); it != cache.end()) return it->second;
  Reference& r = cache[v.key()];
  const AppearanceData& d = appearance_data(w, h, v.textons);
  const LinearRegression regression = regression_of(d, v);
  auto stage = make_segment(Backend::scalar);
  SegmentParams params;
  params.mode = v.mode;
  stage->configure(d.colour.shape(), d.dictionary, regression, params);
  r.map.assign(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols, 0.0f);
  stage->run(d.colour.view(), r.map);
  r.labels.assign(stage->labels().begin(), stage->labels().end());
  if (v.mode == SegmentMode::exact) {
    // Window 0 recounted from the label grid, through the model.
    const int p = d.dictionary.patch_size, grid_w = w - p + 1, inner = params.window - p + 1;
    std::vector<float> q(static_cast<std::size_t>(d.dictionary.textons), 0.0f);
    for (int y = 0; y < inner; ++y)
      for (int x = 0; x < inner; ++x) q[r.labels[y * grid_w + x]] += 1.0f;
    for (float& c : q) c /= static_cast<float>(inner * inner);
    const double expected = regression.predict(q);
    if (std::fabs(r.map[0] - expected) > 1e-5 * std::fabs(expected)) {
      r.error = "scalar exact map differs from its label grid's window 0";
    }
  }
  return r;
}

void segment_backend(benchmark::State& state, Backend backend, int w, int h, const Variant& v) {
  const AppearanceData& d = appearance_data(w, h, v.textons);
  const Reference& ref = scalar_reference(w, h, v);
  if (!ref.error.empty()) {
    state.SkipWithError(ref.error.c_str());
    return;
  }
  auto stage = make_segment(backend);
  SegmentParams params;
  params.mode = v.mode;
  stage->configure(d.colour.shape(), d.dictionary, regression_of(d, v), params);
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
                                              [b, m](benchmark::State& s) {
                                                segment_backend(s, b, 320, 240, {m, 30, RegressionFeatures::histogram});
                                              });
      bm->Unit(benchmark::kMillisecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
  }
  // Exact mode with the landsight preset's dictionary size (50 textons; the rows above have the
  // paper's 30), and with a regression in sqrt(q) (ssl.features: windows counted, not box sums).
  const std::pair<const char*, Variant> variants[] = {
      {"50-textons", {SegmentMode::exact, 50, RegressionFeatures::histogram}},
      {"sqrt-features", {SegmentMode::exact, 30, RegressionFeatures::sqrt}}};
  for (const auto& [suffix, v] : variants) {
    for (Backend b : stage_ports("segment")) {
      if (!backend_status(b).available) continue;
      auto* bm = benchmark::RegisterBenchmark(
          ("segment/" + std::string(backend_name(b)) + "/320x240/exact/" + suffix).c_str(),
          [b, v = v](benchmark::State& s) { segment_backend(s, b, 320, 240, v); });
      bm->Unit(benchmark::kMillisecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
  }
#if LANDSIGHT_BENCH_FAISS
  register_segment_faiss_benchmarks();  // the peer, listed after the rows it is the peer of
#endif
}

}  // namespace landsight::bench
