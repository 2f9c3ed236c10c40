// Every non-scalar lk backend (stage_ports("lk"): sse41, avx2, neon, opencl) against lk/scalar,
// on
// textured image pairs with sub-pixel and multi-pixel motion, odd sizes, every window class
// (w8 = 0, 1, 2, odd and even numbers of 8-column groups), 0..4 levels, sub-image views with
// stride != width, points near and beyond the borders, flat (lost) regions, extreme contrast
// (large residuals, where the kernels' exact integer sums cannot be used and they fall back to
// the float chains), and repeated runs on the same object. Below the stage, each backend's
// kernels (simd/lk_driver.h: template, mismatch sums, pyrDown) are fuzzed directly against the
// scalar kernels on random and extreme patches, every window size and partial gradient bounds.
//
// The CPU backends are held to more than DESIGN.md's "within 0.01 px": the SIMD kernels compute
// the same integers and the same float operations in the same order as the scalar ones (see
// simd/lk_x86.h), so anything but bit-identical positions (every bit of every float, lost
// points included) and identical status is a bug. lk/opencl is held to DESIGN.md's OpenCL
// contract over each test's points: status identical for >= 99 % and, for >= 99 % of the
// points scalar tracks, the position within 0.01 px; the tests also count and print how many
// points differ in any bit (its kernels repeat the scalar arithmetic, see lk_opencl.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/pyramid.h"
#include "landsight/config.h"
#include "landsight/error.h"
#include "landsight/lk.h"
#include "simd/lk_driver.h"
#include "test_support.h"

namespace landsight {
namespace {

class LkEquivalence : public ::testing::TestWithParam<Backend> {};

struct Tally {
  explicit Tally(Backend b) : exact(b != Backend::opencl) {}
  bool exact;                  // bit-identity required (CPU backends), else DESIGN.md's contract
  std::size_t points = 0;      // points compared
  std::size_t tracked = 0;     // of which scalar tracked
  std::size_t mismatches = 0;  // points whose status or position bits differ
  double worst_px = 0;         // largest position difference among tracked points
  std::size_t status_differs = 0;  // contract mode: points whose status differs
  std::size_t far = 0;             // contract mode: scalar-tracked points more than 0.01 px off
};

// Prints the tally and, for the contract mode, checks the 99 % bounds over the whole test.
void print(const Tally& t, Backend b) {
  std::cout << "[ info ] lk/" << backend_name(b) << ": " << t.points << " points (" << t.tracked
            << " tracked), " << t.mismatches << " differ in some bit";
  if (!t.exact) std::cout << ", " << t.status_differs << " in status, " << t.far << " by > 0.01 px";
  std::cout << ", worst deviation " << t.worst_px << " px\n";
  if (t.exact) return;
  EXPECT_LE(static_cast<double>(t.status_differs), 0.01 * static_cast<double>(t.points));
  EXPECT_LE(static_cast<double>(t.far), 0.01 * static_cast<double>(t.tracked));
}

// The content of `src` moved by (dx, dy) (pixel (x, y) shows src at (x - dx, y - dy), bilinear,
// clamped at the edges), plus a little deterministic noise: a realistic next frame.
Image moved(const Image& src, double dx, double dy, std::uint32_t seed) {
  Image out(src.width(), src.height());
  std::uint32_t state = seed;
  for (int y = 0; y < src.height(); ++y)
    for (int x = 0; x < src.width(); ++x) {
      const double sx = std::clamp(x - dx, 0.0, src.width() - 1.0);
      const double sy = std::clamp(y - dy, 0.0, src.height() - 1.0);
      const int x0 = std::min(static_cast<int>(sx), src.width() - 1);
      const int y0 = std::min(static_cast<int>(sy), src.height() - 1);
      const int x1 = std::min(x0 + 1, src.width() - 1), y1 = std::min(y0 + 1, src.height() - 1);
      const double a = sx - x0, b = sy - y0;
      const double v = (1 - a) * (1 - b) * src.at(x0, y0) + a * (1 - b) * src.at(x1, y0) +
                       (1 - a) * b * src.at(x0, y1) + a * b * src.at(x1, y1);
      state = state * 1664525u + 1013904223u;
      const double noise = static_cast<double>(state >> 30) - 1.5;  // -1.5 .. 1.5
      out.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v + noise), 0L, 255L));
    }
  return out;
}

// A grid of sub-pixel points over the whole image and a margin beyond it, plus special ones.
std::vector<Point2f> points_for(int w, int h, int win, std::uint32_t seed) {
  std::vector<Point2f> pts;
  std::uint32_t state = seed;
  auto frac = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / static_cast<float>(1 << 24);
  };
  const int step = std::max(3, std::min(w, h) / 9);
  for (int y = -win / 2 - 2; y < h + win / 2 + 2; y += step)
    for (int x = -win / 2 - 2; x < w + win / 2 + 2; x += step)
      pts.push_back({static_cast<float>(x) + frac(), static_cast<float>(y) + frac()});
  // Exactly on and next to the borders, and hopeless ones.
  const float fw = static_cast<float>(w), fh = static_cast<float>(h);
  for (Point2f p : {Point2f{0, 0}, Point2f{fw - 1, fh - 1}, Point2f{0.5f, fh - 1.5f},
                    Point2f{fw - 0.75f, 0.25f}, Point2f{fw / 2, -0.999f}, Point2f{-0.001f, fh / 2},
                    Point2f{fw + win, fh / 2}, Point2f{1e30f, 3.f}, Point2f{-1e30f, -1e30f},
                    Point2f{std::numeric_limits<float>::quiet_NaN(), 4.f},
                    Point2f{4.f, std::numeric_limits<float>::infinity()}})
    pts.push_back(p);
  return pts;
}

struct Result {
  std::vector<Point2f> pos;
  std::vector<std::uint8_t> status;
};

Result track(LkStage& lk, const GreyView& a, const GreyView& b, const std::vector<Point2f>& pts) {
  Result r;
  r.pos.assign(pts.size(), Point2f{-7.f, -7.f});
  r.status.assign(pts.size(), 7);
  lk.run(a, b, pts, r.pos, r.status);
  return r;
}

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

void expect_identical(const Result& want, const Result& got, const std::vector<Point2f>& pts,
                      Tally& tally, const std::string& what) {
  ASSERT_EQ(want.pos.size(), got.pos.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ++tally.points;
    if (want.status[i] == 1) {
      ++tally.tracked;
      tally.worst_px = std::max(tally.worst_px, std::hypot(static_cast<double>(want.pos[i].x) - got.pos[i].x,
                                                           static_cast<double>(want.pos[i].y) - got.pos[i].y));
    }
    const bool same = want.status[i] == got.status[i] && same_bits(want.pos[i].x, got.pos[i].x) &&
                      same_bits(want.pos[i].y, got.pos[i].y);
    if (!tally.exact) {
      const double d = std::hypot(static_cast<double>(want.pos[i].x) - got.pos[i].x,
                                  static_cast<double>(want.pos[i].y) - got.pos[i].y);
      tally.status_differs += want.status[i] != got.status[i] ? 1 : 0;
      tally.far += want.status[i] == 1 && !(d <= 0.01) ? 1 : 0;
      tally.mismatches += same ? 0 : 1;
      continue;
    }
    if (!same) {
      ++bad;
      if (bad <= 5)
        ADD_FAILURE() << what << ": point " << i << " (" << pts[i].x << ", " << pts[i].y
                      << "): scalar (" << want.pos[i].x << ", " << want.pos[i].y << ") status "
                      << int{want.status[i]} << ", got (" << got.pos[i].x << ", " << got.pos[i].y
                      << ") status " << int{got.status[i]};
    }
  }
  tally.mismatches += bad;
  EXPECT_EQ(bad, 0u) << what;
}

// Tracks pts from a to b with scalar and `backend` (run twice on the same object).
void compare(Backend backend, const GreyView& a, const GreyView& b, const std::vector<Point2f>& pts,
             const LkParams& params, Tally& tally, const std::string& what) {
  auto reference = make_lk(Backend::scalar);
  reference->configure(a.shape(), params);
  const Result want = track(*reference, a, b, pts);
  auto stage = make_lk(backend);
  stage->configure(a.shape(), params);
  expect_identical(want, track(*stage, a, b, pts), pts, tally, what);
  expect_identical(want, track(*stage, a, b, pts), pts, tally, what + " (second run)");
}

LkParams params_for(int window, int levels, int points) {
  LkParams p;
  p.window = window;
  p.levels = levels;
  p.max_points = std::max(1, points);
  return p;
}

TEST_P(LkEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_lk(b)->name(), "lk/" + std::string(backend_name(b)));
}

TEST_P(LkEquivalence, BitIdenticalOnTexturedPairsAcrossWindowsAndLevels) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  struct Case {
    int w, h, window, levels;
    double dx, dy;
  };
  const Case cases[] = {
      {320, 240, 21, 3, 1.7, -0.6},  {320, 240, 21, 3, 6.3, 4.2},   {321, 241, 21, 3, -2.2, 3.1},
      {161, 123, 3, 2, 0.4, 0.3},    {161, 123, 5, 1, 1.1, -0.8},   {161, 123, 7, 2, -1.3, 0.9},
      {161, 123, 9, 3, 2.6, 1.2},    {161, 123, 11, 0, 0.7, -0.2},  {161, 123, 15, 2, -0.9, -1.4},
      {161, 123, 17, 1, 1.9, 0.1},   {161, 123, 23, 2, -3.1, 2.4},  {161, 123, 25, 1, 0.3, 0.35},
      {201, 177, 31, 2, 4.4, -2.7},  {201, 177, 33, 1, -1.6, 1.6},  {201, 177, 41, 1, 2.2, 0.8},
      {203, 181, 51, 1, -2.5, 1.5},  {230, 230, 101, 0, 1.2, -0.7}, {97, 75, 21, 4, 0.6, 2.2},
      {64, 48, 9, 4, -1.1, 0.7},     {23, 19, 7, 1, 0.5, -0.5},     {40, 33, 21, 0, 0.8, 0.4},
  };
  std::uint32_t seed = 500;
  for (const Case& c : cases) {
    const Image a = test::textured_image(c.w, c.h, seed++);
    const Image next = moved(a, c.dx, c.dy, seed++);
    const auto pts = points_for(c.w, c.h, c.window, seed++);
    compare(b, a.view(), next.view(), pts, params_for(c.window, c.levels, static_cast<int>(pts.size())),
            tally,
            std::to_string(c.w) + "x" + std::to_string(c.h) + " window " + std::to_string(c.window) +
                " levels " + std::to_string(c.levels));
  }
  print(tally, b);
}

TEST_P(LkEquivalence, BitIdenticalOnSubImageViews) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  for (int w : {67, 151, 321}) {
    const int h = w * 3 / 4 + 1;
    const Image a = test::textured_image(w, h, static_cast<std::uint32_t>(w));
    const Image next = moved(a, 2.4, -1.3, static_cast<std::uint32_t>(w + 1));
    const auto pts = points_for(w, h, 21, static_cast<std::uint32_t>(w + 2));
    const LkParams params = params_for(21, 3, static_cast<int>(pts.size()));
    auto reference = make_lk(Backend::scalar);
    reference->configure(a.shape(), params);
    const Result want = track(*reference, a.view(), next.view(), pts);
    for (int pad : {1, 5, 24}) {
      const auto pa = test::embed_in_larger(a.view(), pad, static_cast<std::uint32_t>(w + pad));
      const auto pb = test::embed_in_larger(next.view(), pad, static_cast<std::uint32_t>(w + pad + 1));
      ASSERT_NE(pa.view.stride, pa.view.width);
      auto stage = make_lk(b);
      stage->configure(a.shape(), params);
      // The view gives what the tightly packed copy gives with scalar (neighbouring noise ignored).
      expect_identical(want, track(*stage, pa.view, pb.view, pts), pts, tally,
                       "view " + std::to_string(w) + " pad " + std::to_string(pad));
      compare(b, pa.view, pb.view, pts, params, tally, "view vs scalar on the view");
    }
  }
  print(tally, b);
}

// Windows that touch the image edges at the base level (reflected copies), points whose window
// leaves the image (lost), and windows whose last row is the image's last row (read slack).
TEST_P(LkEquivalence, BitIdenticalNearBordersAndForLostPoints) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  for (int window : {7, 21, 31}) {
    const int w = 120, h = 90;
    const Image a = test::textured_image(w, h, static_cast<std::uint32_t>(window));
    const Image next = moved(a, -3.5, 2.75, static_cast<std::uint32_t>(window + 1));
    std::vector<Point2f> pts;
    const float half = static_cast<float>(window / 2);
    for (float off : {-half - 1.5f, -half - 0.25f, -half + 0.5f, -0.5f, 0.f, 0.3f, half - 0.5f, half, half + 1.25f}) {
      for (float t : {0.2f, 0.5f, 0.8f}) {
        pts.push_back({off, t * h});                       // left edge
        pts.push_back({static_cast<float>(w - 1) - off, t * h});  // right edge
        pts.push_back({t * w, off});                       // top edge
        pts.push_back({t * w, static_cast<float>(h - 1) - off});  // bottom edge
      }
      pts.push_back({static_cast<float>(w - 1) - off, static_cast<float>(h - 1) - off});  // corner
      pts.push_back({off, off});
    }
    compare(b, a.view(), next.view(), pts, params_for(window, 2, static_cast<int>(pts.size())), tally,
            "borders, window " + std::to_string(window));
  }
  print(tally, b);
}

// Flat regions (eigenvalue test: lost) next to textured ones, and identical images.
TEST_P(LkEquivalence, BitIdenticalOnFlatRegionsAndIdenticalImages) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  Image a = test::textured_image(160, 120, 9);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 70; ++x) a.at(x, y) = 100;
  const Image next = moved(a, 1.2, 0.4, 10);
  const auto pts = points_for(160, 120, 21, 11);
  const LkParams params = params_for(21, 3, static_cast<int>(pts.size()));
  compare(b, a.view(), next.view(), pts, params, tally, "flat band");
  compare(b, a.view(), a.view(), pts, params, tally, "identical images");
  print(tally, b);
}

// Salt-and-pepper images with large motion: residuals and gradients near their maxima, so the
// integer running sums exceed 2^24 and the kernels take their float-chain path.
TEST_P(LkEquivalence, BitIdenticalOnExtremeContrast) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  for (int window : {9, 21, 37}) {
    Image a(150, 110);
    std::uint32_t state = static_cast<std::uint32_t>(window);
    for (int y = 0; y < a.height(); ++y)
      for (int x = 0; x < a.width(); ++x) {
        state = state * 1664525u + 1013904223u;
        a.at(x, y) = (state >> 31) != 0 ? 255 : 0;
      }
    Image next(150, 110);
    for (int y = 0; y < 110; ++y)
      for (int x = 0; x < 150; ++x) {
        state = state * 1664525u + 1013904223u;
        next.at(x, y) = (state >> 28) == 0 ? static_cast<std::uint8_t>(255 - a.at(x, y))
                                           : a.at(std::max(0, x - 3), std::min(109, y + 2));
      }
    const auto pts = points_for(150, 110, window, static_cast<std::uint32_t>(window + 3));
    for (int levels : {0, 2})
      compare(b, a.view(), next.view(), pts, params_for(window, levels, static_cast<int>(pts.size())),
              tally, "salt and pepper, window " + std::to_string(window));
  }
  print(tally, b);
}

// Images smaller than the window: every base-level patch is a reflected copy.
TEST_P(LkEquivalence, BitIdenticalOnTinyImages) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  for (Shape s : {Shape{1, 1}, Shape{2, 9}, Shape{5, 3}, Shape{13, 11}, Shape{19, 24}}) {
    const Image a = test::textured_image(s.width, s.height, static_cast<std::uint32_t>(s.width * 31 + s.height));
    const Image next = moved(a, 0.6, -0.3, 3);
    const auto pts = points_for(s.width, s.height, 21, 4);
    compare(b, a.view(), next.view(), pts, params_for(21, 3, static_cast<int>(pts.size())), tally,
            "tiny " + std::to_string(s.width) + "x" + std::to_string(s.height));
  }
  print(tally, b);
}

// One object, reconfigured between shapes, windows and levels, keeps giving the scalar answer.
TEST_P(LkEquivalence, ReconfigureBetweenShapesAndWindows) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally(b);
  auto stage = make_lk(b);
  auto reference = make_lk(Backend::scalar);
  const struct {
    int w, h, window, levels;
  } cases[] = {{200, 150, 21, 3}, {101, 77, 9, 1}, {200, 150, 35, 2}, {64, 64, 21, 0}};
  std::uint32_t seed = 900;
  for (const auto& c : cases) {
    const Image a = test::textured_image(c.w, c.h, seed++);
    const Image next = moved(a, 1.4, -2.1, seed++);
    const auto pts = points_for(c.w, c.h, c.window, seed++);
    const LkParams params = params_for(c.window, c.levels, 2000);
    stage->configure(a.shape(), params);
    reference->configure(a.shape(), params);
    expect_identical(track(*reference, a.view(), next.view(), pts),
                     track(*stage, a.view(), next.view(), pts), pts, tally,
                     "reconfigured " + std::to_string(c.w) + "x" + std::to_string(c.h));
  }
  print(tally, b);
}

TEST_P(LkEquivalence, RejectsWhatScalarRejects) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  auto stage = make_lk(b);
  LkParams bad;
  bad.window = 4;
  EXPECT_THROW(stage->configure({50, 50}, bad), Error);
  EXPECT_THROW(stage->configure({0, 50}, LkParams{}), Error);
  const Image a = test::textured_image(50, 40, 1);
  std::vector<Point2f> pts(3, Point2f{20, 20}), out(3);
  std::vector<std::uint8_t> status(3);
  EXPECT_THROW(stage->run(a.view(), a.view(), pts, out, status), Error);  // not configured
  stage->configure({50, 40}, LkParams{});
  const Image other = test::textured_image(51, 40, 2);
  EXPECT_THROW(stage->run(a.view(), other.view(), pts, out, status), Error);
  std::vector<Point2f> short_out(2);
  EXPECT_THROW(stage->run(a.view(), a.view(), pts, short_out, status), Error);
  stage->run(a.view(), a.view(), pts, out, status);
  EXPECT_EQ(status[0], 1);
}

// ---------------------------------------------------------------------------------------------
// The kernels themselves.

const lk_driver::LkKernels* kernels_of(Backend b) {
#if LANDSIGHT_HAVE_SSE41
  if (b == Backend::sse41) return sse41::lk_kernels();
#endif
#if LANDSIGHT_HAVE_AVX2
  if (b == Backend::avx2) return avx2::lk_kernels();
#endif
#if LANDSIGHT_HAVE_NEON
  if (b == Backend::neon) return neon::lk_kernels();
#endif
  (void)b;
  return nullptr;
}

struct Rand {
  std::uint32_t state;
  std::uint32_t next() { return state = state * 1664525u + 1013904223u; }
  int below(int n) { return static_cast<int>((next() >> 8) % static_cast<std::uint32_t>(n)); }
};

// A 64-byte aligned buffer of n bytes.
struct Aligned {
  std::vector<std::uint8_t> bytes;
  void* data = nullptr;
  explicit Aligned(std::size_t n) : bytes(n + 64, 0xCD) {
    const auto a = reinterpret_cast<std::uintptr_t>(bytes.data());
    data = bytes.data() + (64 - a % 64) % 64;
  }
};

// A patch of n x n pixels with rows `stride` apart and `slack` bytes of noise after it: smooth,
// noisy, saturated (0/255) or constant.
std::vector<std::uint8_t> random_patch(int n, int stride, int slack, int kind, Rand& r) {
  std::vector<std::uint8_t> p(static_cast<std::size_t>(stride) * n + slack);
  for (auto& v : p) v = static_cast<std::uint8_t>(r.below(256));
  const int base = r.below(200), ax = r.below(9) - 4, ay = r.below(9) - 4;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      int v = 0;
      switch (kind) {
        case 0: v = base + ax * x + ay * y + r.below(5); break;  // smooth ramp
        case 1: v = r.below(256); break;                          // noise
        case 2: v = r.below(2) * 255; break;                      // salt and pepper
        default: v = base; break;                                 // flat
      }
      p[static_cast<std::size_t>(y) * stride + x] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
  return p;
}

lk_driver::Weights16 random_weights(Rand& r) {
  const int pick = r.below(4);
  if (pick == 0) return {16384, 0, 0, 0};  // integer position
  const int a = r.below(16385), b = r.below(16385 - a), c = r.below(16385 - a - b);
  return {static_cast<std::int16_t>(a), static_cast<std::int16_t>(b), static_cast<std::int16_t>(c),
          static_cast<std::int16_t>(16384 - a - b - c)};
}

// The CPU backends' kernels (simd/lk_driver.h) against the scalar kernels.
class LkKernelEquivalence : public ::testing::TestWithParam<Backend> {};

TEST_P(LkKernelEquivalence, KernelsMatchTheScalarKernelsBitForBit) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const lk_driver::LkKernels* k = kernels_of(b);
  ASSERT_NE(k, nullptr);
  const lk_driver::LkKernels* ref = lk_driver::scalar_kernels();
  ASSERT_GE(k->read_slack, 0);
  ASSERT_LE(k->read_slack, kPyramidSlack);
  Rand r{12345};
  std::size_t compared = 0, bad = 0;
  for (int win = 3; win <= 101; win += 2) {
    const int reps = win <= 41 ? 30 : 6;
    Aligned ws_ref(ref->workspace_bytes(win)), ws(k->workspace_bytes(win));
    for (int rep = 0; rep < reps; ++rep) {
      const int n1 = win + 1, n3 = win + 3;
      const int istride = n3 + r.below(40), jstride = n1 + r.below(40);
      const int kind = r.below(4);
      const auto ip = random_patch(n3, istride, k->read_slack, kind, r);
      const lk_driver::Weights16 w = random_weights(r);
      lk_driver::GradientBounds valid{0, n1, 0, n1};
      if (r.below(3) == 0) {  // a window at the level's edge: derivatives outside are 0
        valid.u0 = r.below(n1);
        valid.u1 = valid.u0 + 1 + r.below(n1 - valid.u0);
        valid.v0 = r.below(n1);
        valid.v1 = valid.v0 + 1 + r.below(n1 - valid.v0);
      }
      float want[3], got[3];
      ref->prepare(ip.data(), istride, win, valid, w, ws_ref.data, want);
      k->prepare(ip.data(), istride, win, valid, w, ws.data, got);
      ++compared;
      for (int i = 0; i < 3; ++i) {
        if (!same_bits(want[i], got[i])) {
          ++bad;
          ADD_FAILURE() << "prepare, window " << win << " kind " << kind << " sum " << i << ": "
                        << want[i] << " vs " << got[i];
        }
      }
      for (int it = 0; it < 4; ++it) {  // several iterations on the same template
        const auto jp = random_patch(n1, jstride, k->read_slack, it == 0 ? kind : r.below(4), r);
        const lk_driver::Weights16 wj = random_weights(r);
        float bw[2], bg[2];
        ref->mismatch(jp.data(), jstride, win, wj, ws_ref.data, bw);
        k->mismatch(jp.data(), jstride, win, wj, ws.data, bg);
        ++compared;
        for (int i = 0; i < 2; ++i) {
          if (!same_bits(bw[i], bg[i])) {
            ++bad;
            ADD_FAILURE() << "mismatch, window " << win << " kind " << kind << " b" << i + 1
                          << ": " << bw[i] << " vs " << bg[i];
          }
        }
      }
    }
  }
  std::cout << "[ info ] lk/" << backend_name(b) << " kernels: " << compared
            << " template and mismatch sums compared, " << bad << " differ\n";
  EXPECT_EQ(bad, 0u);
}

TEST_P(LkKernelEquivalence, PyrDownKernelIsBitExactAndWritesOnlyTheLevel) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const lk_driver::LkKernels* k = kernels_of(b);
  ASSERT_NE(k, nullptr);
  Rand r{777};
  std::vector<int> widths;
  for (int w = 1; w <= 40; ++w) widths.push_back(w);
  for (int w : {47, 63, 64, 65, 66, 97, 321, 640}) widths.push_back(w);
  for (int w : widths) {
    for (int h : {1, 2, 3, 5, 8, 33}) {
      const int stride = w + r.below(9);
      std::vector<std::uint8_t> src(static_cast<std::size_t>(stride) * h);
      for (auto& v : src) v = static_cast<std::uint8_t>(r.below(256));
      const Shape out = pyr_down_shape({w, h});
      const int dstride = out.width + 16;
      const std::uint8_t kSentinel = 0xA5;
      std::vector<std::uint8_t> want(static_cast<std::size_t>(dstride) * out.height, kSentinel), got = want;
      std::vector<std::uint16_t> tmp(static_cast<std::size_t>(w) + 4 + kPyramidSlack);
      pyr_down_scalar(src.data(), stride, w, h, want.data(), dstride, tmp.data());
      k->pyr_down(src.data(), stride, w, h, got.data(), dstride, tmp.data());
      ASSERT_EQ(want, got) << w << "x" << h;  // includes the untouched bytes right of each row
    }
  }
}

// Every port of lk besides scalar that this build has (stage_ports agrees with make_lk: see
// test_registry.cpp).
std::vector<Backend> lk_ports() {
  std::vector<Backend> out;
  for (Backend b : stage_ports("lk"))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Backends, LkEquivalence, ::testing::ValuesIn(lk_ports()),
                         test::BackendName());
// The CPU backends, whose kernels are plain functions the test can call.
INSTANTIATE_TEST_SUITE_P(Backends, LkKernelEquivalence,
                         ::testing::Values(Backend::sse41, Backend::avx2, Backend::neon),
                         test::BackendName());

}  // namespace
}  // namespace landsight
