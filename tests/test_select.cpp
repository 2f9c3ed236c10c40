// CornerSelector on hand-built candidates with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "landsight/error.h"
#include "landsight/fast.h"
#include "test_support.h"

namespace landsight {
namespace {

std::vector<Corner> select(const std::vector<Corner>& candidates, double min_distance,
                           int max_corners, Shape shape = {100, 100}) {
  CornerSelector sel;
  sel.configure(shape, SelectParams{min_distance, max_corners});
  const auto out = sel.select(candidates);
  return {out.begin(), out.end()};
}

TEST(CornerSelect, EmptyInputGivesEmptyOutput) {
  EXPECT_TRUE(select({}, 10.0, 25).empty());
  EXPECT_TRUE(select({}, 0.0, 0).empty());
}

TEST(CornerSelect, NoLimitsKeepsAllSortedByRowThenColumn) {
  const std::vector<Corner> in = {{5, 9, 30}, {1, 2, 10}, {7, 2, 50}, {3, 9, 20}};
  const std::vector<Corner> expect = {{1, 2, 10}, {7, 2, 50}, {3, 9, 20}, {5, 9, 30}};
  EXPECT_EQ(select(in, 0.0, 0), expect);
}

TEST(CornerSelect, MaxCornersKeepsTheStrongest) {
  const std::vector<Corner> in = {
      {10, 10, 5}, {20, 10, 40}, {30, 10, 30}, {40, 10, 20}, {50, 10, 10}};
  EXPECT_EQ(select(in, 0.0, 2), (std::vector<Corner>{{20, 10, 40}, {30, 10, 30}}));
  EXPECT_EQ(select(in, 0.0, 5).size(), 5u);
  EXPECT_EQ(select(in, 0.0, 9).size(), 5u);
  EXPECT_EQ(select(in, 0.0, 0).size(), 5u);  // 0 = unlimited
  EXPECT_EQ(select(in, 0.0, 1), (std::vector<Corner>{{20, 10, 40}}));
}

// Equal scores: the smaller y wins, then the smaller x.
TEST(CornerSelect, TiesPreferSmallerRowThenSmallerColumn) {
  const std::vector<Corner> in = {{50, 60, 7}, {40, 60, 7}, {90, 20, 7}, {10, 80, 7}};
  EXPECT_EQ(select(in, 0.0, 1), (std::vector<Corner>{{90, 20, 7}}));
  EXPECT_EQ(select(in, 0.0, 2), (std::vector<Corner>{{90, 20, 7}, {40, 60, 7}}));
  // Within min_distance of each other: the tie-break decides which one stays.
  const std::vector<Corner> pair = {{45, 30, 9}, {40, 30, 9}};
  EXPECT_EQ(select(pair, 10.0, 0), (std::vector<Corner>{{40, 30, 9}}));
  const std::vector<Corner> column = {{40, 36, 9}, {40, 30, 9}};
  EXPECT_EQ(select(column, 10.0, 0), (std::vector<Corner>{{40, 30, 9}}));
}

// Strictly closer than min_distance is dropped; exactly min_distance is kept.
TEST(CornerSelect, MinDistanceBoundaryIsStrict) {
  const std::vector<Corner> exact = {{10, 10, 50}, {20, 10, 40}};  // distance 10
  EXPECT_EQ(select(exact, 10.0, 0).size(), 2u);
  const std::vector<Corner> closer = {{10, 10, 50}, {19, 10, 40}};  // distance 9
  EXPECT_EQ(select(closer, 10.0, 0), (std::vector<Corner>{{10, 10, 50}}));
  // Diagonal: 6-8-10 triangle is exactly 10; 6-7 is sqrt(85) < 10.
  EXPECT_EQ(select({{10, 10, 50}, {16, 18, 40}}, 10.0, 0).size(), 2u);
  EXPECT_EQ(select({{10, 10, 50}, {16, 17, 40}}, 10.0, 0).size(), 1u);
  // Non-integer distance: 7.5 drops 7 away, keeps 8 away.
  EXPECT_EQ(select({{10, 10, 50}, {17, 10, 40}}, 7.5, 0).size(), 1u);
  EXPECT_EQ(select({{10, 10, 50}, {18, 10, 40}}, 7.5, 0).size(), 2u);
}

// Suppression is against kept corners only: a dropped corner suppresses nothing.
TEST(CornerSelect, GreedyChainOnlyKeptCornersSuppress) {
  // A (strongest) drops B (8 px away); C is 8 px from B but 16 from A, so C stays.
  const std::vector<Corner> in = {{10, 50, 90}, {18, 50, 80}, {26, 50, 70}};
  EXPECT_EQ(select(in, 10.0, 0), (std::vector<Corner>{{10, 50, 90}, {26, 50, 70}}));
}

// max_corners counts kept corners, after distance suppression.
TEST(CornerSelect, MaxCornersAppliesAfterDistance) {
  const std::vector<Corner> in = {{10, 10, 90}, {12, 10, 85}, {50, 50, 80}, {90, 90, 10}};
  EXPECT_EQ(select(in, 5.0, 2), (std::vector<Corner>{{10, 10, 90}, {50, 50, 80}}));
}

// Neighbours across grid cells and at the image edges are found (cells of min_distance).
TEST(CornerSelect, GridCellBoundariesAndImageEdges) {
  const std::vector<Corner> in = {{9, 9, 50}, {10, 10, 40}, {0, 0, 30}, {99, 99, 20}, {99, 90, 10}};
  // (0, 0) is 12.7 px from (9, 9): kept; (10, 10) and (99, 90) are closer than 10 to stronger ones.
  EXPECT_EQ(select(in, 10.0, 0), (std::vector<Corner>{{0, 0, 30}, {9, 9, 50}, {99, 99, 20}}));
  // min_distance larger than the image: only the strongest stays.
  EXPECT_EQ(select(in, 500.0, 0), (std::vector<Corner>{{9, 9, 50}}));
  // Below 1 px nothing with distinct integer positions is closer.
  EXPECT_EQ(select(in, 0.5, 0).size(), in.size());
}

TEST(CornerSelect, MatchesQuadraticGreedyOnManyCandidates) {
  // A reference written straight from the contract: rank, then compare with every kept corner.
  std::vector<Corner> in;
  std::uint32_t state = 12345;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return state >> 8;
  };
  std::vector<bool> used(200 * 150, false);
  while (in.size() < 2000) {
    const int x = static_cast<int>(next() % 200), y = static_cast<int>(next() % 150);
    if (used[static_cast<std::size_t>(y) * 200 + x]) continue;
    used[static_cast<std::size_t>(y) * 200 + x] = true;
    in.push_back({x, y, static_cast<int>(10 + next() % 20)});  // many equal scores
  }
  for (double md : {0.0, 1.0, 3.5, 10.0, 31.0}) {
    for (int max_c : {0, 25, 100}) {
      std::vector<Corner> ranked = in;
      std::sort(ranked.begin(), ranked.end(), [](const Corner& a, const Corner& b) {
        return a.score != b.score ? a.score > b.score : a.y != b.y ? a.y < b.y : a.x < b.x;
      });
      std::vector<Corner> kept;
      for (const Corner& c : ranked) {
        if (max_c > 0 && static_cast<int>(kept.size()) >= max_c) break;
        bool ok = true;
        for (const Corner& k : kept) {
          const double dx = k.x - c.x, dy = k.y - c.y;
          if (dx * dx + dy * dy < md * md) ok = false;
        }
        if (ok) kept.push_back(c);
      }
      std::sort(kept.begin(), kept.end(), [](const Corner& a, const Corner& b) {
        return a.y != b.y ? a.y < b.y : a.x < b.x;
      });
      EXPECT_EQ(select(in, md, max_c, {200, 150}), kept)
          << "min_distance " << md << " max " << max_c;
    }
  }
}

TEST(CornerSelect, ReusedSelectorGivesSameAnswer) {
  CornerSelector sel;
  sel.configure({100, 100}, SelectParams{10.0, 3});
  const std::vector<Corner> in = {
      {10, 10, 50}, {15, 10, 60}, {40, 40, 30}, {80, 80, 20}, {90, 10, 5}};
  const auto a = sel.select(in);
  const std::vector<Corner> first(a.begin(), a.end());
  EXPECT_EQ(first, (std::vector<Corner>{{15, 10, 60}, {40, 40, 30}, {80, 80, 20}}));
  const auto b = sel.select(in);
  EXPECT_EQ(std::vector<Corner>(b.begin(), b.end()), first);
}

TEST(CornerSelect, BadParamsAndInputsThrow) {
  CornerSelector sel;
  EXPECT_THROW(sel.configure({100, 100}, SelectParams{-1.0, 25}), Error);
  EXPECT_THROW(sel.configure({100, 100}, SelectParams{10.0, -1}), Error);
  EXPECT_THROW(sel.configure({0, 100}, SelectParams{}), Error);
  CornerSelector unconfigured;
  const std::vector<Corner> one = {{1, 1, 1}};
  EXPECT_THROW(unconfigured.select(one), Error);
  sel.configure({10, 10}, SelectParams{});
  const std::vector<Corner> outside = {{10, 3, 5}};
  EXPECT_THROW(sel.select(outside), Error);
}

std::vector<Corner> select_budget(const std::vector<Corner>& candidates, double min_distance,
                                  int max_corners, int grid_cols, int grid_rows,
                                  Shape shape = {100, 100}) {
  CornerSelector sel;
  SelectParams p{min_distance, max_corners};
  p.grid_cols = grid_cols;
  p.grid_rows = grid_rows;
  sel.configure(shape, p);
  const auto out = sel.select(candidates);
  return {out.begin(), out.end()};
}

// A strong cluster on the left half and weak corners on the right: strongest-first takes only
// the cluster; a 2x1 budget gives each half ceil(4 / 2) = 2 places first.
TEST(CornerSelect, SpatialBudgetGivesEachCellItsStrongest) {
  const std::vector<Corner> in = {{10, 10, 90}, {20, 20, 80}, {30, 30, 70}, {40, 40, 60},
                                  {60, 10, 9},  {70, 50, 8},  {80, 80, 7}};
  EXPECT_EQ(select(in, 0.0, 4),
            (std::vector<Corner>{{10, 10, 90}, {20, 20, 80}, {30, 30, 70}, {40, 40, 60}}));
  EXPECT_EQ(select_budget(in, 0.0, 4, 2, 1),
            (std::vector<Corner>{{10, 10, 90}, {60, 10, 9}, {20, 20, 80}, {70, 50, 8}}));
  // 1 x 1 is the plain ranking.
  EXPECT_EQ(select_budget(in, 0.0, 4, 1, 1), select(in, 0.0, 4));
  // Rows: a 1x2 budget splits at y = 50 (y * rows / height): the top has 5 candidates, the
  // bottom {70, 50} and {80, 80}, both kept.
  EXPECT_EQ(select_budget(in, 0.0, 4, 1, 2),
            (std::vector<Corner>{{10, 10, 90}, {20, 20, 80}, {70, 50, 8}, {80, 80, 7}}));
}

// A cell with fewer corners than its quota leaves its places to the strongest left anywhere.
TEST(CornerSelect, SpatialBudgetFillsUnusedPlacesWithTheStrongestLeft) {
  const std::vector<Corner> in = {{10, 10, 90}, {20, 20, 80}, {30, 30, 70}, {40, 40, 60},
                                  {60, 10, 9}};
  // 2x2 budget, quota 1: the top-left's strongest and the top-right's only corner, then the
  // two strongest left (the bottom cells are empty).
  EXPECT_EQ(select_budget(in, 0.0, 4, 2, 2),
            (std::vector<Corner>{{10, 10, 90}, {60, 10, 9}, {20, 20, 80}, {30, 30, 70}}));
  // Fewer candidates than places: all of them, whatever the grid.
  EXPECT_EQ(select_budget(in, 0.0, 9, 4, 4).size(), in.size());
  // No limit: the budget has nothing to share out.
  EXPECT_EQ(select_budget(in, 0.0, 0, 4, 4), select(in, 0.0, 0));
}

// The min-distance rule holds across both passes: a fill-pass corner too close to a
// budget-pass one is dropped.
TEST(CornerSelect, SpatialBudgetKeepsMinDistanceAcrossPasses) {
  const std::vector<Corner> in = {{10, 10, 90}, {14, 10, 80}, {30, 10, 70}, {60, 10, 9}};
  // 2x1, 3 places, quota 2: left {10,10} then {14,10} is too close, {30,10}; right {60,10}.
  EXPECT_EQ(select_budget(in, 10.0, 3, 2, 1),
            (std::vector<Corner>{{10, 10, 90}, {30, 10, 70}, {60, 10, 9}}));
  const auto kept = select_budget(in, 10.0, 4, 2, 1);
  EXPECT_EQ(kept, (std::vector<Corner>{{10, 10, 90}, {30, 10, 70}, {60, 10, 9}}));
}

TEST(CornerSelect, SpatialBudgetRejectsBadGrids) {
  CornerSelector sel;
  SelectParams p;
  p.grid_cols = 0;
  EXPECT_THROW(sel.configure({100, 100}, p), Error);
  p.grid_cols = 65;
  EXPECT_THROW(sel.configure({100, 100}, p), Error);
  p.grid_cols = 2;
  p.grid_rows = 0;
  EXPECT_THROW(sel.configure({100, 100}, p), Error);
}

// Typical use: FAST, then selection with the paper's defaults (25 corners, 10 px apart).
TEST(CornerSelect, AfterFastWithDefaults) {
  const Image img = test::textured_image(320, 240, 7);
  auto fast = make_fast(Backend::scalar);
  fast->configure(img.shape(), FastParams{10, true});
  const auto corners = fast->run(img.view());
  CornerSelector sel;
  sel.configure(img.shape(), SelectParams{});
  const auto kept = sel.select(corners);
  ASSERT_GT(corners.size(), 25u);
  EXPECT_EQ(kept.size(), 25u);
  for (std::size_t i = 0; i < kept.size(); ++i)
    for (std::size_t j = i + 1; j < kept.size(); ++j) {
      const double dx = kept[i].x - kept[j].x, dy = kept[i].y - kept[j].y;
      EXPECT_GE(dx * dx + dy * dy, 100.0);
    }
}

}  // namespace
}  // namespace landsight
