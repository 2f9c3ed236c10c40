// Reference tests of fast/scalar: known answers on rendered scenes, and an independent
// brute-force implementation of the FAST-9 definition (fast.h) on textured images.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>

#include "landsight/error.h"
#include "landsight/fast.h"
#include "test_support.h"

namespace landsight {
namespace {

// The 16-pixel circle of radius 3, in cyclic order, written out here independently of the
// library's table.
constexpr std::array<std::array<int, 2>, 16> kRing = {{{3, 0},
                                                       {3, 1},
                                                       {2, 2},
                                                       {1, 3},
                                                       {0, 3},
                                                       {-1, 3},
                                                       {-2, 2},
                                                       {-3, 1},
                                                       {-3, 0},
                                                       {-3, -1},
                                                       {-2, -2},
                                                       {-1, -3},
                                                       {0, -3},
                                                       {1, -3},
                                                       {2, -2},
                                                       {3, -1}}};

// The definition, literally: some 9 contiguous circle pixels all > c + t or all < c - t.
bool brute_is_corner(const ImageView& img, int x, int y, int t) {
  const int c = img.at(x, y);
  for (int start = 0; start < 16; ++start) {
    bool all_bright = true, all_dark = true;
    for (int j = 0; j < 9; ++j) {
      const auto& d = kRing[(start + j) % 16];
      const int v = img.at(x + d[0], y + d[1]);
      all_bright = all_bright && v > c + t;
      all_dark = all_dark && v < c - t;
    }
    if (all_bright || all_dark) return true;
  }
  return false;
}

// The score, by its definition: the largest threshold at which the pixel is still a corner.
int brute_score(const ImageView& img, int x, int y, int t) {
  int s = t;
  while (s + 1 <= 255 && brute_is_corner(img, x, y, s + 1)) ++s;
  return s;
}

std::vector<Corner> brute_fast(const ImageView& img, int t, bool nonmax) {
  const int w = img.width, h = img.height;
  std::vector<int> score(static_cast<std::size_t>(w) * h, 0);
  for (int y = 3; y < h - 3; ++y)
    for (int x = 3; x < w - 3; ++x)
      if (brute_is_corner(img, x, y, t))
        score[static_cast<std::size_t>(y) * w + x] = brute_score(img, x, y, t);
  std::vector<Corner> out;
  for (int y = 3; y < h - 3; ++y)
    for (int x = 3; x < w - 3; ++x) {
      const int s = score[static_cast<std::size_t>(y) * w + x];
      if (s == 0) continue;
      bool keep = true;
      if (nonmax) {
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx != 0 || dy != 0) && s <= score[static_cast<std::size_t>(y + dy) * w + x + dx])
              keep = false;
      }
      if (keep) out.push_back({x, y, s});
    }
  return out;
}

std::vector<Corner> run_scalar(const ImageView& img, int t, bool nonmax) {
  auto stage = make_fast(Backend::scalar);
  stage->configure(img.shape(), FastParams{t, nonmax});
  const auto span = stage->run(img);
  return {span.begin(), span.end()};
}

TEST(FastScalar, NameIsSelfReported) {
  EXPECT_EQ(make_fast(Backend::scalar)->name(), "fast/scalar");
}

// Isolated dots: the dot itself is the only corner (all 16 circle pixels differ from it; any
// other pixel sees the dot at most once), its score is contrast - 1, and the comparison with
// the threshold is strict.
TEST(FastScalar, IsolatedDotsHaveExactPositionsAndScores) {
  Image img(60, 40, 1, 100);
  img.at(10, 10) = 160;  // bright, contrast 60
  img.at(30, 12) = 30;   // dark, contrast 70
  img.at(45, 25) = 121;  // contrast 21: a corner at t = 20 only
  img.at(20, 30) = 120;  // contrast 20: never a corner at t = 20 (strict >)
  for (bool nonmax : {false, true}) {
    const auto c20 = run_scalar(img.view(), 20, nonmax);
    const std::vector<Corner> expect20 = {{10, 10, 59}, {30, 12, 69}, {45, 25, 20}};
    EXPECT_EQ(c20, expect20) << "nonmax " << nonmax;
    const auto c40 = run_scalar(img.view(), 40, nonmax);
    const std::vector<Corner> expect40 = {{10, 10, 59}, {30, 12, 69}};
    EXPECT_EQ(c40, expect40) << "nonmax " << nonmax;
    EXPECT_TRUE(run_scalar(img.view(), 70, nonmax).empty());
  }
}

// Rendered squares and an L: corners appear only near the geometric corners, never on flat
// regions or along straight edges (a pixel next to a straight edge sees at most 7 differing
// circle pixels).
TEST(FastScalar, RenderedShapesGiveCornersOnlyAtGeometricCorners) {
  Image img(120, 90, 1, 100);
  auto fill = [&](int x0, int y0, int x1, int y1, std::uint8_t v) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) img.at(x, y) = v;
  };
  fill(20, 20, 39, 39, 200);  // bright square
  fill(60, 15, 79, 34, 40);   // dark square
  // L-shape: convex corners at (20,55), (49,55), (49,62), (27,62)... and one concave at (28,63).
  fill(20, 55, 49, 62, 180);
  fill(20, 63, 27, 79, 180);
  struct Pt {
    int x, y;
  };
  const std::vector<Pt> geometric = {{20, 20}, {39, 20}, {20, 39}, {39, 39},  // bright square
                                     {60, 15}, {79, 15}, {60, 34}, {79, 34},  // dark square
                                     {20, 55}, {49, 55}, {49, 62}, {20, 79},  // L, convex
                                     {27, 79}, {27, 62}};                     // L, convex/concave
  for (int t : {10, 20, 40}) {
    for (bool nonmax : {false, true}) {
      const auto corners = run_scalar(img.view(), t, nonmax);
      std::vector<int> near_count(geometric.size(), 0);
      for (const Corner& c : corners) {
        bool near_any = false;
        for (std::size_t g = 0; g < geometric.size(); ++g) {
          if (std::abs(c.x - geometric[g].x) <= 3 && std::abs(c.y - geometric[g].y) <= 3) {
            near_any = true;
            ++near_count[g];
          }
        }
        EXPECT_TRUE(near_any) << "corner (" << c.x << ", " << c.y
                              << ") away from every shape corner, t " << t << " nonmax " << nonmax;
      }
      if (!nonmax) {
        for (std::size_t g = 0; g < geometric.size(); ++g)
          EXPECT_GT(near_count[g], 0)
              << "no corner near (" << geometric[g].x << ", " << geometric[g].y << ")";
      }
    }
  }
  // The inner corner pixel of the bright square sees 11 contiguous circle pixels 100 darker.
  const auto all = run_scalar(img.view(), 20, false);
  EXPECT_NE(std::find(all.begin(), all.end(), Corner{20, 20, 99}), all.end());
  // Just outside the square's corner only 3 circle pixels differ.
  for (const Corner& c : all) EXPECT_FALSE(c.x == 19 && c.y == 19);
}

TEST(FastScalar, FlatAndRampImagesHaveNoCorners) {
  Image flat(40, 30, 1, 77);
  Image ramp(40, 30);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) ramp.at(x, y) = static_cast<std::uint8_t>(x * 6);  // 18 per 3 px
  for (bool nonmax : {false, true}) {
    EXPECT_TRUE(run_scalar(flat.view(), 10, nonmax).empty());
    EXPECT_TRUE(run_scalar(ramp.view(), 20, nonmax).empty());
  }
}

// Corners within 3 px of the border are never reported, however strong.
TEST(FastScalar, BorderPixelsAreNeverTested) {
  Image img(20, 20, 1, 100);
  img.at(2, 10) = 255;   // column 2: outside
  img.at(10, 17) = 255;  // row 17 = height - 3: outside
  img.at(17, 5) = 255;   // column 17: outside
  img.at(3, 3) = 255;
  img.at(16, 16) = 255;
  const auto corners = run_scalar(img.view(), 20, false);
  const std::vector<Corner> expect = {{3, 3, 154}, {16, 16, 154}};
  EXPECT_EQ(corners, expect);
}

TEST(FastScalar, MatchesBruteForceDefinitionOnTexturedImages) {
  std::size_t compared = 0, mismatches = 0;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const Image img = test::textured_image(97 + static_cast<int>(seed) * 13, 71, seed);
    for (int t : {10, 20, 40}) {
      for (bool nonmax : {false, true}) {
        const auto expect = brute_fast(img.view(), t, nonmax);
        const auto got = run_scalar(img.view(), t, nonmax);
        compared += expect.size();
        if (got != expect) ++mismatches;
        EXPECT_EQ(got, expect) << "seed " << seed << " t " << t << " nonmax " << nonmax;
        if (t == 20) {
          EXPECT_GT(expect.size(), 10u) << "the textured image should have corners";
        }
      }
    }
  }
  std::cout << "[ info ] brute force: " << compared << " corners compared, " << mismatches
            << " mismatching cases\n";
}

// run() on a sub-image of a larger buffer (stride != width) gives the same corners.
TEST(FastScalar, AnyStrideAndRepeatedRuns) {
  const Image img = test::textured_image(83, 64, 9);
  const auto padded = test::embed_in_larger(img.view(), 5, 10);
  auto stage = make_fast(Backend::scalar);
  stage->configure(img.shape(), FastParams{20, true});
  const auto a = stage->run(img.view());
  const std::vector<Corner> first(a.begin(), a.end());
  const auto b = stage->run(padded.view);
  EXPECT_EQ(std::vector<Corner>(b.begin(), b.end()), first);
  const auto c = stage->run(img.view());
  EXPECT_EQ(std::vector<Corner>(c.begin(), c.end()), first);
  EXPECT_EQ(first, brute_fast(img.view(), 20, true));
}

TEST(FastScalar, OutputIsSortedByRowThenColumn) {
  const Image img = test::textured_image(120, 90, 4);
  for (bool nonmax : {false, true}) {
    const auto corners = run_scalar(img.view(), 10, nonmax);
    ASSERT_FALSE(corners.empty());
    for (std::size_t i = 1; i < corners.size(); ++i) {
      const bool ordered = corners[i - 1].y < corners[i].y ||
                           (corners[i - 1].y == corners[i].y && corners[i - 1].x < corners[i].x);
      EXPECT_TRUE(ordered) << "at index " << i;
    }
  }
}

TEST(FastScalar, MinimalSevenBySevenImage) {
  Image img(7, 7, 1, 50);
  img.at(3, 3) = 200;
  EXPECT_EQ(run_scalar(img.view(), 20, true), (std::vector<Corner>{{3, 3, 149}}));
  EXPECT_EQ(run_scalar(img.view(), 20, false), (std::vector<Corner>{{3, 3, 149}}));
}

TEST(FastScalar, ConfigureRejectsBadShapesAndThresholds) {
  auto stage = make_fast(Backend::scalar);
  EXPECT_THROW(stage->configure({6, 7}, FastParams{}), Error);
  EXPECT_THROW(stage->configure({7, 6}, FastParams{}), Error);
  EXPECT_THROW(stage->configure({0, 0}, FastParams{}), Error);
  EXPECT_THROW(stage->configure({64, 48}, FastParams{0, true}), Error);
  EXPECT_THROW(stage->configure({64, 48}, FastParams{255, true}), Error);
  EXPECT_THROW(stage->configure({64, 48}, FastParams{-5, false}), Error);
  EXPECT_NO_THROW(stage->configure({7, 7}, FastParams{1, true}));
  EXPECT_NO_THROW(stage->configure({64, 48}, FastParams{254, false}));
  try {
    stage->configure({64, 48}, FastParams{300, true});
    ADD_FAILURE() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("threshold"), std::string::npos) << e.what();
  }
}

TEST(FastScalar, RunRejectsWrongShapeAndMissingConfigure) {
  const Image img = test::textured_image(64, 48, 3);
  auto stage = make_fast(Backend::scalar);
  EXPECT_THROW(stage->run(img.view()), Error);  // not configured
  stage->configure({64, 49}, FastParams{});
  EXPECT_THROW(stage->run(img.view()), Error);
  stage->configure({63, 48}, FastParams{});
  EXPECT_THROW(stage->run(img.view()), Error);
  stage->configure({64, 48}, FastParams{});
  EXPECT_NO_THROW(stage->run(img.view()));
  const Image rgb(64, 48, 3);
  EXPECT_THROW(stage->run(rgb.view()), Error);
}

}  // namespace
}  // namespace landsight
