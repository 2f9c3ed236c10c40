// Every non-scalar lk and fit port against the scalar reference on real downward-camera frames
// (shared data ris-downward): lk on goodFeaturesToTrack + FAST points, 1 and 3 frames apart, at
// 320x240 and upscaled to 640x480, the backend reading sub-image views (stride != width) and run
// twice on one object; fit on the flow lk/scalar measures between those frames. Contracts of
// DESIGN.md: lk positions within 0.01 px for >= 99 % of the points scalar tracks and status
// identical for >= 99 %; fit with the same inlier counts, parameters and eps within 1e-4 px.
// Prints the worst deviations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "landsight/backend.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "test_support.h"

namespace landsight {
namespace {

GreyView view_of(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, 1, static_cast<std::ptrdiff_t>(m.step)};
}

std::vector<std::string> frame_files() {
  const std::string dir = test::shared_data("ris-downward/frames");
  std::vector<std::string> files;
  if (dir.empty()) return files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<Point2f> features(const cv::Mat& img) {
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(img, pts, 300, 0.005, 5);
  std::vector<cv::KeyPoint> kps;
  cv::FAST(img, kps, 20, true);
  for (std::size_t i = 0; i < kps.size() && i < 200; ++i) pts.push_back(kps[i].pt);
  std::vector<Point2f> out;
  for (const cv::Point2f& p : pts) out.push_back({p.x, p.y});
  return out;
}

std::vector<Backend> ports_of(const char* stage) {
  std::vector<Backend> out;
  for (Backend b : stage_ports(stage))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

struct Pair {
  cv::Mat a, b;
};

// Frame pairs spread over the sequence: 1 and 3 frames apart, optionally upscaled.
std::vector<Pair> frame_pairs(const std::vector<std::string>& files, bool upscale) {
  std::vector<Pair> pairs;
  const std::size_t step = std::max<std::size_t>(1, files.size() / 6);
  for (std::size_t start = 0; start + 3 < files.size(); start += step) {
    for (std::size_t gap : {1, 3}) {
      Pair p{cv::imread(files[start], cv::IMREAD_GRAYSCALE),
             cv::imread(files[start + gap], cv::IMREAD_GRAYSCALE)};
      if (upscale) {
        cv::resize(p.a, p.a, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
        cv::resize(p.b, p.b, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
      }
      pairs.push_back(p);
    }
  }
  return pairs;
}

class LkPortsOnRealFrames : public ::testing::TestWithParam<Backend> {};

TEST_P(LkPortsOnRealFrames, WithinTheContractOfScalar) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const std::vector<std::string> files = frame_files();
  if (files.size() < 10) GTEST_SKIP() << "shared data ris-downward/frames not found (or < 10 frames)";
  for (bool upscale : {false, true}) {
    std::size_t points = 0, tracked = 0, status_differs = 0, far = 0, differ = 0;
    double worst = 0;
    for (const Pair& p : frame_pairs(files, upscale)) {
      ASSERT_FALSE(p.a.empty());
      const std::vector<Point2f> pts = features(p.a);
      LkParams params;
      params.max_points = static_cast<int>(pts.size());
      auto reference = make_lk(Backend::scalar);
      reference->configure({p.a.cols, p.a.rows}, params);
      std::vector<Point2f> want(pts.size());
      std::vector<std::uint8_t> want_status(pts.size());
      reference->run(view_of(p.a), view_of(p.b), pts, want, want_status);

      const auto va = test::embed_in_larger(view_of(p.a), 3, 1);
      const auto vb = test::embed_in_larger(view_of(p.b), 3, 2);
      auto stage = make_lk(backend);
      stage->configure({p.a.cols, p.a.rows}, params);
      for (int rep = 0; rep < 2; ++rep) {
        std::vector<Point2f> got(pts.size(), Point2f{-1, -1});
        std::vector<std::uint8_t> got_status(pts.size(), 7);
        stage->run(va.view, vb.view, pts, got, got_status);
        for (std::size_t i = 0; i < pts.size(); ++i) {
          ++points;
          status_differs += want_status[i] != got_status[i] ? 1 : 0;
          differ += want[i].x != got[i].x || want[i].y != got[i].y ? 1 : 0;
          if (!want_status[i]) continue;
          ++tracked;
          const double d = std::hypot(static_cast<double>(want[i].x) - got[i].x,
                                      static_cast<double>(want[i].y) - got[i].y);
          worst = std::max(worst, d);
          far += d <= 0.01 ? 0 : 1;
        }
      }
    }
    std::printf("lk/%s vs lk/scalar on ris-downward %s: %zu points (%zu tracked), %zu differ in "
                "status, %zu by > 0.01 px, %zu in any bit, worst deviation %.3g px\n",
                std::string(backend_name(backend)).c_str(), upscale ? "640x480" : "320x240",
                points, tracked, status_differs, far, differ, worst);
    ASSERT_GT(tracked, 1000u);
    EXPECT_LE(static_cast<double>(status_differs), 0.01 * static_cast<double>(points));
    EXPECT_LE(static_cast<double>(far), 0.01 * static_cast<double>(tracked));
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, LkPortsOnRealFrames, ::testing::ValuesIn(ports_of("lk")),
                         test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(LkPortsOnRealFrames);

class FitPortsOnRealFlow : public ::testing::TestWithParam<Backend> {};

TEST_P(FitPortsOnRealFlow, SameWinnerAsScalar) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const std::vector<std::string> files = frame_files();
  if (files.size() < 10) GTEST_SKIP() << "shared data ris-downward/frames not found (or < 10 frames)";
  int fits = 0, identical = 0;
  double worst_eps = 0;
  for (const Pair& p : frame_pairs(files, false)) {
    const std::vector<Point2f> pts = features(p.a);
    LkParams lp;
    lp.max_points = static_cast<int>(pts.size());
    auto lk = make_lk(Backend::scalar);
    lk->configure({p.a.cols, p.a.rows}, lp);
    std::vector<Point2f> next(pts.size());
    std::vector<std::uint8_t> status(pts.size());
    lk->run(view_of(p.a), view_of(p.b), pts, next, status);
    std::vector<FlowVector> flow;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (status[i]) flow.push_back({pts[i].x, pts[i].y, next[i].x - pts[i].x, next[i].y - pts[i].y});
    const Intrinsics cam = Intrinsics{}.resolved(p.a.cols, p.a.rows);
    for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
      for (double threshold : {0.5, 0.1}) {
        FitParams fp;
        fp.model = model;
        fp.inlier_threshold = threshold;
        fp.max_points = static_cast<int>(flow.size());
        auto reference = make_fit(Backend::scalar);
        reference->configure(cam, fp);
        auto stage = make_fit(backend);
        stage->configure(cam, fp);
        for (std::uint64_t seed : {1u, 2u}) {
          const FitResult want = reference->run(flow, seed);
          for (int rep = 0; rep < 2; ++rep) {
            const FitResult got = stage->run(flow, seed);
            ++fits;
            ASSERT_EQ(want.valid, got.valid);
            EXPECT_EQ(want.inliers_u, got.inliers_u);
            EXPECT_EQ(want.inliers_v, got.inliers_v);
            EXPECT_LE(std::abs(want.eps - got.eps), 1e-4);
            worst_eps = std::max(worst_eps, std::abs(want.eps - got.eps));
            bool same = want.eps == got.eps;
            for (std::size_t k = 0; k < 5; ++k) {
              EXPECT_NEAR(want.pu[k], got.pu[k], 1e-9 * std::max(1.0, std::abs(want.pu[k])));
              EXPECT_NEAR(want.pv[k], got.pv[k], 1e-9 * std::max(1.0, std::abs(want.pv[k])));
              same = same && want.pu[k] == got.pu[k] && want.pv[k] == got.pv[k];
            }
            identical += same ? 1 : 0;
          }
        }
      }
    }
  }
  std::printf("fit/%s vs fit/scalar on ris-downward flow: %d fits, %d bit-identical, worst |eps "
              "difference| %.3g px\n",
              std::string(backend_name(backend)).c_str(), fits, identical, worst_eps);
  EXPECT_GT(fits, 0);
}

INSTANTIATE_TEST_SUITE_P(Backends, FitPortsOnRealFlow, ::testing::ValuesIn(ports_of("fit")),
                         test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FitPortsOnRealFlow);

}  // namespace
}  // namespace landsight
