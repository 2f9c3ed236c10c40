// Every non-scalar fast backend (sse41, avx2, neon, opencl) against fast/scalar: bit-exact
// corner sets and scores, sorted by (y, x), on textured images of many shapes (widths that are
// not multiples of the vector widths included), sub-image views with stride != width, and
// repeated runs on the same object.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "landsight/error.h"
#include "landsight/fast.h"
#include "test_support.h"

namespace landsight {
namespace {

class FastEquivalence : public ::testing::TestWithParam<Backend> {};

struct Tally {
  std::size_t compared = 0;    // corners in the scalar answers
  std::size_t mismatches = 0;  // corners present in one answer only, or with another score
};

std::vector<Corner> to_vector(std::span<const Corner> s) { return {s.begin(), s.end()}; }

// Number of corners that differ between two (y, x)-sorted lists.
std::size_t count_mismatches(const std::vector<Corner>& a, const std::vector<Corner>& b) {
  std::size_t i = 0, j = 0, bad = 0;
  auto before = [](const Corner& p, const Corner& q) { return p.y != q.y ? p.y < q.y : p.x < q.x; };
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && before(a[i], b[j]))) {
      ++bad, ++i;
    } else if (i == a.size() || before(b[j], a[i])) {
      ++bad, ++j;
    } else {
      bad += a[i].score != b[j].score;
      ++i, ++j;
    }
  }
  return bad;
}

void compare(Backend backend, const ImageView& img, const FastParams& params, Tally& tally,
             const std::string& what) {
  auto reference = make_fast(Backend::scalar);
  reference->configure(img.shape(), params);
  const auto expect = to_vector(reference->run(img));

  auto stage = make_fast(backend);
  stage->configure(img.shape(), params);
  const auto first = to_vector(stage->run(img));
  const auto second = to_vector(stage->run(img));  // leaked state would show here
  const auto bad = count_mismatches(expect, first) + count_mismatches(expect, second);
  tally.compared += expect.size();
  tally.mismatches += bad;
  EXPECT_EQ(bad, 0u) << what << " t " << params.threshold << " nonmax " << params.nonmax;
  EXPECT_EQ(first, expect) << what;
  EXPECT_EQ(second, expect) << what << " (second run)";
}

TEST_P(FastEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_fast(b)->name(), "fast/" + std::string(backend_name(b)));
}

TEST_P(FastEquivalence, BitExactWithScalarOnManyShapes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const int widths[] = {7, 8, 15, 16, 17, 22, 31, 32, 33, 38, 63, 64, 65, 321, 640};
  const int heights[] = {7, 9, 40};
  std::uint32_t seed = 100;
  for (int w : widths) {
    for (int h : heights) {
      const Image img = test::textured_image(w, h, seed++);
      for (int t : {10, 20, 40}) {
        for (bool nonmax : {false, true}) {
          compare(b, img.view(), FastParams{t, nonmax}, tally,
                  std::to_string(w) + "x" + std::to_string(h));
        }
      }
    }
  }
  std::cout << "[ info ] fast/" << backend_name(b) << ": " << tally.compared
            << " corners compared, worst deviation " << tally.mismatches << " mismatches\n";
}

TEST_P(FastEquivalence, BitExactOnLargerImagesAndAllThresholds) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const Image img = test::textured_image(321, 241, 77);
  for (int t : {1, 5, 10, 20, 40, 80, 254}) {
    for (bool nonmax : {false, true})
      compare(b, img.view(), FastParams{t, nonmax}, tally, "321x241");
  }
  const Image big = test::textured_image(640, 480, 78);
  for (bool nonmax : {false, true})
    compare(b, big.view(), FastParams{20, nonmax}, tally, "640x480");
  std::cout << "[ info ] fast/" << backend_name(b) << ": " << tally.compared
            << " corners compared, worst deviation " << tally.mismatches << " mismatches\n";
}

// Saturation edge cases: very dark and very bright centres (c - t < 0, c + t > 255).
TEST_P(FastEquivalence, BitExactOnExtremeIntensities) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  Image img(67, 35);
  std::uint32_t state = 99;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      state = state * 1664525u + 1013904223u;
      const unsigned r = state >> 24;
      img.at(x, y) = static_cast<std::uint8_t>(r < 80 ? 0 : r < 160 ? 255 : r);  // many 0 and 255
    }
  for (int t : {1, 10, 20, 40, 128, 254}) {
    for (bool nonmax : {false, true})
      compare(b, img.view(), FastParams{t, nonmax}, tally, "extreme");
  }
  std::cout << "[ info ] fast/" << backend_name(b) << ": " << tally.compared
            << " corners compared, worst deviation " << tally.mismatches << " mismatches\n";
}

TEST_P(FastEquivalence, BitExactOnSubImageViews) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  for (int w : {17, 33, 65, 321}) {
    const Image img = test::textured_image(w, 37, static_cast<std::uint32_t>(w));
    for (int pad : {1, 3, 8}) {
      const auto padded =
          test::embed_in_larger(img.view(), pad, static_cast<std::uint32_t>(w + pad));
      ASSERT_NE(padded.view.stride, padded.view.width);
      for (bool nonmax : {false, true}) {
        compare(b, padded.view, FastParams{20, nonmax}, tally,
                "view " + std::to_string(w) + " pad " + std::to_string(pad));
        // The view must give what the tightly packed copy gives (neighbouring noise ignored).
        auto stage = make_fast(b);
        stage->configure(img.shape(), FastParams{20, nonmax});
        const auto packed = to_vector(stage->run(img.view()));
        EXPECT_EQ(to_vector(stage->run(padded.view)), packed);
      }
    }
  }
  std::cout << "[ info ] fast/" << backend_name(b) << ": " << tally.compared
            << " corners compared, worst deviation " << tally.mismatches << " mismatches\n";
}

// Corners in every column, the last ones included: where a row's width is not a multiple of
// the vector width the last block overlaps the one before it, and its corners must still come
// out once each, with their scores, and suppress their neighbours as in the scalar answer.
TEST_P(FastEquivalence, CornersInOverlappingTailBlocksComeOutOnce) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  for (int w = 36; w <= 76; ++w) {
    // Bright 2-pixel dots of varying intensity on a dark ground, shifted by 2 px from row to
    // row: every dot pixel is a corner, next to another corner (the suppression has to pick),
    // and there are dots in all columns 3..w-4.
    Image img(w, 14);
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < w; ++x) {
        const bool dot = (x + 2 * y) % 8 < 2;
        img.at(x, y) = static_cast<std::uint8_t>(dot ? 120 + (x * 7 + y * 13) % 120 : 10 + x % 3);
      }
    for (bool nonmax : {false, true})
      compare(b, img.view(), FastParams{20, nonmax}, tally, "dots " + std::to_string(w));
  }
  EXPECT_GT(tally.compared, 2000u);
  std::cout << "[ info ] fast/" << backend_name(b) << ": " << tally.compared
            << " corners compared, worst deviation " << tally.mismatches << " mismatches\n";
}

// One object, reconfigured between shapes and parameters, keeps giving the scalar answer.
TEST_P(FastEquivalence, ReconfigureBetweenShapes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  auto stage = make_fast(b);
  auto reference = make_fast(Backend::scalar);
  for (int w : {65, 31, 100}) {
    for (bool nonmax : {true, false}) {
      const Image img = test::textured_image(w, 50, static_cast<std::uint32_t>(w * 7));
      stage->configure(img.shape(), FastParams{15, nonmax});
      reference->configure(img.shape(), FastParams{15, nonmax});
      const auto expect = to_vector(reference->run(img.view()));
      EXPECT_EQ(to_vector(stage->run(img.view())), expect) << w << " nonmax " << nonmax;
    }
  }
}

TEST_P(FastEquivalence, RejectsBadShapes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  auto stage = make_fast(b);
  EXPECT_THROW(stage->configure({6, 20}, FastParams{}), Error);
  EXPECT_THROW(stage->configure({20, 20}, FastParams{0, true}), Error);
  stage->configure({20, 20}, FastParams{});
  const Image img = test::textured_image(21, 20, 1);
  EXPECT_THROW(stage->run(img.view()), Error);
}

INSTANTIATE_TEST_SUITE_P(Backends, FastEquivalence,
                         ::testing::ValuesIn(test::non_scalar_backends("fast")), test::BackendName());

}  // namespace
}  // namespace landsight
