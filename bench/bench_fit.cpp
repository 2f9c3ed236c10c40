// fit/<backend>/<W>x<H>/<model>[/<N>points]: the RANSAC fit (30 hypotheses, 0.5 px) of the flow
// of the selected FAST corners of the first frame tracked by lk/scalar into the second, the same
// input the pipeline gives the fit in flight (25 points); the /<N>points rows fit the flow of
// up to N corners (no selection), where scoring over the points dominates. Every backend with a
// fit port available here (OpenCL in real time). Checked first: scalar's fit is valid and a
// second run gives the same result; every other backend must give fit/scalar's inlier counts,
// parameters within 1e-9 relative and eps within 1e-4 px (the OpenCL contract; the CPU ports
// meet it exactly), or the case reports an error.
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

// max_points 0: the selector's corners; otherwise the first max_points corners FAST finds.
std::vector<FlowVector> tracked_flow(const FramePair& pair, int max_points) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(pair.first.shape(), FastParams{});
  CornerSelector selector;
  selector.configure(pair.first.shape(), SelectParams{});
  std::vector<Point2f> pts;
  const auto corners = fast->run(pair.first.view());
  if (max_points == 0) {
    for (const Corner& k : selector.select(corners))
      pts.push_back({static_cast<float>(k.x), static_cast<float>(k.y)});
  } else {
    // Every k-th corner, so the points spread over the frame.
    const std::size_t step = std::max<std::size_t>(1, corners.size() / static_cast<std::size_t>(max_points));
    for (std::size_t i = 0; i < corners.size() && pts.size() < static_cast<std::size_t>(max_points); i += step)
      pts.push_back({static_cast<float>(corners[i].x), static_cast<float>(corners[i].y)});
  }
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

bool same_result(const FitResult& a, const FitResult& b) {
  return a.valid == b.valid && a.inliers_u == b.inliers_u && a.inliers_v == b.inliers_v &&
         a.pu == b.pu && a.pv == b.pv && a.eps_u == b.eps_u && a.eps_v == b.eps_v;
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

void fit_backend(benchmark::State& state, Backend backend, int w, int h, FlowModel model,
                 int max_points) {
  const FramePair& pair = frame_pair(w, h);
  const std::vector<FlowVector> flow = tracked_flow(pair, max_points);
  FitParams params;
  params.model = model;
  params.max_points = std::max(params.max_points, static_cast<int>(flow.size()));
  auto reference = make_fit(Backend::scalar);
  reference->configure(Intrinsics{}.resolved(w, h), params);
  const FitResult a = reference->run(flow, 1), b = reference->run(flow, 1);
  if (!a.valid || !same_result(a, b)) {
    state.SkipWithError("fit invalid or not repeatable");
    return;
  }
  auto fit = make_fit(backend);
  fit->configure(Intrinsics{}.resolved(w, h), params);
  if (const std::string why = compare_with_scalar(a, fit->run(flow, 1)); !why.empty()) {
    state.SkipWithError(why.c_str());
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
  for (Backend b : stage_ports("fit")) {
    if (!backend_status(b).available) continue;
    const std::string name = "fit/" + std::string(backend_name(b)) + "/";
    for (auto [w, h] : resolutions()) {
      const std::string size = std::to_string(w) + "x" + std::to_string(h);
      for (FlowModel m : {FlowModel::quadratic, FlowModel::linear}) {
        auto* bm = benchmark::RegisterBenchmark(
            (name + size + "/" + std::string(flow_model_name(m))).c_str(),
            [b, w = w, h = h, m](benchmark::State& s) { fit_backend(s, b, w, h, m, 0); });
        bm->Unit(benchmark::kMicrosecond);
        if (b == Backend::opencl) bm->UseRealTime();
      }
    }
    auto* many = benchmark::RegisterBenchmark(
        (name + "640x480/quadratic/500points").c_str(),
        [b](benchmark::State& s) { fit_backend(s, b, 640, 480, FlowModel::quadratic, 500); });
    many->Unit(benchmark::kMicrosecond);
    if (b == Backend::opencl) many->UseRealTime();
  }
}

}  // namespace landsight::bench
