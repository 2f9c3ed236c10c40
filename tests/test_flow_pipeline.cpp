// FlowPipeline end to end on synthetic frame pairs with known motion: an exact integer shift
// (zero divergence) and a zoom about the principal point (known divergence).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "landsight/error.h"
#include "landsight/flow_pipeline.h"
#include "test_support.h"

namespace landsight {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// A smooth version of the textured test image ([1 4 6 4 1]/16 twice, separable), kept in
// float so that a resampled frame is interpolated from the same continuous-valued texture.
std::vector<float> smooth_texture(int width, int height, std::uint32_t seed) {
  const Image base = test::textured_image(width, height, seed);
  std::vector<float> a(static_cast<std::size_t>(width) * height), b(a.size());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) a[static_cast<std::size_t>(y) * width + x] = base.at(x, y);
  const float k[5] = {1 / 16.f, 4 / 16.f, 6 / 16.f, 4 / 16.f, 1 / 16.f};
  auto clampi = [](int v, int hi) { return std::clamp(v, 0, hi - 1); };
  for (int pass = 0; pass < 2; ++pass) {
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        float s = 0;
        for (int d = -2; d <= 2; ++d)
          s += k[d + 2] * a[static_cast<std::size_t>(y) * width + clampi(x + d, width)];
        b[static_cast<std::size_t>(y) * width + x] = s;
      }
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        float s = 0;
        for (int d = -2; d <= 2; ++d)
          s += k[d + 2] * b[static_cast<std::size_t>(clampi(y + d, height)) * width + x];
        a[static_cast<std::size_t>(y) * width + x] = s;
      }
  }
  return a;
}

float bilinear(const std::vector<float>& t, int width, int height, double x, double y) {
  x = std::clamp(x, 0.0, width - 1.001);
  y = std::clamp(y, 0.0, height - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  auto at = [&](int xx, int yy) { return t[static_cast<std::size_t>(yy) * width + xx]; };
  return static_cast<float>((1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
                            ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1)));
}

Image to_image(int width, int height, auto&& value) {
  Image img(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      img.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(value(x, y)), 0L, 255L));
  return img;
}

FlowPipeline configured_pipeline(FlowConfig config = {}) {
  FlowPipeline p;
  p.configure({kWidth, kHeight}, config);
  return p;
}

TEST(FlowPipeline, IntegerShiftGivesConstantFlow) {
  // Both frames are windows of one larger image, the second 3 px left and 2 px up of the first:
  // the content moves 3 px right and 2 px down, exactly, with no border effects.
  const Image big = test::textured_image(kWidth + 40, kHeight + 40, 21);
  const ImageView prev = big.view().sub(20, 20, kWidth, kHeight);
  const ImageView next = big.view().sub(17, 18, kWidth, kHeight);
  FlowPipeline pipeline = configured_pipeline();
  const FramePairFlow r = pipeline.process(prev, next, 1.0 / 60.0, std::nullopt, 0);
  std::printf("[ shift ] corners %d tracked %d valid %d eps %.4f px pu0 %.4f pv0 %.4f div %.2e\n",
              r.corners, r.tracked, r.fit.valid, r.fit.eps, r.fit.pu[0], r.fit.pv[0],
              r.fit.divergence_per_frame);
  EXPECT_GE(r.corners, 20);
  EXPECT_GE(r.tracked, r.corners * 8 / 10);
  ASSERT_EQ(r.flow.size(), static_cast<std::size_t>(r.tracked));
  ASSERT_EQ(r.selected.size(), static_cast<std::size_t>(r.corners));
  ASSERT_TRUE(r.fit.valid);
  EXPECT_LT(r.fit.eps, 0.1);
  EXPECT_NEAR(r.fit.pu[0], 3.0, 0.05);
  EXPECT_NEAR(r.fit.pv[0], 2.0, 0.05);
  EXPECT_NEAR(r.fit.divergence_per_frame, 0.0, 1e-3);
  EXPECT_NEAR(r.divergence, r.fit.divergence_per_frame * 60.0, 1e-9);

  // Zero gyro rates change nothing; the same frame index gives the same result.
  const FramePairFlow again = pipeline.process(prev, next, 1.0 / 60.0, GyroRates{}, 0);
  EXPECT_EQ(again.tracked, r.tracked);
  EXPECT_EQ(again.fit.eps, r.fit.eps);
  EXPECT_EQ(again.fit.pu, r.fit.pu);
}

TEST(FlowPipeline, ZoomGivesDivergence) {
  // Second frame = the first scaled by s about the principal point: a point at offset d from the
  // centre moves to s*d, so u = (s - 1)(px - cx) and divergence_per_frame = s - 1.
  constexpr double kScale = 1.02;
  const std::vector<float> tex = smooth_texture(kWidth, kHeight, 5);
  const double cx = (kWidth - 1) / 2.0, cy = (kHeight - 1) / 2.0;
  const Image prev = to_image(kWidth, kHeight, [&](int x, int y) {
    return tex[static_cast<std::size_t>(y) * kWidth + x];
  });
  const Image next = to_image(kWidth, kHeight, [&](int x, int y) {
    return bilinear(tex, kWidth, kHeight, cx + (x - cx) / kScale, cy + (y - cy) / kScale);
  });
  FlowConfig config;
  config.select.max_corners = 60;  // more points: a steadier divergence estimate
  FlowPipeline pipeline = configured_pipeline(config);
  const FramePairFlow r = pipeline.process(prev.view(), next.view(), 0.05, std::nullopt, 3);
  std::printf("[ zoom ] corners %d tracked %d valid %d eps %.4f px divergence/frame %.5f "
              "(expected %.5f)\n",
              r.corners, r.tracked, r.fit.valid, r.fit.eps, r.fit.divergence_per_frame,
              kScale - 1);
  EXPECT_GE(r.corners, 10);
  ASSERT_TRUE(r.fit.valid);
  // Tolerance: 5 % of the expected 0.02 (measured: 0.3 %). LK on bilinearly resampled 8-bit frames is accurate
  // to a few hundredths of a pixel, over offsets of up to ~150 px.
  EXPECT_NEAR(r.fit.divergence_per_frame, kScale - 1, 0.001);
  EXPECT_GT(r.divergence, 0.0);
  EXPECT_NEAR(r.divergence, r.fit.divergence_per_frame / 0.05, 1e-9);
}

TEST(FlowPipeline, FlatImageGivesInvalidFitWithoutThrowing) {
  const Image flat(kWidth, kHeight, 1, 128);
  FlowPipeline pipeline = configured_pipeline();
  FramePairFlow r;
  ASSERT_NO_THROW(r = pipeline.process(flat.view(), flat.view(), 1.0 / 60.0, std::nullopt, 0));
  EXPECT_LT(r.corners, 5);
  EXPECT_FALSE(r.fit.valid);
  EXPECT_EQ(r.divergence, 0.0);
}

TEST(FlowPipeline, BadInputThrows) {
  FlowPipeline unconfigured;
  const Image img(kWidth, kHeight, 1, 128);
  EXPECT_THROW(unconfigured.process(img.view(), img.view(), 0.02, std::nullopt, 0), Error);
  FlowPipeline pipeline = configured_pipeline();
  EXPECT_THROW(pipeline.process(img.view(), img.view(), 0.0, std::nullopt, 0), Error);
  FlowConfig bad;
  bad.fit.hypotheses = 0;
  FlowPipeline p2;
  EXPECT_THROW(p2.configure({kWidth, kHeight}, bad), Error);
}

}  // namespace
}  // namespace landsight
