// fast against cv::FAST(TYPE_9_16) on real frames (ris-downward): fast/scalar first, then every
// available non-scalar backend (real-image equivalence), also on a 640x480 resize of a frame.
//
// What cv::FAST reports, checked on its output: with nonmaxSuppression the response is the
// score (the largest threshold at which the pixel is still a corner); without it the response
// is 0 (OpenCV computes no score then). So with NMS (x, y, score) are compared directly; without
// NMS the positions are compared, and each score s is checked through cv::FAST itself: the pixel
// is among cv::FAST's corners at threshold s and not at s + 1.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "landsight/error.h"
#include "landsight/fast.h"
#include "test_support.h"

namespace landsight {
namespace {

constexpr int kFramesUsed = 4;

std::vector<std::string> frame_paths() {
  const std::string dir = test::shared_data("ris-downward/frames");
  std::vector<std::string> paths;
  if (dir.empty()) return paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".png") paths.push_back(entry.path().string());
  std::sort(paths.begin(), paths.end());
  // Spread over the sequence: different ground, different motion blur.
  std::vector<std::string> picked;
  for (int i = 0; i < kFramesUsed && !paths.empty(); ++i)
    picked.push_back(paths[paths.size() * static_cast<std::size_t>(i) / kFramesUsed]);
  return picked;
}

GreyView view_of(const cv::Mat& m) {
  return GreyView{m.data, m.cols, m.rows, 1, static_cast<std::ptrdiff_t>(m.step[0])};
}

std::vector<Corner> cv_fast(const cv::Mat& grey, int t, bool nonmax) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(grey, kps, t, nonmax, cv::FastFeatureDetector::TYPE_9_16);
  std::vector<Corner> out;
  out.reserve(kps.size());
  for (const auto& k : kps)
    out.push_back(
        {static_cast<int>(k.pt.x), static_cast<int>(k.pt.y), static_cast<int>(k.response)});
  std::sort(out.begin(), out.end(),
            [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  return out;
}

std::vector<Corner> run_backend(Backend b, const GreyView& img, int t, bool nonmax) {
  auto stage = make_fast(b);
  stage->configure(img.shape(), FastParams{t, nonmax});
  const auto s = stage->run(img);
  return {s.begin(), s.end()};
}

std::vector<std::pair<int, int>> positions(const std::vector<Corner>& c) {
  std::vector<std::pair<int, int>> p;
  for (const Corner& k : c) p.emplace_back(k.x, k.y);
  return p;
}

// Each frame as 8-bit grey; plus, for the backend test, a 640x480 resize of the first.
std::vector<std::pair<std::string, cv::Mat>> load_frames(bool with_resized) {
  std::vector<std::pair<std::string, cv::Mat>> frames;
  for (const auto& p : frame_paths()) {
    cv::Mat m = cv::imread(p, cv::IMREAD_GRAYSCALE);
    if (!m.empty()) frames.emplace_back(std::filesystem::path(p).filename().string(), m);
  }
  if (with_resized && !frames.empty()) {
    cv::Mat big;
    cv::resize(frames.front().second, big, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
    frames.emplace_back(frames.front().first + "@640x480", big);
  }
  return frames;
}

TEST(FastOpenCV, ScalarMatchesCvFastWithNonmax) {
  const auto frames = load_frames(true);
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward/frames not found";
  std::size_t compared = 0;
  for (const auto& [name, m] : frames) {
    for (int t : {10, 20, 40}) {
      const auto expect = cv_fast(m, t, true);
      const auto got = run_backend(Backend::scalar, view_of(m), t, true);
      compared += expect.size();
      EXPECT_EQ(got, expect) << name << " t " << t;
      if (t == 20) {
        EXPECT_GT(expect.size(), 10u) << name << ": expected a textured frame";
      }
    }
  }
  std::cout << "[ info ] scalar vs cv::FAST (nms): " << compared << " corners compared\n";
}

TEST(FastOpenCV, ScalarMatchesCvFastWithoutNonmax) {
  const auto frames = load_frames(false);
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward/frames not found";
  std::size_t compared = 0;
  for (const auto& [name, m] : frames) {
    for (int t : {10, 20, 40}) {
      const auto expect = cv_fast(m, t, false);
      const auto got = run_backend(Backend::scalar, view_of(m), t, false);
      compared += expect.size();
      EXPECT_EQ(positions(got), positions(expect)) << name << " t " << t;
      for (const Corner& c : got) EXPECT_GE(c.score, t);
    }
    // Scores without NMS, through cv::FAST: the corners at threshold t' are exactly those whose
    // score is >= t' (score = largest threshold at which a pixel is a corner).
    const auto all = run_backend(Backend::scalar, view_of(m), 10, false);
    for (int t2 : {11, 15, 20, 27, 40, 60, 100}) {
      std::vector<std::pair<int, int>> expect_pos;
      for (const Corner& c : all)
        if (c.score >= t2) expect_pos.emplace_back(c.x, c.y);
      EXPECT_EQ(expect_pos, positions(cv_fast(m, t2, false))) << name << " t' " << t2;
    }
  }
  std::cout << "[ info ] scalar vs cv::FAST (no nms): " << compared << " corners compared\n";
}

class FastOpenCVBackends : public ::testing::TestWithParam<Backend> {};

TEST_P(FastOpenCVBackends, RealFramesMatchCvFast) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const auto frames = load_frames(true);
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward/frames not found";
  std::size_t compared = 0, mismatches = 0;
  for (const auto& [name, m] : frames) {
    for (int t : {10, 20, 40}) {
      const auto expect = cv_fast(m, t, true);
      const auto got = run_backend(b, view_of(m), t, true);
      compared += expect.size();
      if (got != expect) ++mismatches;
      EXPECT_EQ(got, expect) << name << " t " << t;
      // Without NMS: positions from cv::FAST, scores from the scalar reference.
      const auto all = run_backend(b, view_of(m), t, false);
      EXPECT_EQ(positions(all), positions(cv_fast(m, t, false))) << name << " t " << t;
      EXPECT_EQ(all, run_backend(Backend::scalar, view_of(m), t, false)) << name << " t " << t;
    }
  }
  std::cout << "[ info ] fast/" << backend_name(b) << " vs cv::FAST: " << compared
            << " corners compared, " << mismatches << " mismatching cases\n";
}

std::vector<Backend> non_scalar() { return test::non_scalar_backends("fast"); }

INSTANTIATE_TEST_SUITE_P(Backends, FastOpenCVBackends, ::testing::ValuesIn(non_scalar()),
                         test::BackendName());

}  // namespace
}  // namespace landsight
