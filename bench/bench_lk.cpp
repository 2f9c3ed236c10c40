// lk/scalar/<W>x<H> and the peer opencv/lk/<W>x<H>: 25 points (the selected FAST corners of the
// first frame, paper settings), window 21, 3 levels above the base, 30 iterations / 0.01 px,
// pyramid construction included in both. Before timing, lk/scalar and cv::calcOpticalFlowPyrLK
// must agree (status on every point, positions within kAgreePx) or the case reports an error.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include <opencv2/video/tracking.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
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

void lk_scalar(benchmark::State& state, int w, int h) {
  const FramePair& pair = frame_pair(w, h);
  const LkCase c = make_case(pair.first);
  if (const std::string why = compare_with_opencv(pair, c); !why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  auto lk = make_lk(Backend::scalar);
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
  for (auto [w, h] : kResolutions) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    benchmark::RegisterBenchmark(("lk/scalar/" + size).c_str(),
                                 [w = w, h = h](benchmark::State& s) { lk_scalar(s, w, h); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("opencv/lk/" + size).c_str(),
                                 [w = w, h = h](benchmark::State& s) { opencv_lk(s, w, h); })
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace landsight::bench
