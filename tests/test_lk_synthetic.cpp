// lk/scalar and the pyramid against known answers (no OpenCV): rendered sub-pixel shifts, flat
// regions, borders, strides, repeatability and errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/pyramid.h"
#include "landsight/error.h"
#include "landsight/lk.h"
#include "test_support.h"

namespace landsight {
namespace {

// A smooth analytic texture (sum of oriented sinusoids, periods 11..37 px): it can be rendered
// at any sub-pixel offset, so a shifted copy has an exactly known motion.
double texture(double x, double y) {
  struct Wave {
    double kx, ky, phase, amp;
  };
  static const Wave waves[] = {
      {0.17, 0.05, 0.3, 22}, {-0.04, 0.21, 1.1, 20}, {0.11, -0.13, 2.0, 18},
      {0.27, 0.19, 0.7, 12}, {-0.23, 0.31, 2.9, 10}, {0.06, 0.09, 1.7, 15},
      {0.41, -0.07, 0.2, 8},  {-0.15, -0.36, 1.4, 8},
  };
  double v = 128.0;
  for (const Wave& w : waves) v += w.amp * std::sin(w.kx * x + w.ky * y + w.phase);
  return v;
}

// The texture rendered with its content moved by (dx, dy): pixel (x, y) shows texture(x-dx, y-dy).
// Where `flat_x1` > 0, columns [0, flat_x1) are a constant grey (no gradient).
Image render(int w, int h, double dx, double dy, int flat_x1 = 0) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = x < flat_x1 ? 100.0 : texture(x - dx, y - dy);
      img.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  return img;
}

std::vector<Point2f> grid(int w, int h, int margin, int step) {
  std::vector<Point2f> pts;
  for (int y = margin; y < h - margin; y += step)
    for (int x = margin; x < w - margin; x += step)
      pts.push_back({static_cast<float>(x) + 0.25f, static_cast<float>(y) + 0.5f});
  return pts;
}

struct Tracked {
  std::vector<Point2f> pos;
  std::vector<std::uint8_t> status;
};

Tracked run_lk(LkStage& lk, const GreyView& a, const GreyView& b, const std::vector<Point2f>& pts) {
  Tracked t;
  t.pos.resize(pts.size());
  t.status.resize(pts.size());
  lk.run(a, b, pts, t.pos, t.status);
  return t;
}

std::unique_ptr<LkStage> make_configured(Shape shape, LkParams params = {}) {
  auto lk = make_lk(Backend::scalar);
  lk->configure(shape, params);
  return lk;
}

// ---------------------------------------------------------------------------------------------
// Pyramid

// Direct 2-D definition of cv::pyrDown, for comparison with the separable implementation.
Image naive_pyr_down(const GreyView& src) {
  const Shape s = pyr_down_shape(src.shape());
  Image out(s.width, s.height);
  static const int k[5] = {1, 4, 6, 4, 1};
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      int sum = 0;
      for (int j = -2; j <= 2; ++j)
        for (int i = -2; i <= 2; ++i)
          sum += k[j + 2] * k[i + 2] *
                 src.at(reflect101(2 * x + i, src.width), reflect101(2 * y + j, src.height));
      out.at(x, y) = static_cast<std::uint8_t>((sum + 128) >> 8);
    }
  return out;
}

TEST(Pyramid, MatchesTheDirectDefinitionOnOddAndEvenSizes) {
  for (Shape s : {Shape{64, 48}, Shape{67, 41}, Shape{5, 3}, Shape{1, 1}, Shape{2, 9}}) {
    const Image img = test::textured_image(s.width, s.height, 7u + static_cast<unsigned>(s.width));
    const Image want = naive_pyr_down(img.view());
    Image got(want.width(), want.height());
    std::vector<std::uint16_t> tmp(static_cast<std::size_t>(s.width) + 4);
    pyr_down(img.view(), got.data(), got.stride(), tmp.data());
    for (int y = 0; y < want.height(); ++y)
      for (int x = 0; x < want.width(); ++x)
        ASSERT_EQ(got.at(x, y), want.at(x, y)) << s.width << "x" << s.height << " at " << x << "," << y;
  }
}

TEST(Pyramid, MarginsHoldTheReflect101MirrorOfEveryLevel) {
  // Margins narrower than 8 bytes, a multiple of 8, not one, and (at the coarse levels of the
  // small image) wider than the level, where the mirror is no longer a single reflection.
  for (int border : {3, 8, 13, 22}) {
    for (Shape s : {Shape{320, 240}, Shape{97, 75}}) {
      const Image img = test::textured_image(s.width, s.height, 11u + static_cast<unsigned>(border));
      Pyramid p;
      p.configure(s, 3, 7, border);
      p.build(img.view());
      for (int l = 1; l <= p.levels(); ++l) {
        const GreyView& v = p.level(l);
        for (int y = -border; y < v.height + border; ++y) {
          for (int x = -border; x < v.width + border; ++x) {
            const std::uint8_t got = v.data[static_cast<std::ptrdiff_t>(y) * v.stride + x];
            ASSERT_EQ(got, v.at(reflect101(x, v.width), reflect101(y, v.height)))
                << "border " << border << ", " << s.width << "x" << s.height << " level " << l
                << " at " << x << "," << y;
          }
        }
      }
    }
  }
}

TEST(Pyramid, LevelCountFollowsOpenCvsRule) {
  // 320x240 -> 160x120 -> 80x60 -> 40x30 -> 20x15 (<= 21: not built)
  EXPECT_EQ(Pyramid::usable_levels({320, 240}, 3, 21), 3);
  EXPECT_EQ(Pyramid::usable_levels({320, 240}, 8, 21), 3);
  EXPECT_EQ(Pyramid::usable_levels({320, 240}, 8, 9), 4);
  EXPECT_EQ(Pyramid::usable_levels({44, 100}, 3, 21), 1);  // 22x50 ok, 11x25 not
  EXPECT_EQ(Pyramid::usable_levels({42, 100}, 3, 21), 0);  // 21x50: not larger than 21
  EXPECT_EQ(Pyramid::usable_levels({640, 480}, 0, 21), 0);
}

TEST(Pyramid, BuildsFromAStridedViewLikeFromAPackedImage) {
  const Image img = test::textured_image(97, 75, 3);
  const auto padded = test::embed_in_larger(img.view(), 9, 4);
  Pyramid a, b;
  a.configure(img.shape(), 3, 7);
  b.configure(img.shape(), 3, 7);
  a.build(img.view());
  b.build(padded.view);
  ASSERT_EQ(a.levels(), 3);
  for (int l = 1; l <= a.levels(); ++l) {
    const GreyView& va = a.level(l);
    const GreyView& vb = b.level(l);
    ASSERT_EQ(va.shape(), vb.shape());
    for (int y = 0; y < va.height; ++y)
      for (int x = 0; x < va.width; ++x) ASSERT_EQ(va.at(x, y), vb.at(x, y));
  }
  EXPECT_THROW(a.build(test::textured_image(96, 75, 3).view()), Error);
}

// ---------------------------------------------------------------------------------------------
// Tracking known shifts

struct ShiftCase {
  double dx, dy;
  int levels;
  double tolerance;  // px, max error over the grid
};

void check_known_shift(const ShiftCase& c) {
  const int w = 160, h = 120;
  const Image a = render(w, h, 0, 0);
  const Image b = render(w, h, c.dx, c.dy);
  LkParams params;
  params.levels = c.levels;
  auto lk = make_configured({w, h}, params);
  const auto pts = grid(w, h, 20, 10);
  const Tracked t = run_lk(*lk, a.view(), b.view(), pts);
  double worst = 0, sum = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ASSERT_EQ(t.status[i], 1) << "point " << i;
    const double ex = t.pos[i].x - (pts[i].x + c.dx), ey = t.pos[i].y - (pts[i].y + c.dy);
    const double e = std::hypot(ex, ey);
    worst = std::max(worst, e);
    sum += e;
  }
  std::printf("shift (%.2f, %.2f), %d levels: %zu points, mean error %.4f px, worst %.4f px\n",
              c.dx, c.dy, c.levels, pts.size(), sum / static_cast<double>(pts.size()), worst);
  EXPECT_LT(worst, c.tolerance);
}

TEST(LkScalar, SmallSubPixelShift) { check_known_shift({1.37, -0.62, 3, 0.03}); }
TEST(LkScalar, SmallSubPixelShiftSingleLevel) { check_known_shift({1.37, -0.62, 0, 0.03}); }
TEST(LkScalar, LargeShiftNeedsThePyramid) { check_known_shift({7.3, 4.1, 3, 0.03}); }

TEST(LkScalar, ReportsItsName) { EXPECT_EQ(make_lk(Backend::scalar)->name(), "lk/scalar"); }

// ---------------------------------------------------------------------------------------------
// Status: flat regions and borders

TEST(LkScalar, FlatRegionIsLost) {
  const int w = 160, h = 120;
  const Image a = render(w, h, 0, 0, 60);
  const Image b = render(w, h, 1.2, 0.4, 60);
  auto lk = make_configured({w, h});
  // Windows (21 px) entirely inside the flat band [0, 60): no gradient; then a textured point.
  const std::vector<Point2f> pts = {{20.f, 30.f}, {30.5f, 60.2f}, {35.f, 100.f}, {110.f, 60.f}};
  const Tracked t = run_lk(*lk, a.view(), b.view(), pts);
  EXPECT_EQ(t.status[0], 0);
  EXPECT_EQ(t.status[1], 0);
  EXPECT_EQ(t.status[2], 0);
  EXPECT_EQ(t.status[3], 1);
  EXPECT_NEAR(t.pos[3].x, 111.2f, 0.05);
  EXPECT_NEAR(t.pos[3].y, 60.4f, 0.05);
}

TEST(LkScalar, PointsWhoseWindowLeavesTheImageAreLost) {
  const int w = 160, h = 120;
  const Image a = render(w, h, 0, 0);
  const Image b = render(w, h, 0.5, 0.5);
  auto lk = make_configured({w, h});
  // OpenCV's rule (see lk_scalar.cpp): lost when floor(p - 10) leaves [-21, size-1] (window 21).
  const std::vector<Point2f> pts = {
      {-11.5f, 60.f},  // floor(-21.5) = -22: outside
      {80.f, -40.f},   // far above
      {170.f, 60.f},   // floor(160) = 160 = width: outside
      {80.f, 1e30f},   // absurd coordinates do not crash
      {NAN, 5.f},
      {3.f, 60.f},     // window partly outside, still tracked (reflected border)
      {80.f, 116.f},
  };
  const Tracked t = run_lk(*lk, a.view(), b.view(), pts);
  EXPECT_EQ(t.status[0], 0);
  EXPECT_EQ(t.status[1], 0);
  EXPECT_EQ(t.status[2], 0);
  EXPECT_EQ(t.status[3], 0);
  EXPECT_EQ(t.status[4], 0);
  EXPECT_EQ(t.status[5], 1);
  EXPECT_EQ(t.status[6], 1);
  // Near the border the reflected data still roughly agree with the true motion.
  EXPECT_NEAR(t.pos[5].x, 3.5f, 0.5);
  EXPECT_NEAR(t.pos[6].y, 116.5f, 0.5);
}

TEST(LkScalar, IdenticalImagesGiveZeroMotion) {
  const Image a = render(160, 120, 0, 0);
  auto lk = make_configured({160, 120});
  const auto pts = grid(160, 120, 15, 13);
  const Tracked t = run_lk(*lk, a.view(), a.view(), pts);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(t.status[i], 1);
    EXPECT_NEAR(t.pos[i].x, pts[i].x, 1e-3);
    EXPECT_NEAR(t.pos[i].y, pts[i].y, 1e-3);
  }
}

// ---------------------------------------------------------------------------------------------
// Strides, repeatability, errors

TEST(LkScalar, SubImageViewGivesIdenticalResults) {
  const int w = 151, h = 113;  // odd sizes
  const Image a = render(w, h, 0, 0);
  const Image b = render(w, h, 2.3, -1.7);
  const auto pa = test::embed_in_larger(a.view(), 13, 1);
  const auto pb = test::embed_in_larger(b.view(), 13, 2);
  ASSERT_NE(pa.view.stride, pa.view.width);
  auto lk = make_configured({w, h});
  auto pts = grid(w, h, 4, 9);
  pts.push_back({-5.f, 30.f});  // border handling must not read the surrounding buffer
  pts.push_back({w + 4.f, 50.f});
  const Tracked t1 = run_lk(*lk, a.view(), b.view(), pts);
  const Tracked t2 = run_lk(*lk, pa.view, pb.view, pts);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(t1.status[i], t2.status[i]) << i;
    EXPECT_EQ(t1.pos[i].x, t2.pos[i].x) << i;
    EXPECT_EQ(t1.pos[i].y, t2.pos[i].y) << i;
  }
}

TEST(LkScalar, RunTwiceGivesIdenticalResults) {
  const int w = 160, h = 120;
  const Image a = test::textured_image(w, h, 11);
  const Image b = test::textured_image(w, h, 12);  // unrelated: exercises every status path
  const Image c = render(w, h, 0, 0);
  const Image d = render(w, h, 3.1, 2.2);
  auto lk = make_configured({w, h});
  const auto pts = grid(w, h, 0, 7);
  const Tracked t1 = run_lk(*lk, c.view(), d.view(), pts);
  (void)run_lk(*lk, a.view(), b.view(), pts);
  const Tracked t2 = run_lk(*lk, c.view(), d.view(), pts);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(t1.status[i], t2.status[i]) << i;
    EXPECT_EQ(t1.pos[i].x, t2.pos[i].x) << i;
    EXPECT_EQ(t1.pos[i].y, t2.pos[i].y) << i;
  }
}

TEST(LkScalar, EmptyPointListIsFine) {
  const Image a = render(64, 48, 0, 0);
  auto lk = make_configured({64, 48});
  std::vector<Point2f> none;
  std::vector<std::uint8_t> st;
  EXPECT_NO_THROW(lk->run(a.view(), a.view(), none, none, st));
}

TEST(LkScalar, ImagesSmallerThanTheWindowStillTrack) {
  // Only the base level; the window reads reflected pixels all around.
  const Image a = render(16, 12, 0, 0);
  const Image b = render(16, 12, 0.3, 0.2);
  auto lk = make_configured({16, 12});
  const Tracked t = run_lk(*lk, a.view(), b.view(), {{8.f, 6.f}});
  EXPECT_EQ(t.status[0], 1);
  EXPECT_TRUE(std::isfinite(t.pos[0].x) && std::isfinite(t.pos[0].y));
}

TEST(LkScalar, ConfigureAndRunErrors) {
  auto lk = make_lk(Backend::scalar);
  const Image a = render(64, 48, 0, 0);
  std::vector<Point2f> pts(3, Point2f{30.f, 20.f}), out(3);
  std::vector<std::uint8_t> st(3);
  EXPECT_THROW(lk->run(a.view(), a.view(), pts, out, st), Error);  // not configured
  LkParams bad;
  bad.window = 20;
  EXPECT_THROW(lk->configure({64, 48}, bad), Error);
  bad = {};
  bad.levels = -1;
  EXPECT_THROW(lk->configure({64, 48}, bad), Error);
  EXPECT_THROW(lk->configure({0, 48}, LkParams{}), Error);

  LkParams params;
  params.max_points = 2;
  lk->configure({64, 48}, params);
  EXPECT_THROW(lk->run(a.view(), a.view(), pts, out, st), Error);  // 3 > max_points
  pts.resize(2);
  EXPECT_THROW(lk->run(a.view(), a.view(), pts, out, st), Error);  // tracked size
  out.resize(2);
  EXPECT_THROW(lk->run(a.view(), a.view(), pts, out, st), Error);  // status size
  st.resize(2);
  EXPECT_NO_THROW(lk->run(a.view(), a.view(), pts, out, st));
  const Image other = render(65, 48, 0, 0);
  EXPECT_THROW(lk->run(other.view(), a.view(), pts, out, st), Error);
  EXPECT_THROW(lk->run(a.view(), other.view(), pts, out, st), Error);
  const Image colour(64, 48, 3);
  EXPECT_THROW(lk->run(colour.view(), a.view(), pts, out, st), Error);
}

}  // namespace
}  // namespace landsight
