// The segment stage (scalar) against a brute force written here (regressions in q and in sqrt(q)): every window's histogram built
// from an independent double-precision nearest-texton search, then intercept + weights . q.
// Exact mode within 1e-5 relative; sampled mode exactly, over the same host-drawn positions.
#include <gtest/gtest.h>

#include <algorithm>
#include <utility>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/segment.h"
#include "landsight/texton.h"
#include "segment_cases.h"
#include "test_support.h"

namespace landsight {
namespace {

using test::dictionary_from;
using test::multi_channel_image;
using test::random_regression;
using test::StressCase;

// gtest only (no gmock in this build): substring check that prints the whole message.
::testing::AssertionResult has_substr(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' lacks '" << part << "'";
}

// Independent nearest texton: double distances, strict < (lowest index on ties).
int brute_nearest(const TextonDictionary& d, const ImageView& image, int x, int y) {
  const int ch = d.channels();
  const std::size_t len = d.texton_length();
  int best = 0;
  double best_dist = std::numeric_limits<double>::infinity();
  for (int k = 0; k < d.textons; ++k) {
    double dist = 0.0;
    std::size_t i = 0;
    for (int r = 0; r < d.patch_size; ++r) {
      for (int c = 0; c < d.patch_size * ch; ++c, ++i) {
        const double diff = double(image.row(y + r)[x * ch + c]) -
                            double(d.values[static_cast<std::size_t>(k) * len + i]);
        dist += diff * diff;
      }
    }
    if (dist < best_dist) {
      best_dist = dist;
      best = k;
    }
  }
  return best;
}

SegmentGrid expected_grid(Shape shape, const SegmentParams& params) {
  return {(shape.height - params.window) / params.stride + 1,
          (shape.width - params.window) / params.stride + 1};
}

// Exact mode by brute force: every patch position of every window, histogram, regression.
std::vector<double> brute_exact(const TextonDictionary& d, const LinearRegression& reg,
                                const ImageView& image, const SegmentParams& params) {
  const int p = d.patch_size;
  const int lc = image.width - p + 1, lr = image.height - p + 1;
  std::vector<int> labels(static_cast<std::size_t>(lc) * lr);
  for (int y = 0; y < lr; ++y)
    for (int x = 0; x < lc; ++x) labels[static_cast<std::size_t>(y) * lc + x] = brute_nearest(d, image, x, y);
  const SegmentGrid g = expected_grid(image.shape(), params);
  std::vector<double> out;
  std::vector<long> counts(static_cast<std::size_t>(d.textons));
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      std::fill(counts.begin(), counts.end(), 0);
      long n = 0;
      for (int y = i * params.stride; y + p <= i * params.stride + params.window; ++y)
        for (int x = j * params.stride; x + p <= j * params.stride + params.window; ++x, ++n)
          ++counts[static_cast<std::size_t>(labels[static_cast<std::size_t>(y) * lc + x])];
      double v = reg.intercept;
      for (int k = 0; k < d.textons; ++k) {
        const double q = double(counts[static_cast<std::size_t>(k)]) / double(n);
        v += reg.weights[static_cast<std::size_t>(k)] * (reg.features == RegressionFeatures::sqrt ? std::sqrt(q) : q);
      }
      // A log target: eps-hat = exp(min(v, learnt_max)) - c, written out here.
      if (reg.target == RegressionTarget::log) v = std::exp(std::min(v, reg.learnt_max)) - reg.target_offset;
      out.push_back(v);
    }
  }
  return out;
}

// Sampled mode by brute force over the host-drawn positions (seed + window index).
std::vector<float> brute_sampled(const TextonDictionary& d, const LinearRegression& reg,
                                 const ImageView& image, const SegmentParams& params) {
  const SegmentGrid g = expected_grid(image.shape(), params);
  std::vector<PatchPosition> pos(static_cast<std::size_t>(params.patches));
  std::vector<float> hist(static_cast<std::size_t>(d.textons));
  std::vector<float> out;
  for (int w = 0; w < g.rows * g.cols; ++w) {
    draw_patch_positions((w % g.cols) * params.stride, (w / g.cols) * params.stride, params.window,
                         params.window, d.patch_size, params.seed + static_cast<std::uint64_t>(w), pos);
    std::vector<int> counts(static_cast<std::size_t>(d.textons), 0);
    for (const PatchPosition& q : pos) ++counts[static_cast<std::size_t>(brute_nearest(d, image, q.x, q.y))];
    for (int k = 0; k < d.textons; ++k)
      hist[static_cast<std::size_t>(k)] = static_cast<float>(counts[static_cast<std::size_t>(k)]) / static_cast<float>(params.patches);
    out.push_back(static_cast<float>(reg.predict(hist)));
  }
  return out;
}

std::vector<float> run_stage(SegmentStage& stage, const ImageView& image) {
  const SegmentGrid g = stage.grid();
  std::vector<float> map(static_cast<std::size_t>(g.rows) * g.cols, -1.0f);
  stage.run(image, map);
  return map;
}

struct Case {
  PixelFormat format;
  int width, height, patch, textons, window, stride;
};

class SegmentExact : public ::testing::TestWithParam<Case> {};

TEST_P(SegmentExact, MatchesBruteForceOnSubImageViews) {
  const Case c = GetParam();
  const int ch = pixel_format_channels(c.format);
  const Image base = multi_channel_image(c.width, c.height, ch, 17u + static_cast<std::uint32_t>(c.width));
  const test::PaddedImage padded = test::embed_in_larger(base.view(), 7, 99u);
  const TextonDictionary d = dictionary_from(base.view(), c.format, c.textons, c.patch, 5u);
  // The regression in q and in sqrt(q), learnt on eps*; and in q on log(eps* + c), capped at a
  // learnt maximum inside the windows' range (values 1 to 5), so that both sides of the cap occur.
  const std::pair<RegressionFeatures, RegressionTarget> variants[] = {
      {RegressionFeatures::histogram, RegressionTarget::linear},
      {RegressionFeatures::sqrt, RegressionTarget::linear},
      {RegressionFeatures::histogram, RegressionTarget::log}};
  for (const auto& [features, target] : variants) {
  SCOPED_TRACE(std::string(regression_features_name(features)) + ", target " +
               std::string(regression_target_name(target)));
  LinearRegression reg = random_regression(c.textons, 11u);
  reg.features = features;
  if (target == RegressionTarget::log) {
    reg.target = target;
    reg.target_offset = 0.01;
    reg.learnt_max = 3.0;
  }
  SegmentParams params;
  params.window = c.window;
  params.stride = c.stride;
  params.mode = SegmentMode::exact;

  auto stage = make_segment(Backend::scalar);
  EXPECT_EQ(stage->name(), "segment/scalar");
  stage->configure(base.shape(), d, reg, params);
  const SegmentGrid g = stage->grid();
  const SegmentGrid eg = expected_grid(base.shape(), params);
  ASSERT_EQ(g.rows, eg.rows);
  ASSERT_EQ(g.cols, eg.cols);

  const std::vector<float> map = run_stage(*stage, padded.view);
  const std::vector<double> truth = brute_exact(d, reg, base.view(), params);
  ASSERT_EQ(map.size(), truth.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const double rel = std::fabs(double(map[i]) - truth[i]) / std::fabs(truth[i]);
    worst = std::max(worst, rel);
    ASSERT_LE(rel, 1e-5) << "window " << i << ": " << map[i] << " vs " << truth[i];
  }
  std::printf("[segment exact %dx%d ch%d stride %d, features %s, target %s] %zu windows, worst relative deviation %.3g\n",
              c.width, c.height, ch, c.stride, std::string(regression_features_name(features)).c_str(),
              std::string(regression_target_name(target)).c_str(), map.size(), worst);

  // Label grid: the texton stage's labels at every position.
  const std::vector<PatchPosition> all = all_patch_positions(base.shape(), c.patch);
  auto texton = make_texton(Backend::scalar);
  texton->configure(base.shape(), d, static_cast<int>(all.size()));
  std::vector<std::uint16_t> labels(all.size());
  std::vector<float> hist(static_cast<std::size_t>(c.textons));
  texton->run(padded.view, all, labels, hist);
  const auto grid = stage->labels();
  ASSERT_EQ(grid.size(), labels.size());
  EXPECT_TRUE(std::equal(grid.begin(), grid.end(), labels.begin()));
  // The labels really spread (the test would be weak with one dominant texton).
  const long distinct = std::count_if(hist.begin(), hist.end(), [](float q) { return q > 0.0f; });
  EXPECT_GE(distinct, c.textons / 2);

  // Run twice: identical.
  const std::vector<float> again = run_stage(*stage, padded.view);
  EXPECT_EQ(map, again);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Segment, SegmentExact,
    ::testing::Values(Case{PixelFormat::bgr, 97, 71, 6, 30, 21, 1},
                      Case{PixelFormat::bgr, 97, 71, 6, 30, 21, 4},
                      Case{PixelFormat::grey, 83, 67, 5, 12, 16, 1},
                      Case{PixelFormat::grey, 83, 67, 5, 12, 17, 4},
                      Case{PixelFormat::yuv, 61, 59, 3, 7, 59, 4}),  // window = image height: one window
    [](const ::testing::TestParamInfo<Case>& info) {
      const Case& c = info.param;
      return std::string(pixel_format_name(c.format)) + "_" + std::to_string(c.width) + "x" +
             std::to_string(c.height) + "_stride" + std::to_string(c.stride);
    });

TEST(SegmentSampled, MatchesBruteForceOverHostDrawnPositions) {
  for (PixelFormat format : {PixelFormat::bgr, PixelFormat::grey}) {
    const int ch = pixel_format_channels(format);
    const Image base = multi_channel_image(89, 73, ch, 23u);
    const test::PaddedImage padded = test::embed_in_larger(base.view(), 5, 7u);
    const TextonDictionary d = dictionary_from(base.view(), format, 30, 6, 3u);
    const LinearRegression reg = random_regression(30, 13u);
    SegmentParams params;
    params.window = 25;
    params.stride = 3;
    params.patches = 50;
    params.seed = 12345;
    params.mode = SegmentMode::sampled;
    auto stage = make_segment(Backend::scalar);
    stage->configure(base.shape(), d, reg, params);
    const std::vector<float> map = run_stage(*stage, padded.view);
    EXPECT_EQ(map, brute_sampled(d, reg, base.view(), params)) << pixel_format_name(format);
    EXPECT_EQ(map, run_stage(*stage, padded.view));
    EXPECT_TRUE(stage->labels().empty());
  }
}

// A gently varying dark background with a bright, noisy rectangle (the "obstacle"): textons from
// each region, weight 1 for the obstacle's and 0 for the background's.
TEST(SegmentModes, SampledAndExactDifferButCorrelate) {
  const int w = 160, h = 120;
  Image img(w, h, 3);
  Rng rng(77);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool obstacle = x >= 60 && x < 130 && y >= 30 && y < 90;
      for (int c = 0; c < 3; ++c) {
        const int smooth = 60 + (x + 2 * y) / 16 + 10 * c + static_cast<int>(rng.below(6));
        const int rough = 150 + static_cast<int>(rng.below(100));
        img.at(x, y, c) = static_cast<std::uint8_t>(obstacle ? rough : smooth);
      }
    }
  }
  TextonDictionary d;
  d.format = PixelFormat::bgr;
  d.textons = 20;
  d.patch_size = 6;
  LinearRegression reg;
  for (int k = 0; k < d.textons; ++k) {
    const bool obstacle = k % 2 == 1;
    const int x = obstacle ? 62 + 3 * k : 5 + 7 * k;
    const int y = obstacle ? 35 + k : 95 + k / 2;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 18; ++c) d.values.push_back(img.row(y + r)[x * 3 + c]);
    reg.weights.push_back(obstacle ? 1.0 : 0.0);
  }
  reg.intercept = 0.0;
  SegmentParams params;
  params.window = 30;
  params.stride = 4;
  params.patches = 50;
  params.mode = SegmentMode::exact;
  auto exact = make_segment(Backend::scalar);
  exact->configure(img.shape(), d, reg, params);
  params.mode = SegmentMode::sampled;
  auto sampled = make_segment(Backend::scalar);
  sampled->configure(img.shape(), d, reg, params);
  const std::vector<float> a = run_stage(*exact, img.view());
  const std::vector<float> b = run_stage(*sampled, img.view());
  ASSERT_EQ(a.size(), b.size());
  double ma = 0, mb = 0, max_diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
    max_diff = std::max(max_diff, std::fabs(double(a[i]) - b[i]));
  }
  ma /= double(a.size());
  mb /= double(b.size());
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  const double corr = sab / std::sqrt(saa * sbb);
  std::printf("[segment sampled vs exact] %zu windows: correlation %.4f, max |difference| %.4f\n",
              a.size(), corr, max_diff);
  EXPECT_GT(max_diff, 0.0);
  EXPECT_GT(corr, 0.9);
  // The map sees the obstacle: inside windows high, background windows low.
  const SegmentGrid g = exact->grid();
  const float inside = a[static_cast<std::size_t>(8 * g.cols + 19)];  // window at (76, 32)
  const float outside = a[0];
  EXPECT_GT(inside, 0.8f);
  EXPECT_LT(outside, 0.2f);
}

TEST(SegmentModes, NamesParseAndValidate) {
  EXPECT_EQ(segment_mode_name(SegmentMode::sampled), "sampled");
  EXPECT_EQ(segment_mode_name(SegmentMode::exact), "exact");
  EXPECT_EQ(parse_segment_mode("exact"), SegmentMode::exact);
  EXPECT_EQ(parse_segment_mode("sampled"), SegmentMode::sampled);
  try {
    parse_segment_mode("box");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(has_substr(e.what(), "'box'"));
    EXPECT_TRUE(has_substr(e.what(), "sampled, exact"));
  }
  SegmentParams ok;
  EXPECT_NO_THROW(ok.validate());
  auto message = [](SegmentParams p) {
    try {
      p.validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SegmentParams p = ok;
  p.stride = 0;
  EXPECT_TRUE(has_substr(message(p), "segment.stride = 0"));
  p = ok;
  p.window = -3;
  EXPECT_TRUE(has_substr(message(p), "segment.window = -3"));
  p = ok;
  p.patches = 0;
  EXPECT_TRUE(has_substr(message(p), "segment.patches = 0"));
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(SegmentErrors, ConfigureAndRunNameTheValue) {
  const Image img = multi_channel_image(64, 48, 3, 5u);
  const TextonDictionary d = dictionary_from(img.view(), PixelFormat::bgr, 10, 6, 1u);
  const LinearRegression reg = random_regression(10, 2u);
  auto stage = make_segment(Backend::scalar);
  SegmentParams params;
  params.window = 50;
  EXPECT_TRUE(has_substr(error_of([&] { stage->configure(img.shape(), d, reg, params); }), "segment.window = 50 does not fit in the 64x48 image"));
  params.window = 5;
  EXPECT_TRUE(has_substr(error_of([&] { stage->configure(img.shape(), d, reg, params); }), "segment.window = 5 is smaller than the 6x6"));
  params.window = 20;
  LinearRegression short_reg = reg;
  short_reg.weights.pop_back();
  EXPECT_TRUE(has_substr(error_of([&] { stage->configure(img.shape(), d, short_reg, params); }), "9 weights, the dictionary 10 textons"));
  LinearRegression nan_reg = reg;
  nan_reg.weights[3] = std::nan("");
  EXPECT_TRUE(has_substr(error_of([&] { stage->configure(img.shape(), d, nan_reg, params); }), "weight 3 is not finite"));
  // run() before configure() (the failed configures leave it unconfigured).
  std::vector<float> map(1);
  EXPECT_TRUE(has_substr(error_of([&] { stage->run(img.view(), map); }), "before configure"));

  for (SegmentMode mode : {SegmentMode::exact, SegmentMode::sampled}) {
    params.mode = mode;
    stage->configure(img.shape(), d, reg, params);
    std::vector<float> good(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
    const Image wrong_size = multi_channel_image(63, 48, 3, 5u);
    EXPECT_TRUE(has_substr(error_of([&] { stage->run(wrong_size.view(), good); }), "image 63x48 with 3 channels"));
    const Image grey = test::textured_image(64, 48, 5u);
    EXPECT_TRUE(has_substr(error_of([&] { stage->run(grey.view(), good); }), "64x48 with 1 channels"));
    std::vector<float> bad(good.size() + 1);
    EXPECT_TRUE(has_substr(error_of([&] { stage->run(img.view(), bad); }), "map.size() = " + std::to_string(bad.size())));
    EXPECT_NO_THROW(stage->run(img.view(), good));
  }
}

// Every backend with a segment port (stage_ports) exists where it is compiled in and available
// here (the CPU has it, an OpenCL device is there); every other one is a clear error, never a
// silent fallback.
TEST(SegmentErrors, MissingOrUnavailableBackendsFailClearly) {
  for (Backend b : test::non_scalar_backends()) {
    if (stage_has_port("segment", b) && backend_status(b).available) {
      EXPECT_EQ(make_segment(b)->name(), "segment/" + std::string(backend_name(b)));
    } else {
      const std::string message = error_of([&] { make_segment(b); });
      EXPECT_TRUE(has_substr(message, std::string(backend_name(b)))) << message;
      EXPECT_NE(message, "no error");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Exact mode's label grid under stress: an independent brute force in exact integer arithmetic
// (the texton contract: textons in fixed point with 0 or 16 fractional bits, int64 sums, ties to
// the lowest index) against the stage's label grid, on inputs built to defeat pruning: duplicated
// textons, flat images, many textons at the same distance, imported floating-point dictionaries,
// every patch size from 1 to 10 and more textons than one SIMD lane group.

std::vector<std::uint16_t> brute_labels(const TextonDictionary& d, const ImageView& image) {
  bool integer = true;
  for (float v : d.values) integer = integer && v == std::nearbyint(v);
  const int f = integer ? 0 : 16;
  std::vector<std::int64_t> t(d.values.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = std::llround(double(d.values[i]) * std::ldexp(1.0, f));
  const int p = d.patch_size, ch = d.channels();
  const int lc = image.width - p + 1, lr = image.height - p + 1;
  const std::size_t len = d.texton_length();
  std::vector<std::uint16_t> out(static_cast<std::size_t>(lc) * lr);
  for (int y = 0; y < lr; ++y) {
    for (int x = 0; x < lc; ++x) {
      std::int64_t best_d = std::numeric_limits<std::int64_t>::max();
      int best = 0;
      for (int k = 0; k < d.textons; ++k) {
        std::int64_t dist = 0;
        std::size_t i = 0;
        for (int r = 0; r < p; ++r)
          for (int c = 0; c < p * ch; ++c, ++i) {
            const std::int64_t diff = (std::int64_t{image.row(y + r)[x * ch + c]} << f) - t[k * len + i];
            dist += diff * diff;
          }
        if (dist < best_d) {
          best_d = dist;
          best = k;
        }
      }
      out[static_cast<std::size_t>(y) * lc + x] = static_cast<std::uint16_t>(best);
    }
  }
  return out;
}

TEST(SegmentExactStress, LabelGridEqualsIntegerBruteForce) {
  for (const StressCase& c : test::stress_cases()) {
    SCOPED_TRACE(c.name);
    const ImageView view = c.image.view();
    const test::PaddedImage padded = test::embed_in_larger(view, 3, 31u);
    const LinearRegression reg = random_regression(c.dictionary.textons, 5u);
    SegmentParams params;
    params.mode = SegmentMode::exact;
    params.window = std::min(view.width, view.height) - 3;
    params.stride = 3;
    auto stage = make_segment(Backend::scalar);
    stage->configure(view.shape(), c.dictionary, reg, params);
    const std::vector<float> map = run_stage(*stage, padded.view);
    const std::vector<std::uint16_t> truth = brute_labels(c.dictionary, view);
    const auto grid = stage->labels();
    ASSERT_EQ(grid.size(), truth.size());
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) wrong += grid[i] != truth[i];
    EXPECT_EQ(wrong, 0u) << "of " << truth.size() << " positions";
    // And the map is the box sums of that grid.
    const std::vector<double> expect = brute_exact(c.dictionary, reg, view, params);
    if (c.dictionary.values.end() == std::find_if(c.dictionary.values.begin(), c.dictionary.values.end(),
                                                  [](float v) { return v != std::nearbyint(v); })) {
      // brute_exact's double nearest texton equals the integer one for integer dictionaries.
      ASSERT_EQ(map.size(), expect.size());
      for (std::size_t i = 0; i < map.size(); ++i)
        EXPECT_LE(std::fabs(double(map[i]) - expect[i]), 1e-5 * std::fabs(expect[i])) << "window " << i;
    }
    EXPECT_EQ(map, run_stage(*stage, padded.view));
  }
}

}  // namespace
}  // namespace landsight
