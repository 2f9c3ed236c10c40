// fit/<backend>/<W>x<H>/<model> for every backend that has fit: the RANSAC fit (30 hypotheses,
// 0.5 px) of the flow of 25 points: the selected FAST corners of the first frame tracked by
// lk/scalar into the second, the same input the pipeline gives the fit in flight. Checked first:
// the fit is valid and a second run gives the same result; every other backend must give
// fit/scalar's inlier counts, parameters within 1e-9 relative and eps within 1e-4 px (the OpenCL
// contract; the CPU one is tighter), or the case reports an error.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/backend.h"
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

// Empty when `got` is fit/scalar's result within the contract above, else what differs.
std::string compare_with_scalar(const FitResult& want, const FitResult& got) {
  if (want.valid != got.valid) return "validity differs from fit/scalar";
  if (want.inliers_u != got.inliers_u || want.inliers_v != got.inliers_v)
    return "inlier counts differ from fit/scalar";
  if (!(std::abs(want.eps - got.eps) <= 1e-4)) return "eps differs from fit/scalar by > 1e-4 px";
  for (std::size_t k = 0; k < 5; ++k)
    for (auto [a, b] : {std::pair{want.pu[k], got.pu[k]}, std::pair{want.pv[k], got.pv[k]}})
      if (!(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a))))
        return "parameters differ from fit/scalar";
  return {};
}

void fit_backend(benchmark::State& state, Backend backend, int w, int h, FlowModel model) {
  const FramePair& pair = frame_pair(w, h);
  const std::vector<FlowVector> flow = tracked_flow(pair);
  FitParams params;
  params.model = model;
  const Intrinsics cam = Intrinsics{}.resolved(w, h);
  auto fit = make_fit(backend);
  fit->configure(cam, params);
  const FitResult a = fit->run(flow, 1), b = fit->run(flow, 1);
  if (!a.valid || a.eps != b.eps || a.inliers_u != b.inliers_u) {
    state.SkipWithError("fit invalid or not repeatable");
    return;
  }
  if (backend != Backend::scalar) {
    auto reference = make_fit(Backend::scalar);
    reference->configure(cam, params);
    if (const std::string why = compare_with_scalar(reference->run(flow, 1), a); !why.empty()) {
      state.SkipWithError(why.c_str());
      return;
    }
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
    for (Backend b : stage_ports("fit")) {
      if (!backend_status(b).available) continue;
      for (FlowModel m : {FlowModel::quadratic, FlowModel::linear}) {
        auto* bm = benchmark::RegisterBenchmark(
            ("fit/" + std::string(backend_name(b)) + "/" + size + "/" +
             std::string(flow_model_name(m))).c_str(),
            [b, w = w, h = h, m](benchmark::State& s) { fit_backend(s, b, w, h, m); });
        bm->Unit(benchmark::kMicrosecond);
        if (b == Backend::opencl) bm->UseRealTime();
      }
    }
  }
}

}  // namespace landsight::bench
