// The texton stage (scalar) against an independent brute-force nearest-texton search in double
// precision, patch positions, pixel formats and dictionary checks; and every other texton port
// (stage_ports("texton"): the CPU ports and opencl) against scalar, bit for bit (TextonEquivalence).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/texton.h"
#include "scalar/texton_kernel.h"
#include "test_support.h"

namespace landsight {
namespace {

// An image of `channels` channels, each a differently seeded textured grey image, optionally
// squeezed around 128 (to look like chroma).
Image multi_channel_image(int width, int height, int channels, std::uint32_t seed) {
  Image out(width, height, channels);
  for (int c = 0; c < channels; ++c) {
    const Image plane = test::textured_image(width, height, seed + 97u * static_cast<std::uint32_t>(c));
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) out.at(x, y, c) = plane.at(x, y);
  }
  return out;
}

TextonDictionary random_dictionary(PixelFormat format, int textons, int patch_size,
                                   std::uint64_t seed, bool integer) {
  TextonDictionary d;
  d.format = format;
  d.textons = textons;
  d.patch_size = patch_size;
  d.values.resize(d.texton_length() * static_cast<std::size_t>(textons));
  Rng rng(seed);
  for (float& v : d.values) {
    v = integer ? static_cast<float>(rng.below(256)) : static_cast<float>(rng.uniform() * 255.0);
  }
  return d;
}

struct BruteForce {
  int label = 0;
  double best = 0.0;
  double second = 0.0;  // distance of the runner-up (infinity for one texton)
};

// Independent reference: double-precision squared distances, strict < (lowest index on ties).
BruteForce brute_force(const TextonDictionary& d, const ImageView& image, PatchPosition p) {
  const int ch = d.channels();
  BruteForce r;
  r.best = std::numeric_limits<double>::infinity();
  r.second = std::numeric_limits<double>::infinity();
  for (int k = 0; k < d.textons; ++k) {
    double dist = 0.0;
    std::size_t i = static_cast<std::size_t>(k) * d.texton_length();
    for (int y = 0; y < d.patch_size; ++y)
      for (int x = 0; x < d.patch_size; ++x)
        for (int c = 0; c < ch; ++c, ++i) {
          const double e = double(image.at(p.x + x, p.y + y, c)) - double(d.values[i]);
          dist += e * e;
        }
    if (dist < r.best) {
      r.second = r.best;
      r.best = dist;
      r.label = k;
    } else if (dist < r.second) {
      r.second = dist;
    }
  }
  return r;
}

struct RunResult {
  std::vector<std::uint16_t> labels;
  std::vector<float> histogram;
};

RunResult run_stage(TextonStage& stage, const ImageView& image,
                    const std::vector<PatchPosition>& positions, int textons) {
  RunResult r;
  r.labels.assign(positions.size(), 0xFFFF);
  r.histogram.assign(static_cast<std::size_t>(textons), -1.0f);
  stage.run(image, positions, r.labels, r.histogram);
  return r;
}

void expect_histogram_consistent(const RunResult& r, int textons) {
  std::vector<int> counts(static_cast<std::size_t>(textons), 0);
  for (auto l : r.labels) ++counts[l];
  double sum = 0.0;
  for (int k = 0; k < textons; ++k) {
    EXPECT_EQ(r.histogram[static_cast<std::size_t>(k)],
              static_cast<float>(counts[static_cast<std::size_t>(k)]) /
                  static_cast<float>(r.labels.size()));
    sum += r.histogram[static_cast<std::size_t>(k)];
  }
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(TextonStage, NameAndRegistry) {
  auto stage = make_texton(Backend::scalar);
  EXPECT_EQ(stage->name(), "texton/scalar");
  for (Backend b : test::non_scalar_backends()) {
    if (stage_has_port("texton", b) && backend_status(b).available) {
      EXPECT_EQ(make_texton(b)->name(), "texton/" + std::string(backend_name(b)));
    } else {
      EXPECT_THROW(make_texton(b), Error) << backend_name(b);
    }
  }
}

class TextonFormats : public ::testing::TestWithParam<PixelFormat> {};

TEST_P(TextonFormats, IntegerDictionaryMatchesBruteForceExactly) {
  const PixelFormat format = GetParam();
  const int ch = pixel_format_channels(format);
  const TextonDictionary d = random_dictionary(format, 30, 6, 11, true);
  const Image image = multi_channel_image(96, 72, ch, 5);
  std::vector<PatchPosition> positions(500);
  draw_patch_positions(0, 0, image.width(), image.height(), 6, 42, positions);
  auto stage = make_texton(Backend::scalar);
  stage->configure(image.shape(), d, 500);
  const RunResult r = run_stage(*stage, image.view(), positions, 30);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    ASSERT_EQ(r.labels[i], brute_force(d, image.view(), positions[i]).label) << "patch " << i;
  }
  expect_histogram_consistent(r, 30);
}

TEST_P(TextonFormats, SubImageViewWithOddStrideAndRunTwice) {
  const PixelFormat format = GetParam();
  const int ch = pixel_format_channels(format);
  const TextonDictionary d = random_dictionary(format, 17, 5, 3, format != PixelFormat::yuv);
  const Image image = multi_channel_image(63, 41, ch, 8);
  const test::PaddedImage padded = test::embed_in_larger(image.view(), 7, 99);
  ASSERT_NE(padded.view.stride, static_cast<std::ptrdiff_t>(image.width()) * ch);
  const std::vector<PatchPosition> positions = all_patch_positions(image.shape(), 5);
  auto stage = make_texton(Backend::scalar);
  stage->configure(image.shape(), d, static_cast<int>(positions.size()));
  const RunResult a = run_stage(*stage, padded.view, positions, 17);
  const RunResult b = run_stage(*stage, padded.view, positions, 17);
  const RunResult packed = run_stage(*stage, image.view(), positions, 17);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.histogram, b.histogram);
  EXPECT_EQ(a.labels, packed.labels);
  int mismatches = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const BruteForce bf = brute_force(d, image.view(), positions[i]);
    // Float dictionary (yuv case): skip near-ties below the 2^-16 fixed-point resolution.
    if (bf.second - bf.best < 1e-2) continue;
    if (a.labels[i] != bf.label) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
  expect_histogram_consistent(a, 17);
}

INSTANTIATE_TEST_SUITE_P(Texton, TextonFormats,
                         ::testing::Values(PixelFormat::grey, PixelFormat::bgr, PixelFormat::yuv,
                                           PixelFormat::uyvy),
                         [](const auto& info) { return std::string(pixel_format_name(info.param)); });

TEST(TextonStage, TiesGoToTheLowestIndex) {
  // A uniform grey patch of 100; textons 1 and 3 are both 10 away per value (90 and 110), 0 and
  // 2 are farther, 4 duplicates 1. Integer (narrow) and half-integer (fixed-point) dictionaries.
  for (float offset : {0.0f, 0.5f}) {
    TextonDictionary d;
    d.format = PixelFormat::grey;
    d.textons = 5;
    d.patch_size = 3;
    const float level[5] = {50.0f, 90.0f - offset, 200.0f, 110.0f + offset, 90.0f - offset};
    for (float v : level) d.values.insert(d.values.end(), 9, v);
    Image image(8, 8, 1, 100);
    auto stage = make_texton(Backend::scalar);
    stage->configure(image.shape(), d, 4);
    const std::vector<PatchPosition> positions = {{0, 0}, {5, 5}, {2, 3}};
    const RunResult r = run_stage(*stage, image.view(), positions, 5);
    for (auto l : r.labels) EXPECT_EQ(l, 1) << "offset " << offset;
    EXPECT_EQ(r.histogram[1], 1.0f);
  }
}

TEST(TextonStage, LargeIntegerValuesUseTheWideKernelExactly) {
  // Values far outside 0..255 (integers) do not fit the int16 kernel; the int64 one must agree.
  TextonDictionary d = random_dictionary(PixelFormat::bgr, 12, 4, 21, true);
  for (std::size_t i = 0; i < d.values.size(); i += 7) d.values[i] = (i % 2 ? 40000.0f : -39000.0f);
  const Image image = multi_channel_image(40, 30, 3, 2);
  const auto positions = all_patch_positions(image.shape(), 4);
  auto stage = make_texton(Backend::scalar);
  stage->configure(image.shape(), d, static_cast<int>(positions.size()));
  const RunResult r = run_stage(*stage, image.view(), positions, 12);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    ASSERT_EQ(r.labels[i], brute_force(d, image.view(), positions[i]).label) << "patch " << i;
  }
}

// The dictionary flown on the AR.Drone 2 (float values, UYVY byte pairs): plain text, one float
// per line, 30 x 6 x 6 x 2.
TEST(TextonStage, PaparazziFloatDictionaryMatchesBruteForce) {
  const std::string dir = test::shared_data("paparazzi-ssl");
  if (dir.empty()) GTEST_SKIP() << "shared data folder paparazzi-ssl absent";
  std::ifstream in(dir + "/Dictionary_00000.dat");
  ASSERT_TRUE(in.good());
  TextonDictionary d;
  d.format = PixelFormat::uyvy;
  d.textons = 30;
  d.patch_size = 6;
  for (double v; in >> v;) d.values.push_back(static_cast<float>(v));
  ASSERT_EQ(d.values.size(), 2160u);
  ASSERT_NO_THROW(d.validate());

  // A UYVY-like image: luma textured over the full range, chroma textured around 128.
  const int w = 160, h = 120;
  const Image luma = test::textured_image(w, h, 31);
  const Image chroma = test::textured_image(w, h, 77);
  Image image(w, h, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      image.at(x, y, 0) = static_cast<std::uint8_t>(128 + (chroma.at(x, y) - 128) / 4);
      image.at(x, y, 1) = luma.at(x, y);
    }
  const auto positions = all_patch_positions(image.shape(), 6);
  auto stage = make_texton(Backend::scalar);
  stage->configure(image.shape(), d, static_cast<int>(positions.size()));
  const RunResult r = run_stage(*stage, image.view(), positions, 30);
  // Fixed-point resolution: each texton value is off by <= 2^-17, so a distance by at most
  // 2 * sum|diff| * 2^-17 + tiny, for each of the two textons; below that gap they may swap.
  const double resolution = 2.0 * (2.0 * 72 * 255.0 * std::ldexp(1.0, -17));  // both textons
  // Asserted: no label differs from double precision outside near-ties (a bug), and, on this
  // data, none differs at a near-tie either (the fixed-point rounding never decided a winner).
  int near_ties = 0, mismatches = 0, near_tie_mismatches = 0;
  double smallest_gap = std::numeric_limits<double>::infinity();
  std::vector<int> used(30, 0);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const BruteForce bf = brute_force(d, image.view(), positions[i]);
    ++used[static_cast<std::size_t>(r.labels[i])];
    smallest_gap = std::min(smallest_gap, bf.second - bf.best);
    if (bf.second - bf.best < resolution) {
      ++near_ties;
      near_tie_mismatches += r.labels[i] != bf.label;
      continue;
    }
    if (r.labels[i] != bf.label) ++mismatches;
  }
  int distinct = 0;
  for (int u : used) distinct += u > 0;
  std::printf("paparazzi dictionary: %zu patches, %d distinct labels, smallest best/second gap "
              "%.4f, %d near-ties (gap < %.4f), %d of them labelled differently, %d other "
              "mismatches\n", positions.size(), distinct, smallest_gap, near_ties, resolution,
              near_tie_mismatches, mismatches);
  EXPECT_EQ(near_tie_mismatches, 0);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GE(distinct, 5);
  expect_histogram_consistent(r, 30);
}

TEST(TextonStage, ConfigureErrors) {
  auto stage = make_texton(Backend::scalar);
  TextonDictionary d = random_dictionary(PixelFormat::bgr, 30, 6, 1, true);
  d.values.pop_back();
  EXPECT_THROW(stage->configure({64, 48}, d, 25), Error);  // size mismatch
  d = random_dictionary(PixelFormat::bgr, 30, 6, 1, true);
  EXPECT_THROW(stage->configure({5, 48}, d, 25), Error);   // patch wider than the image
  EXPECT_THROW(stage->configure({64, 5}, d, 25), Error);   // patch taller than the image
  EXPECT_THROW(stage->configure({64, 48}, d, 0), Error);   // no patches
  d.values[17] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(stage->configure({64, 48}, d, 25), Error);  // not finite
  d = random_dictionary(PixelFormat::bgr, 30, 6, 1, false);
  d.values[3] = 1e12f;                                     // would overflow int64 sums
  EXPECT_THROW(stage->configure({64, 48}, d, 25), Error);
  try {
    d = random_dictionary(PixelFormat::grey, 30, 6, 1, true);
    d.values.resize(10);
    stage->configure({64, 48}, d, 25);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 1080"), std::string::npos) << e.what();
  }
}

TEST(TextonStage, RunErrors) {
  auto stage = make_texton(Backend::scalar);
  const TextonDictionary d = random_dictionary(PixelFormat::bgr, 30, 6, 1, true);
  stage->configure({64, 48}, d, 4);
  const Image bgr = multi_channel_image(64, 48, 3, 1);
  const Image grey(64, 48, 1);
  const Image small = multi_channel_image(32, 48, 3, 1);
  std::vector<PatchPosition> positions = {{0, 0}, {58, 42}};
  std::vector<std::uint16_t> labels(2);
  std::vector<float> histogram(30);
  EXPECT_NO_THROW(stage->run(bgr.view(), positions, labels, histogram));
  EXPECT_THROW(stage->run(grey.view(), positions, labels, histogram), Error);   // channels
  EXPECT_THROW(stage->run(small.view(), positions, labels, histogram), Error);  // shape
  std::vector<PatchPosition> outside = {{59, 0}};
  std::vector<std::uint16_t> one(1);
  EXPECT_THROW(stage->run(bgr.view(), outside, one, histogram), Error);
  outside = {{0, -1}};
  EXPECT_THROW(stage->run(bgr.view(), outside, one, histogram), Error);
  EXPECT_THROW(stage->run(bgr.view(), positions, one, histogram), Error);  // labels size
  std::vector<float> short_histogram(29);
  EXPECT_THROW(stage->run(bgr.view(), positions, labels, short_histogram), Error);
  std::vector<PatchPosition> many(5);
  std::vector<std::uint16_t> many_labels(5);
  EXPECT_THROW(stage->run(bgr.view(), many, many_labels, histogram), Error);  // > max_patches
  // No patches: an all-zero histogram.
  EXPECT_NO_THROW(stage->run(bgr.view(), {}, {}, histogram));
  for (float h : histogram) EXPECT_EQ(h, 0.0f);
  auto fresh = make_texton(Backend::scalar);
  EXPECT_THROW(fresh->run(bgr.view(), positions, labels, histogram), Error);  // not configured
}

// ------------------------------------------------------------------------------------------------
// Other backends against texton/scalar: labels and histograms bit-exact (the contract), on every
// pixel format, integer (int sums), imported floating-point (16-bit fixed point, long sums) and
// large-integer (long sums, 0 fraction bits) dictionaries, sub-image views with odd strides,
// odd image shapes, ties, and runs repeated on one object with changing patch counts.

class TextonEquivalence : public ::testing::TestWithParam<Backend> {};

struct TextonTally {
  std::size_t patches = 0;
  std::size_t label_mismatches = 0;
  std::size_t histogram_mismatches = 0;
};

void compare_texton(Backend backend, const ImageView& image, const TextonDictionary& d,
                    const std::vector<PatchPosition>& positions, int max_patches,
                    const std::string& what, TextonTally& tally) {
  SCOPED_TRACE(what);
  auto reference = make_texton(Backend::scalar);
  reference->configure(image.shape(), d, max_patches);
  const RunResult expect = run_stage(*reference, image, positions, d.textons);
  auto stage = make_texton(backend);
  stage->configure(image.shape(), d, max_patches);
  for (int pass = 0; pass < 2; ++pass) {  // leaked state would show in the second run
    const RunResult got = run_stage(*stage, image, positions, d.textons);
    std::size_t bad = 0, bad_hist = 0;
    for (std::size_t i = 0; i < positions.size(); ++i) bad += got.labels[i] != expect.labels[i];
    for (std::size_t k = 0; k < got.histogram.size(); ++k) bad_hist += got.histogram[k] != expect.histogram[k];
    tally.patches += positions.size();
    tally.label_mismatches += bad;
    tally.histogram_mismatches += bad_hist;
    EXPECT_EQ(got.labels, expect.labels) << "pass " << pass;
    EXPECT_EQ(got.histogram, expect.histogram) << "pass " << pass;
  }
}

void report_texton(Backend b, const char* what, const TextonTally& t) {
  std::printf("[texton/%s %s] %zu patches, %zu label mismatches, %zu histogram bins differing\n",
              std::string(backend_name(b)).c_str(), what, t.patches, t.label_mismatches,
              t.histogram_mismatches);
}

TEST_P(TextonEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_texton(b)->name(), "texton/" + std::string(backend_name(b)));
}

TEST_P(TextonEquivalence, EveryFormatAndDictionaryKindOnOddViews) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  TextonTally tally;
  std::uint32_t seed = 500;
  const int shapes[][2] = {{7, 6}, {33, 17}, {63, 41}, {161, 45}};
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::yuv, PixelFormat::uyvy}) {
    const int ch = pixel_format_channels(f);
    for (const auto& wh : shapes) {
      for (int patch : {1, 3, 6}) {
        if (wh[0] < patch || wh[1] < patch) continue;
        const Image image = multi_channel_image(wh[0], wh[1], ch, seed++);
        const test::PaddedImage padded = test::embed_in_larger(image.view(), 5, seed++);
        for (int kind = 0; kind < 3; ++kind) {  // integer, float (q16), large integers
          TextonDictionary d = random_dictionary(f, 23, patch, seed++, kind != 1);
          if (kind == 2)
            for (std::size_t i = 0; i < d.values.size(); i += 5) d.values[i] = (i % 2 ? 30000.0f : -29000.0f);
          const std::vector<PatchPosition> all = all_patch_positions(image.shape(), patch);
          std::vector<PatchPosition> drawn(97);
          draw_patch_positions(0, 0, wh[0], wh[1], patch, seed++, drawn);
          const std::string what = std::string(pixel_format_name(f)) + " " + std::to_string(wh[0]) +
                                   "x" + std::to_string(wh[1]) + " patch " + std::to_string(patch) +
                                   " kind " + std::to_string(kind);
          compare_texton(b, padded.view, d, all, static_cast<int>(all.size()), what + " all", tally);
          compare_texton(b, padded.view, d, drawn, 200, what + " drawn", tally);
        }
      }
    }
  }
  report_texton(b, "formats", tally);
}

TEST_P(TextonEquivalence, TiesAndChangingPatchCounts) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // The tie case of TiesGoToTheLowestIndex (integer and fixed-point): texton 1 everywhere.
  for (float offset : {0.0f, 0.5f}) {
    TextonDictionary d;
    d.format = PixelFormat::grey;
    d.textons = 5;
    d.patch_size = 3;
    const float level[5] = {50.0f, 90.0f - offset, 200.0f, 110.0f + offset, 90.0f - offset};
    for (float v : level) d.values.insert(d.values.end(), 9, v);
    const Image image(8, 8, 1, 100);
    auto stage = make_texton(b);
    stage->configure(image.shape(), d, 4);
    const RunResult r = run_stage(*stage, image.view(), {{0, 0}, {5, 5}, {2, 3}}, 5);
    for (auto l : r.labels) EXPECT_EQ(l, 1) << "offset " << offset;
    EXPECT_EQ(r.histogram[1], 1.0f);
  }
  // One object, runs with 25, 0, 130, 1 and 25 patches again (then an all-zero histogram for 0).
  const TextonDictionary d = random_dictionary(PixelFormat::bgr, 30, 6, 4, true);
  const Image image = multi_channel_image(96, 72, 3, 6);
  auto reference = make_texton(Backend::scalar);
  auto stage = make_texton(b);
  reference->configure(image.shape(), d, 130);
  stage->configure(image.shape(), d, 130);
  std::uint64_t seed = 70;
  for (std::size_t n : {25u, 0u, 130u, 1u, 25u}) {
    std::vector<PatchPosition> positions(n);
    if (n > 0) draw_patch_positions(0, 0, 96, 72, 6, seed++, positions);
    const RunResult got = run_stage(*stage, image.view(), positions, 30);
    const RunResult expect = run_stage(*reference, image.view(), positions, 30);
    EXPECT_EQ(got.labels, expect.labels) << n << " patches";
    EXPECT_EQ(got.histogram, expect.histogram) << n << " patches";
    if (n == 0) {
      for (float h : got.histogram) EXPECT_EQ(h, 0.0f);
    }
  }
}

TEST_P(TextonEquivalence, PaparazziFloatDictionary) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const std::string dir = test::shared_data("paparazzi-ssl");
  if (dir.empty()) GTEST_SKIP() << "shared data folder paparazzi-ssl absent";
  std::ifstream in(dir + "/Dictionary_00000.dat");
  ASSERT_TRUE(in.good());
  TextonDictionary d;
  d.format = PixelFormat::uyvy;
  d.textons = 30;
  d.patch_size = 6;
  for (double v; in >> v;) d.values.push_back(static_cast<float>(v));
  ASSERT_EQ(d.values.size(), 2160u);
  const Image image = multi_channel_image(161, 121, 2, 31);
  const test::PaddedImage padded = test::embed_in_larger(image.view(), 3, 12);
  const auto positions = all_patch_positions(image.shape(), 6);
  TextonTally tally;
  compare_texton(b, padded.view, d, positions, static_cast<int>(positions.size()), "paparazzi", tally);
  report_texton(b, "paparazzi", tally);
}

TEST_P(TextonEquivalence, RunErrors) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  auto stage = make_texton(b);
  const TextonDictionary d = random_dictionary(PixelFormat::bgr, 30, 6, 1, true);
  const Image bgr = multi_channel_image(64, 48, 3, 1);
  std::vector<PatchPosition> positions = {{0, 0}, {58, 42}};
  std::vector<std::uint16_t> labels(2);
  std::vector<float> histogram(30);
  EXPECT_THROW(stage->run(bgr.view(), positions, labels, histogram), Error);  // not configured
  stage->configure({64, 48}, d, 4);
  EXPECT_NO_THROW(stage->run(bgr.view(), positions, labels, histogram));
  const Image grey(64, 48, 1);
  EXPECT_THROW(stage->run(grey.view(), positions, labels, histogram), Error);
  std::vector<PatchPosition> outside = {{59, 0}};
  std::vector<std::uint16_t> one(1);
  EXPECT_THROW(stage->run(bgr.view(), outside, one, histogram), Error);
  std::vector<PatchPosition> many(5);
  std::vector<std::uint16_t> many_labels(5);
  EXPECT_THROW(stage->run(bgr.view(), many, many_labels, histogram), Error);
  TextonDictionary huge = random_dictionary(PixelFormat::bgr, 30, 6, 1, false);
  huge.values[3] = 1e12f;  // int64 sums could overflow: refused like scalar
  EXPECT_THROW(stage->configure({64, 48}, huge, 25), Error);
}

INSTANTIATE_TEST_SUITE_P(Backends, TextonEquivalence, ::testing::ValuesIn(test::non_scalar_backends("texton")),
                         test::BackendName());

TEST(TextonPatches, DrawnPositionsAreUniformInsideTheRegionAndReproducible) {
  std::vector<PatchPosition> a(2000), b(2000);
  draw_patch_positions(10, 20, 50, 30, 6, 123, a);
  draw_patch_positions(10, 20, 50, 30, 6, 123, b);
  int min_x = 1 << 30, max_x = -1, min_y = 1 << 30, max_y = -1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].y, b[i].y);
    min_x = std::min(min_x, a[i].x);
    max_x = std::max(max_x, a[i].x);
    min_y = std::min(min_y, a[i].y);
    max_y = std::max(max_y, a[i].y);
  }
  EXPECT_EQ(min_x, 10);
  EXPECT_EQ(max_x, 10 + 50 - 6);
  EXPECT_EQ(min_y, 20);
  EXPECT_EQ(max_y, 20 + 30 - 6);
  // The contract: Rng(seed), x drawn before y.
  Rng rng(123);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(a[i].x, 10 + static_cast<int>(rng.below(45)));
    EXPECT_EQ(a[i].y, 20 + static_cast<int>(rng.below(25)));
  }
  std::vector<PatchPosition> c(10);
  EXPECT_THROW(draw_patch_positions(0, 0, 5, 30, 6, 1, c), Error);
  EXPECT_THROW(draw_patch_positions(0, 0, 30, 5, 6, 1, c), Error);
  EXPECT_NO_THROW(draw_patch_positions(0, 0, 6, 6, 6, 1, c));
  for (const auto& p : c) EXPECT_TRUE(p.x == 0 && p.y == 0);
}

TEST(TextonPatches, AllPositionsInRasterOrder) {
  const auto all = all_patch_positions({8, 7}, 3);
  ASSERT_EQ(all.size(), 6u * 5u);
  EXPECT_EQ(all[0].x, 0);
  EXPECT_EQ(all[1].x, 1);
  EXPECT_EQ(all[6].x, 0);
  EXPECT_EQ(all[6].y, 1);
  EXPECT_EQ(all.back().x, 5);
  EXPECT_EQ(all.back().y, 4);
  EXPECT_TRUE(all_patch_positions({2, 7}, 3).empty());
  EXPECT_THROW(all_patch_positions({8, 7}, 0), Error);
}

TEST(TextonPixelFormats, NamesChannelsAndParsing) {
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::yuv, PixelFormat::uyvy})
    EXPECT_EQ(parse_pixel_format(pixel_format_name(f)), f);
  EXPECT_EQ(pixel_format_channels(PixelFormat::grey), 1);
  EXPECT_EQ(pixel_format_channels(PixelFormat::bgr), 3);
  EXPECT_EQ(pixel_format_channels(PixelFormat::yuv), 3);
  EXPECT_EQ(pixel_format_channels(PixelFormat::uyvy), 2);
  try {
    parse_pixel_format("rgb");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("uyvy"), std::string::npos);
  }
  TextonDictionary d;
  d.format = PixelFormat::uyvy;
  d.textons = 2;
  d.patch_size = 2;
  EXPECT_EQ(d.texton_length(), 8u);
  d.values.assign(16, 1.0f);
  EXPECT_NO_THROW(d.validate());
  d.textons = 0;
  d.values.clear();
  EXPECT_THROW(d.validate(), Error);
}

// ---- Every texton port against texton/scalar: labels and histograms bit-identical. ----

struct EquivalenceTally {
  std::size_t patches = 0;
  std::size_t label_mismatches = 0;
  std::size_t histogram_mismatches = 0;
};

// Runs scalar and `backend` on the same inputs (the backend twice on one object) and compares.
void expect_same_as_scalar(Backend backend, const TextonDictionary& d, const ImageView& view,
                           const std::vector<PatchPosition>& positions, const std::string& what,
                           EquivalenceTally& tally) {
  SCOPED_TRACE(what);
  auto reference = make_texton(Backend::scalar);
  const int capacity = std::max<int>(1, static_cast<int>(positions.size()));
  reference->configure(view.shape(), d, capacity);
  const RunResult expect = run_stage(*reference, view, positions, d.textons);
  auto stage = make_texton(backend);
  stage->configure(view.shape(), d, capacity);
  for (int pass = 0; pass < 2; ++pass) {
    const RunResult got = run_stage(*stage, view, positions, d.textons);
    std::size_t bad = 0;
    for (std::size_t i = 0; i < positions.size(); ++i) bad += got.labels[i] != expect.labels[i];
    std::size_t bad_hist = 0;
    for (int k = 0; k < d.textons; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      bad_hist += got.histogram[uk] != expect.histogram[uk];
    }
    tally.patches += positions.size();
    tally.label_mismatches += bad;
    tally.histogram_mismatches += bad_hist;
    EXPECT_EQ(bad, 0u) << "pass " << pass << ": " << bad << " of " << positions.size()
                       << " labels differ";
    EXPECT_EQ(got.histogram, expect.histogram) << "pass " << pass;
  }
}

void report(Backend b, const char* what, const EquivalenceTally& t) {
  std::printf("[texton/%s %s] %zu patches, %zu label mismatches, %zu histogram mismatches\n",
              std::string(backend_name(b)).c_str(), what, t.patches, t.label_mismatches,
              t.histogram_mismatches);
}

std::vector<Backend> texton_ports() {
  std::vector<Backend> out;
  for (Backend b : stage_ports("texton"))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

class TextonPortEquivalence : public ::testing::TestWithParam<Backend> {};

TEST_P(TextonPortEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_texton(b)->name(), "texton/" + std::string(backend_name(b)));
}

TEST_P(TextonPortEquivalence, EveryFormatOddStridesAndManyDictionaryShapes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EquivalenceTally tally;
  std::uint64_t seed = 1;
  for (PixelFormat format : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::uyvy}) {
    const int ch = pixel_format_channels(format);
    // Texton counts below, at and beyond one 32-lane group; patch sizes with odd value counts.
    for (int textons : {1, 5, 30, 32, 33, 70}) {
      for (int patch : {1, 3, 5, 6, 8}) {
        ++seed;
        const TextonDictionary d = random_dictionary(format, textons, patch, seed, true);
        const Image image = multi_channel_image(37 + patch, 23 + patch, ch, static_cast<std::uint32_t>(seed));
        const test::PaddedImage padded = test::embed_in_larger(image.view(), 5, 13);
        ASSERT_NE(padded.view.stride, static_cast<std::ptrdiff_t>(image.width()) * ch);
        std::vector<PatchPosition> positions(301);
        draw_patch_positions(0, 0, image.width(), image.height(), patch, seed, positions);
        const std::string what = std::string(pixel_format_name(format)) + " textons " +
                                 std::to_string(textons) + " patch " + std::to_string(patch);
        expect_same_as_scalar(b, d, padded.view, positions, what, tally);
      }
    }
  }
  report(b, "formats", tally);
}

TEST_P(TextonPortEquivalence, AllPositionsOnAPaddedViewAndNoPatches) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EquivalenceTally tally;
  for (PixelFormat format : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::uyvy}) {
    const int ch = pixel_format_channels(format);
    const TextonDictionary d = random_dictionary(format, 30, 6, 77, true);
    const Image image = multi_channel_image(71, 45, ch, 19);
    const test::PaddedImage padded = test::embed_in_larger(image.view(), 3, 4);
    expect_same_as_scalar(b, d, padded.view, all_patch_positions(image.shape(), 6),
                          std::string(pixel_format_name(format)) + " all positions", tally);
    expect_same_as_scalar(b, d, padded.view, {}, "no patches", tally);
  }
  report(b, "all positions", tally);
}

TEST_P(TextonPortEquivalence, TiesGoToTheLowestIndex) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // Duplicated textons (each of 12 distinct ones repeated, in several groups) on a flat image
  // and on a texture: every distance ties with its copies, so only the lowest index is right.
  EquivalenceTally tally;
  TextonDictionary d = random_dictionary(PixelFormat::bgr, 70, 4, 5, true);
  for (int k = 12; k < d.textons; ++k) {
    const auto len = d.texton_length();
    std::copy_n(d.values.begin() + static_cast<std::ptrdiff_t>((k % 12) * len), len,
                d.values.begin() + static_cast<std::ptrdiff_t>(k * len));
  }
  const Image flat(30, 20, 3, 100);
  const Image texture = multi_channel_image(30, 20, 3, 6);
  for (const Image* image : {&flat, &texture}) {
    const auto positions = all_patch_positions(image->shape(), 4);
    expect_same_as_scalar(b, d, image->view(), positions, "duplicates", tally);
    auto stage = make_texton(b);
    stage->configure(image->shape(), d, static_cast<int>(positions.size()));
    const RunResult r = run_stage(*stage, image->view(), positions, d.textons);
    for (auto l : r.labels) ASSERT_LT(l, 12);
  }
  report(b, "ties", tally);
}

TEST_P(TextonPortEquivalence, NarrowKernelAtItsOverflowLimit) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // The largest integer values the int32 lanes take (texton_kernel.h: |p - t| <= 32767 and
  // length * max|diff|^2 <= 2^31 - 1): 1x1 uyvy patches (2 values, differences up to 32767) and
  // 2x2 grey patches (4 values, up to 23170). Scalar labels them with its narrow kernel too.
  EquivalenceTally tally;
  struct Case {
    PixelFormat format;
    int patch;
    float low, high;  // texton values; pixels 0 or 255 give |diff| up to high or 255 - low
  };
  for (const Case& c : {Case{PixelFormat::uyvy, 1, -32512.0f, 32767.0f},
                        Case{PixelFormat::grey, 2, -22915.0f, 23170.0f}}) {
    TextonDictionary d = random_dictionary(c.format, 40, c.patch, 9, true);
    Rng rng(17);
    for (float& v : d.values) {
      const std::uint64_t r = rng.below(4);
      v = r == 0 ? c.low : r == 1 ? c.high : static_cast<float>(rng.below(256));
    }
    const int ch = pixel_format_channels(c.format);
    Image image(24, 16, ch);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 24; ++x)
        for (int k = 0; k < ch; ++k)
          image.at(x, y, k) = static_cast<std::uint8_t>(rng.below(3) == 0 ? 128 : rng.below(2) * 255);
    texton_kernel::NearestTexton kernel;
    kernel.configure(d);
    ASSERT_TRUE(kernel.narrow()) << "the case must stay in the int32 kernel";
    expect_same_as_scalar(b, d, image.view(), all_patch_positions(image.shape(), c.patch),
                          std::string("limit ") + std::string(pixel_format_name(c.format)), tally);
  }
  report(b, "overflow limit", tally);
}

TEST_P(TextonPortEquivalence, WideKernelDictionaries) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // Float values (16 fraction bits) and integers far outside 0..255: the int64 kernel.
  EquivalenceTally tally;
  TextonDictionary large = random_dictionary(PixelFormat::bgr, 12, 4, 21, true);
  for (std::size_t i = 0; i < large.values.size(); i += 7) large.values[i] = (i % 2 ? 40000.0f : -39000.0f);
  const Image bgr = multi_channel_image(40, 30, 3, 2);
  expect_same_as_scalar(b, large, bgr.view(), all_patch_positions(bgr.shape(), 4), "large", tally);
  const TextonDictionary yuv = random_dictionary(PixelFormat::yuv, 33, 5, 8, false);
  expect_same_as_scalar(b, yuv, bgr.view(), all_patch_positions(bgr.shape(), 5), "float", tally);
  report(b, "wide", tally);
}

// The AR.Drone 2 dictionary (real data, float: the wide kernel) and its integer rounding (the
// narrow kernel), on a UYVY-like image.
TEST_P(TextonPortEquivalence, PaparazziDictionaryAndItsRounding) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const std::string dir = test::shared_data("paparazzi-ssl");
  if (dir.empty()) GTEST_SKIP() << "shared data folder paparazzi-ssl absent";
  std::ifstream in(dir + "/Dictionary_00000.dat");
  ASSERT_TRUE(in.good());
  TextonDictionary d;
  d.format = PixelFormat::uyvy;
  d.textons = 30;
  d.patch_size = 6;
  for (double v; in >> v;) d.values.push_back(static_cast<float>(v));
  ASSERT_EQ(d.values.size(), 2160u);
  TextonDictionary rounded = d;
  for (float& v : rounded.values) v = std::nearbyint(v);
  const int w = 161, h = 97;
  const Image luma = test::textured_image(w, h, 31);
  const Image chroma = test::textured_image(w, h, 77);
  Image image(w, h, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      image.at(x, y, 0) = static_cast<std::uint8_t>(128 + (chroma.at(x, y) - 128) / 4);
      image.at(x, y, 1) = luma.at(x, y);
    }
  const test::PaddedImage padded = test::embed_in_larger(image.view(), 1, 5);
  const auto positions = all_patch_positions(image.shape(), 6);
  EquivalenceTally tally;
  expect_same_as_scalar(b, d, padded.view, positions, "paparazzi float", tally);
  expect_same_as_scalar(b, rounded, padded.view, positions, "paparazzi rounded", tally);
  report(b, "paparazzi", tally);
}

INSTANTIATE_TEST_SUITE_P(Ports, TextonPortEquivalence, ::testing::ValuesIn(texton_ports()),
                         test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(TextonPortEquivalence);

}  // namespace
}  // namespace landsight
