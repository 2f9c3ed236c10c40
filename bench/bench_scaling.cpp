// scaling/...: each stage's cost against the size of its work, per backend (with --sweeps):
//   scaling/fast/<b>/<W>x<H>                          image size, 160x120 to 1280x960
//   scaling/lk/<b>/<W>x<H>/25selected                 image size (the pyramid grows with it)
//   scaling/lk/<b>/320x240/<N>corners                 tracked points, 25 to 400
//   scaling/fit/<b>/320x240/<N>points/30hypotheses    flow vectors, 25 to 400
//   scaling/fit/<b>/320x240/25points/<H>hypotheses    RANSAC hypotheses, 10 to 300
//   scaling/texton/<b>/320x240/<K>patches             patches, 25 to every position (74,025)
//   scaling/segment/<b>/<W>x<H>/exact                 image size
// Paper settings otherwise (FAST t=20 + NMS, LK window 21 and 3 levels, quadratic fit at
// 0.5 px, 30 textons of 6x6x3, window 50 and stride 4). Each case carries the counters `ops`
// and `bytes` of work.h, from which table.md computes the achieved rate and its share of the
// limits. Each case first checks its output against scalar's, as the default cases do (CPU
// ports bit for bit; OpenCL within its contract), and reports an error instead of a time if not.
// Every case runs 3 repetitions of at least 0.05 s, whatever the command line asks, so that
// the sweeps add about two minutes to a run (the default cases keep the command line's).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/texton.h"
#include "work.h"

namespace landsight::bench {
namespace {

const std::vector<std::pair<int, int>> kSizes = {{160, 120}, {320, 240}, {640, 480}, {1280, 960}};

void set_work(benchmark::State& state, const Work& w) {
  state.counters["ops"] = w.ops;
  state.counters["bytes"] = w.bytes;
}

std::string size_name(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// ---- fast ---------------------------------------------------------------------------------
void fast_case(benchmark::State& state, Backend backend, int w, int h) {
  const Image& img = frame_pair(w, h).first;
  auto reference = make_fast(Backend::scalar);
  reference->configure(img.shape(), FastParams{});
  const auto want = reference->run(img.view());
  const std::vector<Corner> expected(want.begin(), want.end());
  auto fast = make_fast(backend);
  fast->configure(img.shape(), FastParams{});
  const auto got = fast->run(img.view());
  if (std::vector<Corner>(got.begin(), got.end()) != expected) {
    state.SkipWithError("corners differ from fast/scalar");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fast->run(img.view()).data());
  state.counters["corners"] = static_cast<double>(expected.size());
  set_work(state, fast_work(w, h, static_cast<double>(expected.size())));
}

// ---- lk -----------------------------------------------------------------------------------
// n == 0: the selected corners (paper settings, 25); otherwise up to n of FAST's corners, every
// k-th so that they spread over the frame.
std::vector<Point2f> points_of(const Image& img, int n) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(img.shape(), FastParams{});
  const auto corners = fast->run(img.view());
  std::vector<Point2f> pts;
  if (n == 0) {
    CornerSelector selector;
    selector.configure(img.shape(), SelectParams{});
    for (const Corner& k : selector.select(corners)) pts.push_back({static_cast<float>(k.x), static_cast<float>(k.y)});
    return pts;
  }
  const std::size_t step = std::max<std::size_t>(1, corners.size() / static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < corners.size() && pts.size() < static_cast<std::size_t>(n); i += step)
    pts.push_back({static_cast<float>(corners[i].x), static_cast<float>(corners[i].y)});
  return pts;
}

struct Tracked {
  std::vector<Point2f> pos;
  std::vector<std::uint8_t> status;
};

Tracked track(LkStage& lk, const FramePair& pair, const std::vector<Point2f>& pts) {
  Tracked t{std::vector<Point2f>(pts.size()), std::vector<std::uint8_t>(pts.size())};
  lk.run(pair.first.view(), pair.second.view(), pts, t.pos, t.status);
  return t;
}

void lk_case(benchmark::State& state, Backend backend, int w, int h, int n) {
  const FramePair& pair = frame_pair(w, h);
  const std::vector<Point2f> pts = points_of(pair.first, n);
  const LkParams params;
  auto reference = make_lk(Backend::scalar);
  reference->configure(pair.first.shape(), params);
  const Tracked want = track(*reference, pair, pts);
  auto lk = make_lk(backend);
  lk->configure(pair.first.shape(), params);
  const Tracked got = track(*lk, pair, pts);
  bool same = want.status == got.status;
  if (backend == Backend::opencl) {
    for (std::size_t i = 0; same && i < pts.size(); ++i)
      same = !want.status[i] || std::hypot(static_cast<double>(want.pos[i].x) - got.pos[i].x,
                                           static_cast<double>(want.pos[i].y) - got.pos[i].y) <= 0.01;
  } else {
    same = same && std::memcmp(want.pos.data(), got.pos.data(), pts.size() * sizeof(Point2f)) == 0;
  }
  if (!same) {
    state.SkipWithError("tracked points differ from lk/scalar");
    return;
  }
  std::vector<Point2f> out(pts.size());
  std::vector<std::uint8_t> status(pts.size());
  for (auto _ : state) {
    lk->run(pair.first.view(), pair.second.view(), pts, out, status);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points"] = static_cast<double>(pts.size());
  set_work(state, lk_work(w, h, params.levels, params.window, static_cast<double>(pts.size())));
}

// ---- fit ----------------------------------------------------------------------------------
std::vector<FlowVector> flow_of(const FramePair& pair, int n) {
  const std::vector<Point2f> pts = points_of(pair.first, n);
  auto lk = make_lk(Backend::scalar);
  lk->configure(pair.first.shape(), LkParams{});
  const Tracked t = track(*lk, pair, pts);
  std::vector<FlowVector> flow;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (t.status[i]) flow.push_back({pts[i].x, pts[i].y, t.pos[i].x - pts[i].x, t.pos[i].y - pts[i].y});
  return flow;
}

bool fit_matches(const FitResult& want, const FitResult& got) {
  if (want.valid != got.valid || want.inliers_u != got.inliers_u || want.inliers_v != got.inliers_v) return false;
  if (!(std::abs(want.eps - got.eps) <= 1e-4)) return false;
  for (std::size_t k = 0; k < 5; ++k)
    for (auto [a, b] : {std::pair{want.pu[k], got.pu[k]}, std::pair{want.pv[k], got.pv[k]}})
      if (!(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)))) return false;
  return true;
}

void fit_case(benchmark::State& state, Backend backend, int n, int hypotheses) {
  const FramePair& pair = frame_pair(320, 240);
  const std::vector<FlowVector> flow = flow_of(pair, n);
  FitParams params;
  params.hypotheses = hypotheses;
  const Intrinsics camera = Intrinsics{}.resolved(320, 240);
  auto reference = make_fit(Backend::scalar);
  reference->configure(camera, params);
  const FitResult want = reference->run(flow, 1);
  auto fit = make_fit(backend);
  fit->configure(camera, params);
  if (!want.valid || !fit_matches(want, fit->run(flow, 1))) {
    state.SkipWithError("fit invalid, or differs from fit/scalar");
    return;
  }
  for (auto _ : state) {
    FitResult r = fit->run(flow, 1);
    benchmark::DoNotOptimize(r);
  }
  state.counters["points"] = static_cast<double>(flow.size());
  set_work(state, fit_work(static_cast<double>(flow.size()), hypotheses, 5));
}

// ---- texton -------------------------------------------------------------------------------
void texton_case(benchmark::State& state, Backend backend, int patches) {
  const AppearanceData& d = appearance_data(320, 240);
  const TextonDictionary& dict = d.dictionary;
  std::vector<PatchPosition> pos;
  if (patches == 0) {
    pos = all_patch_positions(d.colour.shape(), dict.patch_size);
  } else {
    pos.resize(static_cast<std::size_t>(patches));
    draw_patch_positions(0, 0, d.colour.width(), d.colour.height(), dict.patch_size, 1, pos);
  }
  const int count = static_cast<int>(pos.size());
  std::vector<std::uint16_t> labels(pos.size()), want_labels(pos.size());
  std::vector<float> hist(static_cast<std::size_t>(dict.textons)), want_hist(hist.size());
  auto reference = make_texton(Backend::scalar);
  reference->configure(d.colour.shape(), dict, count);
  reference->run(d.colour.view(), pos, want_labels, want_hist);
  auto stage = make_texton(backend);
  stage->configure(d.colour.shape(), dict, count);
  stage->run(d.colour.view(), pos, labels, hist);
  if (labels != want_labels || hist != want_hist) {
    state.SkipWithError("labels or histogram differ from texton/scalar");
    return;
  }
  for (auto _ : state) {
    stage->run(d.colour.view(), pos, labels, hist);
    benchmark::DoNotOptimize(hist.data());
  }
  state.counters["patches"] = count;
  set_work(state, texton_work(count, dict.textons, static_cast<int>(dict.texton_length())));
}

// ---- segment ------------------------------------------------------------------------------
// A w x h colour image made as bench_appearance_data.cpp makes its own (three real frames as the
// channels), labelled with the 320x240 dictionary: the same textons at every size, so that only
// the size changes along the sweep.
const Image& colour_of(int w, int h) {
  static std::vector<std::pair<std::pair<int, int>, Image>> cache;
  for (const auto& [key, img] : cache)
    if (key == std::pair{w, h}) return img;
  const FramePair& a = frame_pair(w, h);
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.at(x, y, 0) = a.first.at(x, y);
      img.at(x, y, 1) = a.second.at(x, y);
      img.at(x, y, 2) = a.first.at(w - 1 - x, y);
    }
  cache.emplace_back(std::pair{w, h}, std::move(img));
  return cache.back().second;
}

void segment_case(benchmark::State& state, Backend backend, int w, int h) {
  const AppearanceData& d = appearance_data(320, 240);
  const Image& img = colour_of(w, h);
  SegmentParams params;
  params.mode = SegmentMode::exact;
  auto run_once = [&](SegmentStage& s, std::vector<float>& map) {
    s.configure(img.shape(), d.dictionary, d.regression, params);
    map.assign(static_cast<std::size_t>(s.grid().rows) * s.grid().cols, 0.0f);
    s.run(img.view(), map);
  };
  auto reference = make_segment(Backend::scalar);
  std::vector<float> want, map;
  run_once(*reference, want);
  auto stage = make_segment(backend);
  run_once(*stage, map);
  const auto a = reference->labels(), b = stage->labels();
  if (map != want || !std::equal(a.begin(), a.end(), b.begin(), b.end())) {
    state.SkipWithError("map or label grid differs from segment/scalar");
    return;
  }
  for (auto _ : state) {
    stage->run(img.view(), map);
    benchmark::DoNotOptimize(map.data());
  }
  state.counters["windows"] = static_cast<double>(map.size());
  set_work(state, segment_exact_work(w, h, 3, d.dictionary.patch_size, d.dictionary.textons, params.window,
                                     params.stride));
}

bool has_lk(Backend b) {
  try {
    make_lk(b);
    return true;
  } catch (const Error&) {
    return false;
  }
}

void add(const std::string& name, Backend b, benchmark::TimeUnit unit, std::function<void(benchmark::State&)> fn) {
  auto* bm = benchmark::RegisterBenchmark(name.c_str(), [fn = std::move(fn)](benchmark::State& s) { fn(s); });
  bm->Unit(unit)->Repetitions(3)->MinTime(0.05);
  if (b == Backend::opencl) bm->UseRealTime();
}

}  // namespace

void register_scaling_benchmarks() {
  const auto us = benchmark::kMicrosecond;
  for (Backend b : stage_ports("fast")) {
    if (!backend_status(b).available) continue;
    const std::string bn(backend_name(b));
    for (auto [w, h] : kSizes)
      add("scaling/fast/" + bn + "/" + size_name(w, h), b, us, [b, w = w, h = h](auto& s) { fast_case(s, b, w, h); });
    if (has_lk(b)) {
      for (auto [w, h] : kSizes)
        add("scaling/lk/" + bn + "/" + size_name(w, h) + "/25selected", b, us,
            [b, w = w, h = h](auto& s) { lk_case(s, b, w, h, 0); });
      for (int n : {25, 50, 100, 200, 400})
        add("scaling/lk/" + bn + "/320x240/" + std::to_string(n) + "corners", b, us,
            [b, n](auto& s) { lk_case(s, b, 320, 240, n); });
    }
  }
  for (Backend b : stage_ports("fit")) {
    if (!backend_status(b).available) continue;
    const std::string bn(backend_name(b));
    for (int n : {25, 50, 100, 200, 400})
      add("scaling/fit/" + bn + "/320x240/" + std::to_string(n) + "points/30hypotheses", b, us,
          [b, n](auto& s) { fit_case(s, b, n, 30); });
    for (int hyp : {10, 100, 300})
      add("scaling/fit/" + bn + "/320x240/25points/" + std::to_string(hyp) + "hypotheses", b, us,
          [b, hyp](auto& s) { fit_case(s, b, 25, hyp); });
  }
  for (Backend b : stage_ports("texton")) {
    if (!backend_status(b).available) continue;
    const std::string bn(backend_name(b));
    // 0: every position of the 6x6 patch (the dictionary's size), 315 x 235.
    for (int k : {25, 100, 400, 1600, 6400, 25600, 0})
      add("scaling/texton/" + bn + "/320x240/" + std::to_string(k ? k : (320 - 6 + 1) * (240 - 6 + 1)) + "patches", b, us,
          [b, k](auto& s) { texton_case(s, b, k); });
  }
  for (Backend b : stage_ports("segment")) {
    if (!backend_status(b).available) continue;
    const std::string bn(backend_name(b));
    for (auto [w, h] : kSizes)
      add("scaling/segment/" + bn + "/" + size_name(w, h) + "/exact", b, benchmark::kMillisecond,
          [b, w = w, h = h](auto& s) { segment_case(s, b, w, h); });
  }
}

}  // namespace landsight::bench
