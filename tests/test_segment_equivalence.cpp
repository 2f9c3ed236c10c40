// Every segment backend (sse41, avx2, avx512, neon, opencl) against segment/scalar: in exact mode the
// label grid is bit-identical (each label is the exact nearest texton, ties to the lowest
// index, so every correct backend gives the same grid) and so is the map (the same integer box
// sums: through the same driver on the CPU, as long integers on an OpenCL device, which leaves
// only the final affine step in double to the host); sampled maps are identical too. The
// contract allows 1e-5 relative for OpenCL; these tests hold it to bit equality, which it meets. On textured images of many shapes
// and every channel count, sub-image views with stride != width, the stress cases of
// segment_cases.h (ties, flat images, floating-point dictionaries, more textons than a lane
// group, patch sizes 1..10), reconfigured stages, and repeated runs on one object.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "landsight/segment.h"
#include "segment_cases.h"
#include "test_support.h"

namespace landsight {
namespace {

struct Tally {
  std::size_t positions = 0;   // label-grid positions compared
  std::size_t mismatches = 0;  // positions with another label
  std::size_t windows = 0;     // map values compared
  std::size_t map_mismatches = 0;
};

std::vector<float> run(SegmentStage& stage, const ImageView& image) {
  std::vector<float> map(static_cast<std::size_t>(stage.grid().rows) * stage.grid().cols, -1.0f);
  stage.run(image, map);
  return map;
}

void compare(Backend backend, const ImageView& view, const TextonDictionary& d,
             const SegmentParams& params, const std::string& what, Tally& tally,
             RegressionFeatures features = RegressionFeatures::histogram,
             RegressionTarget target = RegressionTarget::linear) {
  SCOPED_TRACE(what + ", features " + std::string(regression_features_name(features)) + ", target " +
               std::string(regression_target_name(target)));
  LinearRegression reg = test::random_regression(d.textons, 3u);
  reg.features = features;
  if (target == RegressionTarget::log) {
    // Capped inside the windows' range of linear parts (1 to 5): windows on both sides.
    reg.target = target;
    reg.target_offset = 0.01;
    reg.learnt_max = 3.0;
  }
  auto reference = make_segment(Backend::scalar);
  reference->configure(view.shape(), d, reg, params);
  const std::vector<float> expect = run(*reference, view);
  const std::vector<std::uint16_t> expect_labels(reference->labels().begin(), reference->labels().end());

  auto stage = make_segment(backend);
  stage->configure(view.shape(), d, reg, params);
  for (int pass = 0; pass < 2; ++pass) {  // leaked state would show in the second run
    const std::vector<float> map = run(*stage, view);
    const auto labels = stage->labels();
    ASSERT_EQ(labels.size(), expect_labels.size());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) bad += labels[i] != expect_labels[i];
    std::size_t bad_map = 0;
    for (std::size_t i = 0; i < map.size(); ++i) bad_map += map[i] != expect[i];
    tally.positions += labels.size();
    tally.mismatches += bad;
    tally.windows += map.size();
    tally.map_mismatches += bad_map;
    EXPECT_EQ(bad, 0u) << "pass " << pass << ": labels differ at " << bad << " of " << labels.size();
    EXPECT_EQ(map, expect) << "pass " << pass;
  }
}

void report(Backend b, const char* what, const Tally& t) {
  std::printf("[segment/%s %s] %zu positions, %zu label mismatches; %zu windows, %zu map mismatches\n",
              std::string(backend_name(b)).c_str(), what, t.positions, t.mismatches, t.windows,
              t.map_mismatches);
}

class SegmentEquivalence : public ::testing::TestWithParam<Backend> {};

TEST_P(SegmentEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_segment(b)->name(), "segment/" + std::string(backend_name(b)));
}

TEST_P(SegmentEquivalence, ExactBitIdenticalOnManyShapes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  // 69 and 130 wide: rows of exactly 64 (patch 6) and 128 (patch 3) positions, whole chunks of
  // the x86 kernel (segment_x86.h); the others end in a partial chunk.
  const int shapes[][2] = {{9, 8}, {17, 13}, {33, 20}, {64, 48}, {69, 20}, {97, 71}, {130, 11}, {161, 45}};
  std::uint32_t seed = 300;
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::uyvy, PixelFormat::bgr}) {
    const int ch = pixel_format_channels(f);
    for (const auto& wh : shapes) {
      for (int patch : {3, 6}) {
        if (wh[0] < patch + 2 || wh[1] < patch + 2) continue;
        const Image img = test::multi_channel_image(wh[0], wh[1], ch, seed++);
        const test::PaddedImage padded = test::embed_in_larger(img.view(), 5, seed++);
        // bgr 6x6 with the landsight preset's 50 textons (two lane groups on x86), the rest
        // with the paper's 30 (one).
        const int textons = f == PixelFormat::bgr && patch == 6 ? 50 : 30;
        const TextonDictionary d = test::dictionary_from(img.view(), f, textons, patch, seed++);
        for (int stride : {1, 4}) {
          SegmentParams params;
          params.mode = SegmentMode::exact;
          params.window = std::min({wh[0], wh[1], 21});
          params.stride = stride;
          compare(b, padded.view, d, params,
                  std::string(pixel_format_name(f)) + " " + std::to_string(wh[0]) + "x" +
                      std::to_string(wh[1]) + " patch " + std::to_string(patch) + " stride " +
                      std::to_string(stride),
                  tally);
        }
      }
    }
  }
  report(b, "shapes", tally);
}

TEST_P(SegmentEquivalence, ExactBitIdenticalOnStressCases) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  std::uint32_t seed = 900;
  for (const test::StressCase& c : test::stress_cases()) {
    const test::PaddedImage padded = test::embed_in_larger(c.image.view(), 4, seed++);
    SegmentParams params;
    params.mode = SegmentMode::exact;
    params.window = std::min(c.image.width(), c.image.height()) - 2;
    params.stride = 2;
    compare(b, padded.view, c.dictionary, params, c.name, tally);
  }
  report(b, "stress", tally);
}

// Sampled mode with integer dictionaries (backends may label through the exact grid) and
// floating-point ones (per drawn position), every channel count, sub-image views.
TEST_P(SegmentEquivalence, SampledIdenticalOnShapesAndDictionaries) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const int shapes[][2] = {{23, 19}, {97, 71}};
  std::uint32_t seed = 700;
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::uyvy, PixelFormat::bgr}) {
    const int ch = pixel_format_channels(f);
    for (const auto& wh : shapes) {
      const Image img = test::multi_channel_image(wh[0], wh[1], ch, seed++);
      const test::PaddedImage padded = test::embed_in_larger(img.view(), 3, seed++);
      TextonDictionary d = test::dictionary_from(img.view(), f, 20, 5, seed++);
      for (bool floats : {false, true}) {
        if (floats)
          for (float& v : d.values) v += 0.25f;
        SegmentParams params;
        params.mode = SegmentMode::sampled;
        params.window = std::min({wh[0], wh[1], 17});
        params.stride = 3;
        params.patches = 21;
        params.seed = seed++;
        compare(b, padded.view, d, params,
                std::string(pixel_format_name(f)) + " " + std::to_string(wh[0]) + "x" +
                    std::to_string(wh[1]) + (floats ? " float" : " integer"),
                tally);
      }
    }
  }
  report(b, "sampled", tally);
}

TEST_P(SegmentEquivalence, PaperSettingsOnAFullFrame) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const Image img = test::multi_channel_image(320, 240, 3, 77u);
  const TextonDictionary d = test::dictionary_from(img.view(), PixelFormat::bgr, 30, 6, 78u);
  for (SegmentMode mode : {SegmentMode::exact, SegmentMode::sampled}) {
    for (RegressionFeatures f : {RegressionFeatures::histogram, RegressionFeatures::sqrt}) {
      SegmentParams params;  // window 50, stride 4, 50 patches
      params.mode = mode;
      compare(b, img.view(), d, params, std::string(segment_mode_name(mode)), tally, f);
    }
  }
  report(b, "320x240", tally);
}

TEST_P(SegmentEquivalence, SqrtFeaturesBitIdenticalOnShapesAndStrides) {
  // A regression in sqrt(q): exact-mode windows are counted (core/window_count_map.h), not box
  // sums; strides below, equal to and above the window's positions, and windows that just fit.
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  std::uint32_t seed = 900;
  const int shapes[][2] = {{23, 17}, {64, 48}, {97, 71}};
  for (const auto& wh : shapes) {
    const Image img = test::multi_channel_image(wh[0], wh[1], 3, seed++);
    const TextonDictionary d = test::dictionary_from(img.view(), PixelFormat::bgr, 50, 6, seed++);
    for (int window : {12, 17}) {
      for (int stride : {1, 3, 7, 16}) {
        SegmentParams params;
        params.mode = SegmentMode::exact;
        params.window = window;
        params.stride = stride;
        compare(b, img.view(), d, params,
                std::to_string(wh[0]) + "x" + std::to_string(wh[1]) + " window " +
                    std::to_string(window) + " stride " + std::to_string(stride),
                tally, RegressionFeatures::sqrt);
      }
    }
  }
  report(b, "sqrt features", tally);
}

TEST_P(SegmentEquivalence, LogTargetBitIdenticalOnShapesAndStrides) {
  // A regression learnt on log(eps* + c): every map value goes through the same response
  // (exp of the capped linear part, minus c) after the box sums or the counts.
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  std::uint32_t seed = 950;
  const int shapes[][2] = {{23, 17}, {97, 71}};
  for (const auto& wh : shapes) {
    const Image img = test::multi_channel_image(wh[0], wh[1], 3, seed++);
    const TextonDictionary d = test::dictionary_from(img.view(), PixelFormat::bgr, 50, 6, seed++);
    for (SegmentMode mode : {SegmentMode::exact, SegmentMode::sampled}) {
      for (RegressionFeatures f : {RegressionFeatures::histogram, RegressionFeatures::sqrt}) {
        for (int stride : {1, 7}) {
          SegmentParams params;
          params.mode = mode;
          params.window = 17;
          params.stride = stride;
          compare(b, img.view(), d, params,
                  std::to_string(wh[0]) + "x" + std::to_string(wh[1]) + " " +
                      std::string(segment_mode_name(mode)) + " stride " + std::to_string(stride),
                  tally, f, RegressionTarget::log);
        }
      }
    }
  }
  report(b, "log target", tally);
}

TEST_P(SegmentEquivalence, ReconfiguredStageMatches) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // One object through exact (fast path), sampled, exact with a float dictionary (wide path),
  // exact on another shape: each run equals a fresh scalar stage's.
  const Image a = test::multi_channel_image(70, 52, 3, 5u);
  const Image c = test::multi_channel_image(45, 61, 3, 6u);
  TextonDictionary d = test::dictionary_from(a.view(), PixelFormat::bgr, 30, 6, 7u);
  TextonDictionary df = d;
  for (float& v : df.values) v += 0.375f;
  const LinearRegression reg = test::random_regression(30, 3u);
  auto stage = make_segment(b);
  struct Step {
    const Image* image;
    const TextonDictionary* dictionary;
    SegmentMode mode;
  };
  const Step steps[] = {{&a, &d, SegmentMode::exact},
                        {&a, &d, SegmentMode::sampled},
                        {&a, &df, SegmentMode::exact},
                        {&c, &d, SegmentMode::exact}};
  for (const Step& s : steps) {
    SegmentParams params;
    params.mode = s.mode;
    params.window = 30;
    params.stride = 3;
    stage->configure(s.image->shape(), *s.dictionary, reg, params);
    auto reference = make_segment(Backend::scalar);
    reference->configure(s.image->shape(), *s.dictionary, reg, params);
    EXPECT_EQ(run(*stage, s.image->view()), run(*reference, s.image->view()));
    EXPECT_TRUE(std::equal(stage->labels().begin(), stage->labels().end(),
                           reference->labels().begin(), reference->labels().end()));
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, SegmentEquivalence,
                         ::testing::Values(Backend::sse41, Backend::avx2, Backend::avx512,
                                           Backend::neon, Backend::opencl),
                         test::BackendName());

}  // namespace
}  // namespace landsight
