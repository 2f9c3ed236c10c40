// lk/scalar and its pyramid against OpenCV: cv::pyrDown / cv::buildOpticalFlowPyramid bit-exact,
// cv::calcOpticalFlowPyrLK on real downward-camera frames (ris-downward), and accuracy against
// the truth on a rendered sub-pixel shift.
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
#include <opencv2/video/tracking.hpp>

#include "core/pyramid.h"
#include "landsight/lk.h"
#include "test_support.h"

namespace landsight {
namespace {

GreyView view_of(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, 1, static_cast<std::ptrdiff_t>(m.step)};
}

cv::Mat mat_of(const Image& img) {
  return cv::Mat(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()),
                 static_cast<std::size_t>(img.stride()))
      .clone();
}

// ---------------------------------------------------------------------------------------------
// Pyramid

TEST(LkOpenCv, PyrDownIsBitExact) {
  for (cv::Size s : {cv::Size(320, 240), cv::Size(321, 241), cv::Size(37, 23), cv::Size(6, 5),
                     cv::Size(3, 3), cv::Size(640, 480)}) {
    const cv::Mat src = mat_of(test::textured_image(s.width, s.height, 5u + static_cast<unsigned>(s.width)));
    cv::Mat want;
    cv::pyrDown(src, want);
    Image got(want.cols, want.rows);
    std::vector<std::uint16_t> tmp(static_cast<std::size_t>(s.width) + 4);
    pyr_down(view_of(src), got.data(), got.stride(), tmp.data());
    ASSERT_EQ(cv::norm(want, mat_of(got), cv::NORM_INF), 0.0) << s.width << "x" << s.height;
  }
}

TEST(LkOpenCv, PyramidMatchesBuildOpticalFlowPyramid) {
  struct Case {
    cv::Size size;
    int max_level, window;
  };
  for (const Case& c : {Case{{320, 240}, 3, 21}, Case{{320, 240}, 8, 21}, Case{{640, 480}, 8, 15},
                        Case{{101, 77}, 5, 9}, Case{{44, 100}, 3, 21}, Case{{42, 100}, 3, 21},
                        Case{{30, 30}, 3, 31}}) {
    const cv::Mat src = mat_of(test::textured_image(c.size.width, c.size.height, 9));
    std::vector<cv::Mat> pyr;
    const int cv_levels = cv::buildOpticalFlowPyramid(src, pyr, cv::Size(c.window, c.window),
                                                      c.max_level, false);
    Pyramid ours;
    ours.configure({src.cols, src.rows}, c.max_level, c.window);
    ours.build(view_of(src));
    ASSERT_EQ(ours.levels(), cv_levels) << c.size.width << "x" << c.size.height << " window "
                                        << c.window;
    ASSERT_EQ(static_cast<int>(pyr.size()), cv_levels + 1);
    for (int l = 1; l <= cv_levels; ++l) {
      const GreyView& v = ours.level(l);
      const cv::Mat got(v.height, v.width, CV_8UC1, const_cast<std::uint8_t*>(v.data),
                        static_cast<std::size_t>(v.stride));
      ASSERT_EQ(got.size(), pyr[static_cast<std::size_t>(l)].size());
      ASSERT_EQ(cv::norm(got, pyr[static_cast<std::size_t>(l)], cv::NORM_INF), 0.0) << "level " << l;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Tracking vs cv::calcOpticalFlowPyrLK

struct Agreement {
  std::size_t points = 0, status_same = 0, both_tracked = 0;
  std::vector<double> deviations;  // |ours - OpenCV| where both tracked, px
};

void compare_with_opencv(const cv::Mat& a, const cv::Mat& b, const std::vector<cv::Point2f>& cv_pts,
                         const LkParams& params, Agreement& agg) {
  std::vector<cv::Point2f> cv_next;
  std::vector<std::uint8_t> cv_status;
  std::vector<float> cv_err;
  cv::calcOpticalFlowPyrLK(a, b, cv_pts, cv_next, cv_status, cv_err,
                           cv::Size(params.window, params.window), params.levels,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                            params.max_iterations, params.epsilon),
                           0, params.min_eigenvalue);
  auto lk = make_lk(Backend::scalar);
  lk->configure({a.cols, a.rows}, params);
  std::vector<Point2f> pts(cv_pts.size()), next(cv_pts.size());
  std::vector<std::uint8_t> status(cv_pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = {cv_pts[i].x, cv_pts[i].y};
  lk->run(view_of(a), view_of(b), pts, next, status);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ++agg.points;
    const bool ours = status[i] != 0, theirs = cv_status[i] != 0;
    if (ours == theirs) ++agg.status_same;
    if (ours && theirs) {
      ++agg.both_tracked;
      agg.deviations.push_back(std::hypot(next[i].x - cv_next[i].x, next[i].y - cv_next[i].y));
      if (agg.deviations.back() > 0.01)
        std::printf("  deviation at (%.3f, %.3f): ours (%.4f, %.4f), OpenCV (%.4f, %.4f)\n",
                    pts[i].x, pts[i].y, next[i].x, next[i].y, cv_next[i].x, cv_next[i].y);
    }
  }
}

std::vector<cv::Point2f> features(const cv::Mat& img) {
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(img, pts, 300, 0.005, 5);
  // FAST corners too: they sit on sharper structure, nearer the borders.
  std::vector<cv::KeyPoint> kps;
  cv::FAST(img, kps, 20, true);
  for (std::size_t i = 0; i < kps.size() && i < 200; ++i) pts.push_back(kps[i].pt);
  return pts;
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

// Prints and checks the agreement; the bounds are a little above what was measured (bit-exact
// positions and identical status on every point so far; see lk_scalar.cpp).
void report(const char* what, const Agreement& agg) {
  ASSERT_GT(agg.both_tracked, 100u) << what;
  std::vector<double> d = agg.deviations;
  std::sort(d.begin(), d.end());
  const double median = d[d.size() / 2], p99 = d[d.size() * 99 / 100], worst = d.back();
  const double agree = static_cast<double>(agg.status_same) / static_cast<double>(agg.points);
  std::size_t over = 0;
  for (double v : d) over += v > 0.01 ? 1 : 0;
  std::printf("lk vs OpenCV, %s: %zu points, status agreement %.4f, both tracked %zu; deviation "
              "median %.2e px, 99%% %.2e px, max %.2e px, %zu above 0.01 px\n",
              what, agg.points, agree, agg.both_tracked, median, p99, worst, over);
  EXPECT_GE(agree, 0.995) << what;
  EXPECT_LE(median, 1e-4) << what;
  EXPECT_LT(worst, 0.02) << what;
}

TEST(LkOpenCv, AgreesWithCalcOpticalFlowPyrLkOnRealFrames) {
  const std::vector<std::string> files = frame_files();
  if (files.size() < 10) GTEST_SKIP() << "shared data ris-downward/frames not found (or < 10 frames)";
  LkParams params;  // defaults: window 21, 3 levels, 30 iterations / 0.01 px, min eig 1e-4
  Agreement agg;
  const std::size_t step = std::max<std::size_t>(1, files.size() / 12);
  for (std::size_t start = 0; start + 5 < files.size(); start += step) {
    const cv::Mat a = cv::imread(files[start], cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(a.empty()) << files[start];
    const std::vector<cv::Point2f> pts = features(a);
    for (std::size_t gap : {1, 2, 5}) {
      const cv::Mat b = cv::imread(files[start + gap], cv::IMREAD_GRAYSCALE);
      ASSERT_EQ(a.size(), b.size());
      compare_with_opencv(a, b, pts, params, agg);
    }
  }
  report("320x240 defaults, 1/2/5 frames apart", agg);
}

TEST(LkOpenCv, AgreesAcrossWindowsLevelsAndResolutions) {
  const std::vector<std::string> files = frame_files();
  if (files.size() < 10) GTEST_SKIP() << "shared data ris-downward/frames not found (or < 10 frames)";
  struct Case {
    int window, levels, iterations;
    double epsilon;
    bool upscale;  // 640x480 (frames resized), the other benchmark resolution
  };
  for (const Case& c : {Case{21, 3, 30, 0.01, true}, Case{7, 2, 30, 0.01, false},
                        Case{9, 3, 10, 0.03, false}, Case{15, 4, 30, 0.01, false},
                        Case{31, 1, 20, 0.001, false}, Case{21, 0, 30, 0.01, false}}) {
    Agreement agg;
    for (std::size_t start = 0; start + 3 < files.size(); start += files.size() / 5) {
      cv::Mat a = cv::imread(files[start], cv::IMREAD_GRAYSCALE);
      cv::Mat b = cv::imread(files[start + 3], cv::IMREAD_GRAYSCALE);
      if (c.upscale) {
        cv::resize(a, a, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
        cv::resize(b, b, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
      }
      LkParams params;
      params.window = c.window;
      params.levels = c.levels;
      params.max_iterations = c.iterations;
      params.epsilon = c.epsilon;
      compare_with_opencv(a, b, features(a), params, agg);
    }
    char what[96];
    std::snprintf(what, sizeof what, "%s window %d levels %d iterations %d eps %g",
                  c.upscale ? "640x480" : "320x240", c.window, c.levels, c.iterations, c.epsilon);
    report(what, agg);
  }
}

// ---------------------------------------------------------------------------------------------
// Accuracy against the truth: ours must be as accurate as OpenCV's.

double texture(double x, double y) {
  return 128.0 + 30.0 * std::sin(0.17 * x + 0.05 * y + 0.3) + 25.0 * std::sin(-0.04 * x + 0.21 * y + 1.1) +
         20.0 * std::sin(0.11 * x - 0.13 * y + 2.0) + 12.0 * std::sin(0.27 * x + 0.19 * y + 0.7) +
         10.0 * std::sin(-0.23 * x + 0.31 * y + 2.9);
}

cv::Mat render(int w, int h, double dx, double dy) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(texture(x - dx, y - dy));
  return m;
}

TEST(LkOpenCv, KnownShiftAtLeastAsAccurateAsOpenCv) {
  const int w = 320, h = 240;
  for (cv::Point2d shift : {cv::Point2d(1.37, -0.62), cv::Point2d(7.3, 4.1)}) {
    const cv::Mat a = render(w, h, 0, 0), b = render(w, h, shift.x, shift.y);
    std::vector<cv::Point2f> pts;
    for (int y = 20; y < h - 20; y += 12)
      for (int x = 20; x < w - 20; x += 12) pts.emplace_back(x + 0.3f, y + 0.6f);
    LkParams params;
    std::vector<cv::Point2f> cv_next;
    std::vector<std::uint8_t> cv_status;
    std::vector<float> cv_err;
    cv::calcOpticalFlowPyrLK(a, b, pts, cv_next, cv_status, cv_err, cv::Size(21, 21), 3,
                             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
                             0, 1e-4);
    auto lk = make_lk(Backend::scalar);
    lk->configure({w, h}, params);
    std::vector<Point2f> in(pts.size()), next(pts.size());
    std::vector<std::uint8_t> status(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) in[i] = {pts[i].x, pts[i].y};
    lk->run(view_of(a), view_of(b), in, next, status);
    double ours = 0, theirs = 0, ours_max = 0, theirs_max = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      ASSERT_TRUE(status[i] && cv_status[i]) << i;
      const double eo = std::hypot(next[i].x - (pts[i].x + shift.x), next[i].y - (pts[i].y + shift.y));
      const double et = std::hypot(cv_next[i].x - (pts[i].x + shift.x), cv_next[i].y - (pts[i].y + shift.y));
      ours += eo;
      theirs += et;
      ours_max = std::max(ours_max, eo);
      theirs_max = std::max(theirs_max, et);
    }
    ours /= static_cast<double>(pts.size());
    theirs /= static_cast<double>(pts.size());
    std::printf("shift (%.2f, %.2f): mean error ours %.5f px, OpenCV %.5f px; max ours %.5f, OpenCV %.5f\n",
                shift.x, shift.y, ours, theirs, ours_max, theirs_max);
    EXPECT_LE(ours, theirs * 1.02 + 1e-4);
    EXPECT_LT(ours_max, 0.05);
  }
}

}  // namespace
}  // namespace landsight
