// Landing strategies (METHOD.md stage 11) on hand-built roughness sequences and grids.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/landing.h"

namespace landsight {
namespace {

// Frames with constant threshold 1 and speed 1 m/s; frame i is at (i, 10 + i, 2) m.
std::vector<PathFrame> path(const std::vector<double>& roughness) {
  std::vector<PathFrame> frames;
  for (std::size_t i = 0; i < roughness.size(); ++i) {
    const double d = static_cast<double>(i);
    frames.push_back({roughness[i], 1.0, 1.0, {d, 10.0 + d, 2.0}});
  }
  return frames;
}

TEST(Landing, LongestRunHandBuilt) {
  //                         0    1    2    3    4    5    6    7    8    9    10
  const auto frames = path({2.0, 0.5, 0.5, 2.0, 0.1, 0.2, 0.3, 2.0, 0.5, 0.5, 0.5});
  const SafeRun run = longest_safe_run(frames, {});
  // Runs [1, 2], [4, 6], [8, 10]: two of length 3 tie; the earliest wins.
  ASSERT_TRUE(run.found());
  EXPECT_EQ(run.first, 4);
  EXPECT_EQ(run.last, 6);
  EXPECT_EQ(run.length(), 3);
  EXPECT_EQ(run.middle, 5);
  EXPECT_EQ(run.landing, (std::array<double, 3>{5.0, 15.0, 2.0}));
}

TEST(Landing, EvenRunTakesTheEarlierMiddleFrame) {
  const auto frames = path({2.0, 0.5, 0.5, 0.5, 0.5, 2.0});
  const SafeRun run = longest_safe_run(frames, {});
  EXPECT_EQ(run.first, 1);
  EXPECT_EQ(run.last, 4);
  EXPECT_EQ(run.middle, 2);
  EXPECT_EQ(run.landing[0], 2.0);
}

TEST(Landing, ThresholdIsStrictAndPerFrame) {
  auto frames = path({0.5, 1.0, 0.5, 0.5});  // 1.0 == threshold: not safe
  SafeRun run = longest_safe_run(frames, {});
  EXPECT_EQ(run.first, 2);
  EXPECT_EQ(run.last, 3);
  frames[1].threshold = 1.5;  // eq. 8 gave this frame a higher threshold: now safe
  run = longest_safe_run(frames, {});
  EXPECT_EQ(run.first, 0);
  EXPECT_EQ(run.last, 3);
}

TEST(Landing, SlowAndInvalidFramesBreakRuns) {
  auto frames = path({0.5, 0.5, 0.5, 0.5, 0.5, 2.0, 0.5, 0.5});
  frames[2].speed = 0.1;  // hovering: eps* says nothing here
  SafeRunParams params;
  params.min_speed = 0.3;
  // Runs [0, 1], [3, 4], [6, 7], all of length 2: the earliest wins.
  SafeRun run = longest_safe_run(frames, params);
  EXPECT_EQ(run.length(), 2);
  EXPECT_EQ(run.first, 0);
  EXPECT_EQ(run.last, 1);
  // Without the speed condition the slow frame counts.
  run = longest_safe_run(frames, {});
  EXPECT_EQ(run.first, 0);
  EXPECT_EQ(run.last, 4);
  frames[2].roughness = std::numeric_limits<double>::quiet_NaN();  // no valid fit
  run = longest_safe_run(frames, {});
  EXPECT_EQ(run.length(), 2);
  EXPECT_EQ(run.first, 0);
  EXPECT_THROW(longest_safe_run(frames, {-1.0}), Error);
}

TEST(Landing, NoSafeFrame) {
  EXPECT_FALSE(longest_safe_run(path({}), {}).found());
  const SafeRun run = longest_safe_run(path({3.0, 2.0, 5.0}), {});
  EXPECT_FALSE(run.found());
  EXPECT_EQ(run.length(), 0);
  EXPECT_EQ(run.middle, -1);
}

TEST(Landing, TrackerMatchesBatchOnEveryPrefix) {
  Rng rng(41);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<double> roughness;
    const int n = 1 + static_cast<int>(rng.below(200));
    for (int i = 0; i < n; ++i) roughness.push_back(rng.uniform() < 0.7 ? 0.5 : 2.0);
    auto frames = path(roughness);
    for (auto& f : frames) f.speed = rng.uniform() < 0.1 ? 0.0 : 1.0;
    SafeRunParams params;
    params.min_speed = 0.3;
    SafeRunTracker tracker(params);
    SafeRun previous;
    for (int i = 0; i < n; ++i) {
      const bool changed = tracker.update(frames[static_cast<std::size_t>(i)]);
      const SafeRun batch = longest_safe_run(
          std::span<const PathFrame>(frames).subspan(0, static_cast<std::size_t>(i) + 1), params);
      const SafeRun& best = tracker.best();
      ASSERT_EQ(best.first, batch.first) << "trial " << trial << " frame " << i;
      ASSERT_EQ(best.last, batch.last);
      ASSERT_EQ(best.middle, batch.middle);
      ASSERT_EQ(best.landing, batch.landing);
      EXPECT_EQ(changed, best.first != previous.first || best.last != previous.last);
      previous = best;
      const SafeRun cur = tracker.current();
      EXPECT_EQ(cur.found(), is_safe_frame(frames[static_cast<std::size_t>(i)], params));
      if (cur.found()) {
        EXPECT_EQ(cur.last, i);
      }
    }
    EXPECT_EQ(tracker.frames(), n);
    tracker.reset();
    EXPECT_FALSE(tracker.best().found());
    EXPECT_EQ(tracker.frames(), 0);
  }
}

TEST(Landing, GridCellsTileTheImage) {
  const auto cells = grid_cells(320, 240, 3, 3);
  ASSERT_EQ(cells.size(), 9u);
  EXPECT_EQ(cells[0].width, 106);
  EXPECT_EQ(cells[1].x, 106);
  EXPECT_EQ(cells[2].x, 212);
  EXPECT_EQ(cells[2].width, 108);  // the last column absorbs 320 - 3 * 106 = 2 px
  EXPECT_EQ(cells[8].height, 80);
  for (int w : {10, 11, 17, 320}) {
    for (int h : {7, 9, 240}) {
      for (int rows : {1, 2, 3, 5}) {
        for (int cols : {1, 3, 4}) {
          if (rows > h || cols > w) continue;
          const auto g = grid_cells(w, h, rows, cols);
          std::vector<int> covered(static_cast<std::size_t>(w * h), 0);
          for (const auto& c : g)
            for (int y = c.y; y < c.y + c.height; ++y)
              for (int x = c.x; x < c.x + c.width; ++x)
                ++covered[static_cast<std::size_t>(y * w + x)];
          for (int v : covered) ASSERT_EQ(v, 1) << w << "x" << h << " " << rows << "x" << cols;
        }
      }
    }
  }
  EXPECT_THROW(grid_cells(2, 10, 3, 3), Error);
  EXPECT_THROW(grid_cells(10, 10, 0, 3), Error);
}

TEST(Landing, GridChoosesLowestCellAndDisplacement) {
  Intrinsics camera;
  camera.fx = 200.0;
  camera.fy = 100.0;  // principal point: image centre (159.5, 119.5) for 320x240
  GridLandingParams params;
  params.threshold = 1.0;
  const std::vector<double> values = {5.0, 4.0, 3.0, 2.0, 1.5, 2.0, 3.0, 3.0, 0.5};
  const GridChoice c = choose_landing_cell(values, params, 320, 240, camera, 2.0);
  ASSERT_FALSE(c.no_safe_cell);
  EXPECT_EQ(c.index, 8);
  EXPECT_EQ(c.row, 2);
  EXPECT_EQ(c.col, 2);
  EXPECT_EQ(c.value, 0.5);
  // Cell 8: x 212..319 (centre 265.5), y 160..239 (centre 199.5).
  EXPECT_DOUBLE_EQ(c.offset_x_px, 106.0);
  EXPECT_DOUBLE_EQ(c.offset_y_px, 80.0);
  EXPECT_DOUBLE_EQ(c.move_x_m, 106.0 * 2.0 / 200.0);  // 1.06 m to the right
  EXPECT_DOUBLE_EQ(c.move_y_m, 80.0 * 2.0 / 100.0);   // 1.6 m down the image

  // Top-left: negative on both axes (left, up in the image).
  const std::vector<double> tl = {0.1, 4.0, 3.0, 2.0, 1.5, 2.0, 3.0, 3.0, 0.5};
  const GridChoice t = choose_landing_cell(tl, params, 320, 240, camera, 2.0);
  EXPECT_EQ(t.index, 0);
  EXPECT_DOUBLE_EQ(t.offset_x_px, 52.5 - 159.5);
  EXPECT_DOUBLE_EQ(t.offset_y_px, 39.5 - 119.5);
  EXPECT_LT(t.move_x_m, 0.0);
  EXPECT_LT(t.move_y_m, 0.0);

  // The centre cell of an image divisible by 3: no move.
  const std::vector<double> centre = {5, 5, 5, 5, 0.2, 5, 5, 5, 5};
  const GridChoice m = choose_landing_cell(centre, params, 300, 300, camera, 10.0);
  EXPECT_EQ(m.index, 4);
  EXPECT_DOUBLE_EQ(m.move_x_m, 0.0);
  EXPECT_DOUBLE_EQ(m.move_y_m, 0.0);

  // The AR.Drone 2 camera at 1.5 m, cell 5 (middle right) of 320x240: 106 px * 1.5 / fx.
  const std::vector<double> right = {5, 5, 5, 5, 5, 0.2, 5, 5, 5};
  const GridChoice ar = choose_landing_cell(right, params, 320, 240, Intrinsics{}, 1.5);
  EXPECT_NEAR(ar.move_x_m, 106.0 * 1.5 / 343.1211, 1e-12);
  EXPECT_NEAR(ar.move_y_m, 0.0, 1e-12);
}

TEST(Landing, GridNeighbourWeightAvoidsTheCellBesideAnObstacle) {
  const Intrinsics camera;
  GridLandingParams params;
  params.threshold = 1.0;
  // Cell 2 (top right) is the lowest but sits beside the obstacle in cell 1; cell 6 (bottom
  // left) is a little higher with calm neighbours.
  //   0.8 3.0 0.2
  //   0.6 0.7 0.6
  //   0.3 0.5 0.9
  const std::vector<double> v = {0.8, 3.0, 0.2, 0.6, 0.7, 0.6, 0.3, 0.5, 0.9};
  EXPECT_EQ(choose_landing_cell(v, params, 320, 240, camera, 1.0).index, 2);  // the paper's rule
  params.neighbour_weight = 0.5;
  const GridChoice c = choose_landing_cell(v, params, 320, 240, camera, 1.0);
  // Risks: cell 2 0.2 + 0.5 * 3.0 = 1.7; cell 6 0.3 + 0.5 * max(0.6, 0.7, 0.5) = 0.65; cell 3
  // 0.6 + 0.5 * 3.0 = 2.1; cell 7 0.5 + 0.5 * 0.9 = 0.95; cell 8 0.9 + 0.5 * 0.7 = 1.25.
  EXPECT_EQ(c.index, 6);
  EXPECT_DOUBLE_EQ(c.value, 0.3);
  EXPECT_DOUBLE_EQ(c.risk, 0.65);
  EXPECT_FALSE(c.no_safe_cell);
  // Only cells below the threshold are landing places, however low their risk: the safe cell 0
  // (0.85 + 0.5 * 5 = 3.35) beats the unsafe cell 8 (0.95 + 0.5 * 1 = 1.45) at threshold 0.9.
  GridLandingParams tight = params;
  tight.threshold = 0.9;
  const std::vector<double> u = {0.85, 5.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.95};
  const GridChoice t = choose_landing_cell(u, tight, 320, 240, camera, 1.0);
  EXPECT_EQ(t.index, 0);
  EXPECT_DOUBLE_EQ(t.risk, 3.35);
  // No safe cell: the lowest risk is reported, flagged: cell 6, 2.1 + 0.5 * 2.05 = 3.125 (every
  // cell beside cell 1's 9.0 is above 6).
  const std::vector<double> high = {2.0, 9.0, 2.0, 2.0, 2.0, 2.0, 2.1, 2.05, 2.2};
  const GridChoice h = choose_landing_cell(high, params, 320, 240, camera, 1.0);
  EXPECT_TRUE(h.no_safe_cell);
  EXPECT_EQ(h.index, 6);
  EXPECT_DOUBLE_EQ(h.risk, 3.125);
  // NaN neighbours count as none; a 1 x 1 grid has no neighbour: its own value.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> holes = {nan, 0.4, nan, nan, nan, nan, nan, nan, nan};
  EXPECT_DOUBLE_EQ(choose_landing_cell(holes, params, 320, 240, camera, 1.0).risk, 0.4);
  GridLandingParams one = params;
  one.rows = one.cols = 1;
  EXPECT_DOUBLE_EQ(choose_landing_cell(std::vector<double>{0.4}, one, 320, 240, camera, 1.0).risk, 0.4);
  // The weight must be finite and >= 0.
  params.neighbour_weight = -0.1;
  EXPECT_THROW(choose_landing_cell(v, params, 320, 240, camera, 1.0), Error);
  params.neighbour_weight = std::numeric_limits<double>::infinity();
  EXPECT_THROW(choose_landing_cell(v, params, 320, 240, camera, 1.0), Error);
}

TEST(Landing, GridTiesNoSafeCellAndNaN) {
  GridLandingParams params;
  params.threshold = 1.0;
  const Intrinsics camera;
  // Ties: the lowest index.
  const std::vector<double> tie = {3.0, 0.5, 2.0, 0.5, 2.0, 2.0, 2.0, 2.0, 0.5};
  EXPECT_EQ(choose_landing_cell(tie, params, 320, 240, camera, 1.0).index, 1);
  // Every cell at or above the threshold: no safe cell; the lowest is still reported.
  const std::vector<double> high = {3.0, 1.0, 2.0, 4.0, 2.0, 2.0, 2.0, 2.0, 1.2};
  const GridChoice h = choose_landing_cell(high, params, 320, 240, camera, 1.0);
  EXPECT_TRUE(h.no_safe_cell);
  EXPECT_EQ(h.index, 1);
  EXPECT_EQ(h.move_x_m, 0.0);
  EXPECT_EQ(h.move_y_m, 0.0);
  // NaN cells are never chosen; all NaN: index -1.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> some_nan = {nan, 2.0, nan, 0.7, nan, nan, nan, nan, nan};
  EXPECT_EQ(choose_landing_cell(some_nan, params, 320, 240, camera, 1.0).index, 3);
  const GridChoice all_nan =
      choose_landing_cell(std::vector<double>(9, nan), params, 320, 240, camera, 1.0);
  EXPECT_TRUE(all_nan.no_safe_cell);
  EXPECT_EQ(all_nan.index, -1);
  // R x C: a 2 x 4 grid.
  GridLandingParams wide = params;
  wide.rows = 2;
  wide.cols = 4;
  const std::vector<double> w = {3, 3, 3, 3, 3, 3, 0.1, 3};
  const GridChoice wc = choose_landing_cell(w, wide, 320, 240, camera, 1.0);
  EXPECT_EQ(wc.row, 1);
  EXPECT_EQ(wc.col, 2);
  EXPECT_DOUBLE_EQ(wc.offset_x_px, 160 + 39.5 - 159.5);
  EXPECT_DOUBLE_EQ(wc.offset_y_px, 120 + 59.5 - 119.5);
  // Errors.
  EXPECT_THROW(choose_landing_cell(w, params, 320, 240, camera, 1.0), Error);  // 8 values, 3x3
  EXPECT_THROW(choose_landing_cell(tie, params, 320, 240, camera, 0.0), Error);
  EXPECT_THROW(choose_landing_cell(tie, params, 320, 240, camera, nan), Error);
  EXPECT_THROW(choose_landing_cell(tie, params, 2, 240, camera, 1.0), Error);
}

}  // namespace
}  // namespace landsight
