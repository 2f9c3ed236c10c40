// texton/<backend>/<W>x<H>/<K>patches: texton distribution of K patches (6x6x3, 30 textons) of
// a real frame, on every CPU backend with a texton port available here; and regression/predict,
// regression/fit/<N>samples, regression/rls_update.
// Checked first: scalar's labels each equal a brute-force nearest texton computed here in double,
// and every other backend's labels and histogram equal scalar's bit for bit.
#include <benchmark/benchmark.h>

#include <limits>
#include <string>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "core/rng.h"
#include "landsight/regression.h"
#include "landsight/texton.h"

namespace landsight::bench {
namespace {

int brute_force_label(const ImageView& img, const TextonDictionary& d, PatchPosition p) {
  int best = 0;
  double best_dist = std::numeric_limits<double>::infinity();
  const int n = d.patch_size, ch = d.channels();
  for (int k = 0; k < d.textons; ++k) {
    double dist = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c)
        for (int z = 0; z < ch; ++z) {
          const double diff = img.at(p.x + c, p.y + r, z) -
                              d.values[k * d.texton_length() + (r * n + c) * ch + z];
          dist += diff * diff;
        }
    if (dist < best_dist) {
      best_dist = dist;
      best = k;
    }
  }
  return best;
}

void texton_backend(benchmark::State& state, Backend backend, int w, int h, int patches) {
  const AppearanceData& d = appearance_data(w, h);
  std::vector<PatchPosition> pos(static_cast<std::size_t>(patches));
  draw_patch_positions(0, 0, w, h, d.dictionary.patch_size, 1, pos);
  std::vector<std::uint16_t> labels(pos.size()), want(pos.size());
  std::vector<float> hist(static_cast<std::size_t>(d.dictionary.textons)), want_hist(hist.size());
  auto reference = make_texton(Backend::scalar);
  reference->configure(d.colour.shape(), d.dictionary, patches);
  reference->run(d.colour.view(), pos, want, want_hist);
  for (std::size_t i = 0; i < pos.size(); ++i) {
    if (want[i] != brute_force_label(d.colour.view(), d.dictionary, pos[i])) {
      state.SkipWithError("texton label differs from the brute-force nearest texton");
      return;
    }
  }
  auto stage = make_texton(backend);
  stage->configure(d.colour.shape(), d.dictionary, patches);
  stage->run(d.colour.view(), pos, labels, hist);
  if (labels != want || hist != want_hist) {
    state.SkipWithError("texton labels or histogram differ from texton/scalar");
    return;
  }
  for (auto _ : state) {
    stage->run(d.colour.view(), pos, labels, hist);
    benchmark::DoNotOptimize(hist.data());
  }
  state.counters["patches"] = patches;
}

std::vector<std::vector<float>> random_histograms(int n, int bins) {
  Rng rng(5);
  std::vector<std::vector<float>> out(static_cast<std::size_t>(n), std::vector<float>(bins));
  for (auto& h : out) {
    double sum = 0;
    for (float& v : h) sum += (v = static_cast<float>(rng.uniform()));
    for (float& v : h) v = static_cast<float>(v / sum);
  }
  return out;
}

void regression_predict(benchmark::State& state) {
  const AppearanceData& d = appearance_data(320, 240);
  const auto hist = random_histograms(1, 30);
  for (auto _ : state) benchmark::DoNotOptimize(d.regression.predict(hist[0]));
}

void regression_fit(benchmark::State& state, int n) {
  const auto hist = random_histograms(n, 30);
  std::vector<double> y;
  for (const auto& h : hist) {
    double v = 0.2;
    for (int k = 0; k < 30; ++k) v += 0.03 * k * h[k];
    y.push_back(v);
  }
  for (auto _ : state) {
    LinearRegression r = fit_regression(hist, y, RegressionParams{});
    benchmark::DoNotOptimize(r.intercept);
  }
  state.counters["samples"] = n;
}

void regression_rls(benchmark::State& state) {
  const auto hist = random_histograms(256, 30);
  RecursiveLeastSquares rls(30);
  std::size_t i = 0;
  for (auto _ : state) {
    rls.update(hist[i % hist.size()], 0.5);
    ++i;
  }
}

}  // namespace

void register_texton_benchmarks() {
  for (Backend b : stage_ports("texton")) {
    if (!backend_status(b).available) continue;
    for (int k : {25, 50}) {
      benchmark::RegisterBenchmark(
          ("texton/" + std::string(backend_name(b)) + "/320x240/" + std::to_string(k) + "patches").c_str(),
          [b, k](benchmark::State& s) { texton_backend(s, b, 320, 240, k); })
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::RegisterBenchmark("regression/predict", regression_predict);
  for (int n : {200, 1000}) {
    benchmark::RegisterBenchmark(("regression/fit/" + std::to_string(n) + "samples").c_str(),
                                 [n](benchmark::State& s) { regression_fit(s, n); })
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::RegisterBenchmark("regression/rls_update", regression_rls)->Unit(benchmark::kMicrosecond);
}

}  // namespace landsight::bench
