// lk/<backend>/<W>x<H> for every backend that has lk, and the peer opencv/lk/<W>x<H>: 25 points
// (the selected FAST corners of the first frame, paper settings), window 21, 3 levels above the
// base, 30 iterations / 0.01 px, pyramid construction included in all. Before timing, lk/scalar
// and cv::calcOpticalFlowPyrLK must agree (status on every point, positions within kAgreePx),
// every CPU backend must give lk/scalar's output bit for bit and lk/opencl must meet its contract
// (status identical, positions within 0.01 px: with 25 points, 99 % means every point), or the
// case reports an error.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/video/tracking.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/error.h"
#include "landsight/fast.h"
#include "landsight/lk.h"

namespace landsight::bench {
namespace {

constexpr double kAgreePx = 0.05;

struct LkCase {
  std::vector<Point2f> points;
  std::vector<cv::Point2f> cv_points;
};

LkCase make_case(const Image& img) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(img.shape(), FastParams{});
  CornerSelector selector;
  selector.configure(img.shape(), SelectParams{});
  LkCase c;
  for (const Corner& k : selector.select(fast->run(img.view()))) {
    c.points.push_back({static_cast<float>(k.x), static_cast<float>(k.y)});
    c.cv_points.emplace_back(static_cast<float>(k.x), static_cast<float>(k.y));
  }
  return c;
}

cv::Mat as_mat(const Image& img) {
  return cv::Mat(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()));
}

void run_opencv(const FramePair& pair, const LkCase& c, std::vector<cv::Point2f>& next,
                std::vector<std::uint8_t>& status) {
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(as_mat(pair.first), as_mat(pair.second), c.cv_points, next, status, err,
                           cv::Size(21, 21), 3,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
                           0, 1e-4);
}

// Empty when lk/scalar and OpenCV agree, else what differs.
std::string compare_with_opencv(const FramePair& pair, const LkCase& c) {
  auto lk = make_lk(Backend::scalar);
  LkParams params;
  lk->configure(pair.first.shape(), params);
  std::vector<Point2f> ours(c.points.size());
  std::vector<std::uint8_t> our_status(c.points.size());
  lk->run(pair.first.view(), pair.second.view(), c.points, ours, our_status);
  std::vector<cv::Point2f> theirs;
  std::vector<std::uint8_t> their_status;
  run_opencv(pair, c, theirs, their_status);
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    if ((our_status[i] != 0) != (their_status[i] != 0)) return "status differs from OpenCV";
    if (our_status[i] && std::hypot(ours[i].x - theirs[i].x, ours[i].y - theirs[i].y) > kAgreePx)
      return "position differs from OpenCV by more than 0.05 px";
  }
  return {};
}

struct LkOutput {
  std::vector<Point2f> pos;
  std::vector<std::uint8_t> status;
};

LkOutput run_backend(Backend backend, const FramePair& pair, const LkCase& c) {
  auto lk = make_lk(backend);
  lk->configure(pair.first.shape(), LkParams{});
  LkOutput out{std::vector<Point2f>(c.points.size()), std::vector<std::uint8_t>(c.points.size())};
  lk->run(pair.first.view(), pair.second.view(), c.points, out.pos, out.status);
  return out;
}

// Empty when `backend` gives exactly lk/scalar's positions (every bit) and status, else what differs.
std::string compare_with_scalar(Backend backend, const FramePair& pair, const LkCase& c) {
  const LkOutput want = run_backend(Backend::scalar, pair, c);
  const LkOutput got = run_backend(backend, pair, c);
  if (want.status != got.status) return "status differs from lk/scalar";
  if (backend == Backend::opencl) {
    for (std::size_t i = 0; i < want.pos.size(); ++i)
      if (want.status[i] && !(std::hypot(static_cast<double>(want.pos[i].x) - got.pos[i].x,
                                         static_cast<double>(want.pos[i].y) - got.pos[i].y) <= 0.01))
        return "position differs from lk/scalar by more than 0.01 px";
    return {};
  }
  if (std::memcmp(want.pos.data(), got.pos.data(), want.pos.size() * sizeof(Point2f)) != 0)
    return "positions differ from lk/scalar (not bit-identical)";
  return {};
}

void lk_backend(benchmark::State& state, Backend backend, int w, int h) {
  const FramePair& pair = frame_pair(w, h);
  const LkCase c = make_case(pair.first);
  const std::string why = backend == Backend::scalar ? compare_with_opencv(pair, c)
                                                     : compare_with_scalar(backend, pair, c);
  if (!why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  auto lk = make_lk(backend);
  lk->configure(pair.first.shape(), LkParams{});
  std::vector<Point2f> out(c.points.size());
  std::vector<std::uint8_t> status(c.points.size());
  for (auto _ : state) {
    lk->run(pair.first.view(), pair.second.view(), c.points, out, status);
    benchmark::DoNotOptimize(out.data());
  }
  int tracked = 0;
  for (auto s : status) tracked += s;
  state.counters["points"] = static_cast<double>(c.points.size());
  state.counters["tracked"] = tracked;
}

void opencv_lk(benchmark::State& state, int w, int h) {
  const FramePair& pair = frame_pair(w, h);
  const LkCase c = make_case(pair.first);
  if (const std::string why = compare_with_opencv(pair, c); !why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  std::vector<cv::Point2f> next;
  std::vector<std::uint8_t> status;
  for (auto _ : state) {
    run_opencv(pair, c, next, status);
    benchmark::DoNotOptimize(next.data());
  }
  int tracked = 0;
  for (auto s : status) tracked += s;
  state.counters["points"] = static_cast<double>(c.points.size());
  state.counters["tracked"] = tracked;
}

}  // namespace

void register_lk_benchmarks() {
  for (auto [w, h] : resolutions()) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (Backend b : kAllBackends) {
      if (!backend_status(b).available) continue;
      try {
        make_lk(b);  // available, but does it have lk?
      } catch (const Error&) {
        continue;
      }
      auto* bm = benchmark::RegisterBenchmark(
          ("lk/" + std::string(backend_name(b)) + "/" + size).c_str(),
          [b, w = w, h = h](benchmark::State& s) { lk_backend(s, b, w, h); });
      bm->Unit(benchmark::kMicrosecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
    benchmark::RegisterBenchmark(("opencv/lk/" + size).c_str(),
                                 [w = w, h = h](benchmark::State& s) { opencv_lk(s, w, h); })
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace landsight::bench
