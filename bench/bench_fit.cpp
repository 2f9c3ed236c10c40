// fit/scalar/<W>x<H>/<model>: the RANSAC fit (30 hypotheses, 0.5 px) of the flow of 25 points:
// the selected FAST corners of the first frame tracked by lk/scalar into the second, the same
// input the pipeline gives the fit in flight. Checked first: the fit is valid, and a second run
// gives the same result.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"

namespace landsight::bench {
namespace {

std::vector<FlowVector> tracked_flow(const FramePair& pair) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(pair.first.shape(), FastParams{});
  CornerSelector selector;
  selector.configure(pair.first.shape(), SelectParams{});
  std::vector<Point2f> pts;
  for (const Corner& k : selector.select(fast->run(pair.first.view())))
    pts.push_back({static_cast<float>(k.x), static_cast<float>(k.y)});
  auto lk = make_lk(Backend::scalar);
  lk->configure(pair.first.shape(), LkParams{});
  std::vector<Point2f> out(pts.size());
  std::vector<std::uint8_t> status(pts.size());
  lk->run(pair.first.view(), pair.second.view(), pts, out, status);
  std::vector<FlowVector> flow;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (status[i]) flow.push_back({pts[i].x, pts[i].y, out[i].x - pts[i].x, out[i].y - pts[i].y});
  return flow;
}

void fit_scalar(benchmark::State& state, int w, int h, FlowModel model) {
  const FramePair& pair = frame_pair(w, h);
  const std::vector<FlowVector> flow = tracked_flow(pair);
  auto fit = make_fit(Backend::scalar);
  FitParams params;
  params.model = model;
  fit->configure(Intrinsics{}.resolved(w, h), params);
  const FitResult a = fit->run(flow, 1), b = fit->run(flow, 1);
  if (!a.valid || a.eps != b.eps || a.inliers_u != b.inliers_u) {
    state.SkipWithError("fit invalid or not repeatable");
    return;
  }
  for (auto _ : state) {
    FitResult r = fit->run(flow, 1);
    benchmark::DoNotOptimize(r);
  }
  state.counters["points"] = static_cast<double>(flow.size());
}

}  // namespace

void register_fit_benchmarks() {
  for (auto [w, h] : kResolutions) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (FlowModel m : {FlowModel::quadratic, FlowModel::linear}) {
      benchmark::RegisterBenchmark(
          ("fit/scalar/" + size + "/" + std::string(flow_model_name(m))).c_str(),
          [w = w, h = h, m](benchmark::State& s) { fit_scalar(s, w, h, m); })
          ->Unit(benchmark::kMicrosecond);
    }
  }
}

}  // namespace landsight::bench
