// resample_image (the ground-scale normalisation's resampler) against OpenCV's cv::resize on
// the same input: INTER_LINEAR when enlarging, INTER_AREA when shrinking, and known answers
// (a constant image stays constant, the identity size copies).
#include <gtest/gtest.h>

#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "landsight/error.h"
#include "landsight/resample.h"

namespace landsight {
namespace {

Image noise_image(int w, int h, int c, std::uint32_t seed) {
  Image img(w, h, c);
  std::uint32_t s = seed;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w * c; ++x) {
      s = s * 1664525u + 1013904223u;
      img.row(y)[x] = static_cast<std::uint8_t>(s >> 24);
    }
  return img;
}

int max_difference_to_opencv(const Image& src, Shape size) {
  const Image ours = resample_image(src.view(), size);
  const cv::Mat in(src.height(), src.width(), CV_8UC(src.channels()),
                   const_cast<std::uint8_t*>(src.row(0)), static_cast<std::size_t>(src.stride()));
  cv::Mat ref;
  const bool shrink = size.width < src.width();
  cv::resize(in, ref, cv::Size(size.width, size.height), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  EXPECT_EQ(ours.width(), ref.cols);
  EXPECT_EQ(ours.height(), ref.rows);
  int worst = 0;
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols * src.channels(); ++x)
      worst = std::max(worst, std::abs(int{ours.row(y)[x]} - int{ref.ptr<std::uint8_t>(y)[x]}));
  return worst;
}

TEST(Resample, EnlargingMatchesOpenCvLinear) {
  for (int c : {1, 3}) {
    const Image src = noise_image(64, 48, c, 7u + static_cast<std::uint32_t>(c));
    for (double s : {1.25, 1.5, 2.0, 3.0}) {
      EXPECT_LE(max_difference_to_opencv(src, scaled_shape(src.view().shape(), s)), 1)
          << "channels " << c << " scale " << s;
    }
  }
}

TEST(Resample, ShrinkingMatchesOpenCvArea) {
  for (int c : {1, 3}) {
    const Image src = noise_image(96, 72, c, 11u + static_cast<std::uint32_t>(c));
    for (double s : {0.85, 0.75, 0.5, 1.0 / 3.0}) {
      EXPECT_LE(max_difference_to_opencv(src, scaled_shape(src.view().shape(), s)), 1)
          << "channels " << c << " scale " << s;
    }
  }
}

TEST(Resample, KnownAnswers) {
  const Image grey(40, 30, 1, 137);
  for (double s : {0.5, 0.85, 1.7, 2.0}) {
    const Image out = resample_image(grey.view(), scaled_shape(grey.view().shape(), s));
    for (int y = 0; y < out.height(); ++y)
      for (int x = 0; x < out.width(); ++x) ASSERT_EQ(out.at(x, y), 137) << "scale " << s;
  }
  const Image src = noise_image(33, 21, 3, 5u);
  const Image same = resample_image(src.view(), src.view().shape());
  for (int y = 0; y < src.height(); ++y)
    for (int x = 0; x < src.width() * 3; ++x) ASSERT_EQ(same.row(y)[x], src.row(y)[x]);
  EXPECT_EQ(scaled_shape({320, 240}, 2.0), (Shape{640, 480}));
  EXPECT_EQ(scaled_shape({320, 240}, 0.001), (Shape{1, 1}));
  EXPECT_THROW(scaled_shape({320, 240}, 0.0), Error);
  EXPECT_THROW(resample_image(ImageView{}, {4, 4}), Error);
  EXPECT_THROW(resample_image(src.view(), {0, 4}), Error);
}

TEST(Resample, AReusedResamplerEqualsAFreshOneAndKeepsItsBuffer) {
  const Image a = noise_image(40, 30, 3, 21u), b = noise_image(50, 20, 3, 22u);
  Resampler r;
  Image out;
  const struct {
    const Image* src;
    Shape size;
  } steps[] = {{&a, {80, 60}}, {&a, {20, 15}}, {&b, {80, 60}}, {&b, {80, 60}}};
  const std::uint8_t* kept = nullptr;
  for (const auto& step : steps) {
    r.run(step.src->view(), step.size, out);
    const Image fresh = resample_image(step.src->view(), step.size);
    ASSERT_EQ(out.view().shape(), step.size);
    for (int y = 0; y < step.size.height; ++y)
      for (int x = 0; x < step.size.width * 3; ++x) ASSERT_EQ(out.row(y)[x], fresh.row(y)[x]);
    const std::uint8_t* data = out.row(0);
    if (step.src == &b && kept != nullptr) {
      EXPECT_EQ(data, kept);  // the same size again: no new buffer
    }
    if (step.src == &b) kept = data;
  }
}

}  // namespace
}  // namespace landsight
