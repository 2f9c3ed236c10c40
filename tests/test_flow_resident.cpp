// The device-resident FlowPipeline (fast, lk and fit all opencl) over real consecutive frames
// (shared data ris-downward, 320x240), with a skipped frame, a pair that goes back in time and
// a second configure(): every frame's FramePairFlow equals, bit for bit, the one of the same
// opencl stages run one by one (fast/opencl, lk/opencl; fit/scalar, which fit/opencl equals bit
// for bit by its contract), and matches the scalar pipeline within the stage contracts
// (corners exactly; tracked within a point; eps within 0.02 px where both fits are valid).
// The device waits: at most two per frame pair in the steady state, one more on a
// discontinuity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"
#include "test_support.h"

namespace landsight {
namespace {

GreyView view_of(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, 1, static_cast<std::ptrdiff_t>(m.step)};
}

std::vector<cv::Mat> load_frames(int first, int count) {
  std::vector<cv::Mat> frames;
  const std::string dir = test::shared_data("ris-downward/frames");
  if (dir.empty()) return frames;
  for (int i = first; i < first + count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d.png", i);
    const cv::Mat m = cv::imread((std::filesystem::path(dir) / name).string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) return {};
    frames.push_back(m);
  }
  return frames;
}

FlowConfig config_for(Backend fast, Backend lk, Backend fit, int max_corners) {
  FlowConfig c;
  c.fast_backend = fast;
  c.lk_backend = lk;
  c.fit_backend = fit;
  c.select.max_corners = max_corners;
  c.seed = 7;
  return c;
}

void expect_same_fit(const FitResult& a, const FitResult& b, const std::string& where) {
  EXPECT_EQ(a.valid, b.valid) << where;
  EXPECT_EQ(a.points, b.points) << where;
  EXPECT_EQ(a.inliers_u, b.inliers_u) << where;
  EXPECT_EQ(a.inliers_v, b.inliers_v) << where;
  EXPECT_EQ(a.eps, b.eps) << where;
  EXPECT_EQ(a.pu, b.pu) << where;
  EXPECT_EQ(a.pv, b.pv) << where;
  EXPECT_EQ(a.divergence_per_frame, b.divergence_per_frame) << where;
}

TEST(FlowResident, MatchesTheStagesOneByOneAndScalarWithTwoWaitsPerFrame) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << "no OpenCL device";
  const std::vector<cv::Mat> frames = load_frames(600, 16);
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward absent";
  const Shape shape{frames[0].cols, frames[0].rows};

  // (prev, next) frame indices: consecutive, a skipped frame (6 -> 8: prev 8 is not the last
  // next 7), a repeat of the last pair (7 -> 8 after 8 -> 9), back to consecutive, a pair that
  // goes backwards, and prev == next.
  struct Step {
    int prev, next;
    bool continuous;  // prev is the last call's next
  };
  const std::vector<Step> first_run = {{0, 1, false}, {1, 2, true}, {2, 3, true}, {3, 4, true},
                                       {4, 5, true},  {5, 6, true}, {6, 7, true}, {8, 9, false},
                                       {9, 10, true}, {7, 8, false}, {8, 9, true}, {9, 10, true},
                                       {10, 9, true}, {9, 9, true},  {9, 11, true}};
  const std::vector<Step> second_run = {{11, 12, false}, {12, 13, true}, {13, 14, true},
                                        {14, 15, true}};

  FlowPipeline resident, staged, scalar;
  double worst_eps = 0;
  int tracked_differs = 0, compared = 0;
  for (int run = 0; run < 2; ++run) {
    // Second run: configure() again on the same objects, with other parameters.
    const int max_corners = run == 0 ? 25 : 60;
    resident.configure(shape, config_for(Backend::opencl, Backend::opencl, Backend::opencl, max_corners));
    staged.configure(shape, config_for(Backend::opencl, Backend::opencl, Backend::scalar, max_corners));
    scalar.configure(shape, config_for(Backend::scalar, Backend::scalar, Backend::scalar, max_corners));
    ASSERT_TRUE(resident.device_resident());
    ASSERT_FALSE(staged.device_resident());
    EXPECT_EQ(resident.device_waits(), 0u);
    std::uint64_t frame_index = 0;
    for (const Step& s : run == 0 ? first_run : second_run) {
      const std::string where = "run " + std::to_string(run) + ", frames " +
                                std::to_string(s.prev) + " -> " + std::to_string(s.next);
      const GreyView prev = view_of(frames[static_cast<std::size_t>(s.prev)]);
      const GreyView next = view_of(frames[static_cast<std::size_t>(s.next)]);
      const std::optional<GyroRates> gyro =
          frame_index % 3 == 1 ? std::optional<GyroRates>(GyroRates{0.05, -0.02, 0.01}) : std::nullopt;
      const std::uint64_t waits_before = resident.device_waits();
      const FramePairFlow r = resident.process(prev, next, 1.0 / 30, gyro, frame_index);
      const std::uint64_t waits = resident.device_waits() - waits_before;
      const std::vector<Corner> r_selected(r.selected.begin(), r.selected.end());
      const std::vector<FlowVector> r_flow(r.flow.begin(), r.flow.end());
      const FitResult r_fit = r.fit;
      const int r_corners = r.corners, r_tracked = r.tracked;

      // Waits: 2 per pair in the steady state; a discontinuity adds the start of prev. FAST's
      // first read grows to fit the largest frame seen, so it may add one on a new largest.
      EXPECT_LE(waits, s.continuous ? 2u : 3u) << where;
      EXPECT_GE(waits, s.continuous ? 2u : 3u) << where;

      const FramePairFlow t = staged.process(prev, next, 1.0 / 30, gyro, frame_index);
      EXPECT_EQ(r_corners, t.corners) << where;
      EXPECT_EQ(r_tracked, t.tracked) << where;
      ASSERT_EQ(r_selected.size(), t.selected.size()) << where;
      EXPECT_TRUE(std::equal(r_selected.begin(), r_selected.end(), t.selected.begin())) << where;
      ASSERT_EQ(r_flow.size(), t.flow.size()) << where;
      for (std::size_t i = 0; i < r_flow.size(); ++i) {
        EXPECT_EQ(r_flow[i].x, t.flow[i].x) << where << ", vector " << i;
        EXPECT_EQ(r_flow[i].y, t.flow[i].y) << where << ", vector " << i;
        EXPECT_EQ(r_flow[i].u, t.flow[i].u) << where << ", vector " << i;
        EXPECT_EQ(r_flow[i].v, t.flow[i].v) << where << ", vector " << i;
      }
      expect_same_fit(r_fit, t.fit, where);

      const FramePairFlow c = scalar.process(prev, next, 1.0 / 30, gyro, frame_index);
      EXPECT_EQ(r_corners, c.corners) << where;
      EXPECT_TRUE(std::equal(r_selected.begin(), r_selected.end(), c.selected.begin(),
                             c.selected.end())) << where;
      EXPECT_LE(std::abs(r_tracked - c.tracked), 1) << where;
      if (r_tracked != c.tracked) ++tracked_differs;
      if (r_fit.valid == c.fit.valid && r_fit.valid) {
        worst_eps = std::max(worst_eps, std::abs(r_fit.eps - c.fit.eps));
        ++compared;
      }
      EXPECT_GT(r_tracked, 5) << where;  // real texture: the test compares real flow
      ++frame_index;
    }
  }
  std::printf("flow resident vs scalar: %d valid fits compared, worst |eps - eps_scalar| %.3g px, "
              "tracked differs on %d pairs\n", compared, worst_eps, tracked_differs);
  EXPECT_GT(compared, 10);
  EXPECT_LE(worst_eps, 0.02);
}

// A process() that throws leaves no half-advanced state: the next call starts afresh and still
// gives the stage-by-stage result.
TEST(FlowResident, RecoversAfterAFailedCall) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << "no OpenCL device";
  const std::vector<cv::Mat> frames = load_frames(700, 3);
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward absent";
  const Shape shape{frames[0].cols, frames[0].rows};
  FlowPipeline resident, staged;
  resident.configure(shape, config_for(Backend::opencl, Backend::opencl, Backend::opencl, 25));
  staged.configure(shape, config_for(Backend::opencl, Backend::opencl, Backend::scalar, 25));
  resident.process(view_of(frames[0]), view_of(frames[1]), 1.0 / 30, std::nullopt, 0);
  const cv::Mat small(100, 100, CV_8UC1, cv::Scalar(7));
  EXPECT_THROW(resident.process(view_of(frames[1]), view_of(small), 1.0 / 30, std::nullopt, 1), Error);
  const FramePairFlow r = resident.process(view_of(frames[1]), view_of(frames[2]), 1.0 / 30, std::nullopt, 2);
  const std::vector<FlowVector> r_flow(r.flow.begin(), r.flow.end());
  const FitResult r_fit = r.fit;
  const FramePairFlow t = staged.process(view_of(frames[1]), view_of(frames[2]), 1.0 / 30, std::nullopt, 2);
  ASSERT_EQ(r_flow.size(), t.flow.size());
  for (std::size_t i = 0; i < r_flow.size(); ++i) {
    EXPECT_EQ(r_flow[i].u, t.flow[i].u) << i;
    EXPECT_EQ(r_flow[i].v, t.flow[i].v) << i;
  }
  expect_same_fit(r_fit, t.fit, "after the failed call");
}

}  // namespace
}  // namespace landsight
