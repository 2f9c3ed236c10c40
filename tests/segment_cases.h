// Inputs of the segment tests (test_segment.cpp: scalar against brute force;
// test_segment_equivalence.cpp: every backend against scalar): multi-channel textured images,
// dictionaries cut from them, and the stress cases built to defeat the exact mode's pruning.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "landsight/image.h"
#include "landsight/regression.h"
#include "landsight/texton.h"
#include "test_support.h"

namespace landsight::test {

inline Image multi_channel_image(int width, int height, int channels, std::uint32_t seed) {
  Image out(width, height, channels);
  for (int c = 0; c < channels; ++c) {
    const Image plane =
        textured_image(width, height, seed + 131u * static_cast<std::uint32_t>(c));
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) out.at(x, y, c) = plane.at(x, y);
  }
  return out;
}

// Integer textons cut from the image itself (so the labels spread over many textons), plus a
// few random ones.
inline TextonDictionary dictionary_from(const ImageView& image, PixelFormat format, int textons,
                                 int patch_size, std::uint64_t seed) {
  TextonDictionary d;
  d.format = format;
  d.textons = textons;
  d.patch_size = patch_size;
  const int ch = d.channels();
  Rng rng(seed);
  for (int k = 0; k < textons; ++k) {
    const bool random = k % 5 == 4;
    const int x = static_cast<int>(rng.below(static_cast<std::uint32_t>(image.width - patch_size + 1)));
    const int y = static_cast<int>(rng.below(static_cast<std::uint32_t>(image.height - patch_size + 1)));
    for (int r = 0; r < patch_size; ++r)
      for (int c = 0; c < patch_size * ch; ++c)
        d.values.push_back(random ? static_cast<float>(rng.below(256))
                                  : static_cast<float>(image.row(y + r)[x * ch + c]));
  }
  return d;
}

inline LinearRegression random_regression(int textons, std::uint64_t seed) {
  LinearRegression r;
  Rng rng(seed);
  for (int k = 0; k < textons; ++k) r.weights.push_back(rng.uniform() * 4.0 - 1.0);
  r.intercept = 2.0;  // values in [1, 5]: a relative tolerance means something
  return r;
}

struct StressCase {
  std::string name;
  Image image;
  TextonDictionary dictionary;
};

// A texton of `patch` x `patch` x channels values all equal to v.
inline void push_flat_texton(TextonDictionary& d, float v) {
  for (std::size_t i = 0; i < d.texton_length(); ++i) d.values.push_back(v);
  ++d.textons;
}

inline std::vector<StressCase> stress_cases() {
  std::vector<StressCase> cases;
  auto empty_dictionary = [](PixelFormat format, int patch) {
    TextonDictionary d;
    d.format = format;
    d.patch_size = patch;
    d.textons = 0;
    return d;
  };
  {  // Duplicates: every texton twice (the copy must never win), textons from the image.
    StressCase c{"duplicates", multi_channel_image(53, 41, 3, 3u), {}};
    TextonDictionary src = dictionary_from(c.image.view(), PixelFormat::bgr, 12, 6, 9u);
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    const std::size_t len = src.texton_length();
    for (int k = 0; k < 12; ++k)
      for (int copy = 0; copy < 2; ++copy) {
        c.dictionary.values.insert(c.dictionary.values.end(), src.values.begin() + k * len,
                                   src.values.begin() + (k + 1) * len);
        ++c.dictionary.textons;
      }
    cases.push_back(std::move(c));
  }
  {  // Flat image, textons symmetric around its value: many equal distances everywhere.
    StressCase c{"flat_equidistant", Image(40, 33, 3, 100), {}};
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    for (int k = 0; k < 30; ++k) push_flat_texton(c.dictionary, static_cast<float>(100 + ((k % 2) ? 1 : -1) * (k / 6)));
    cases.push_back(std::move(c));
  }
  {  // Flat image, +d and -d checkerboards: pairs of textons at the same distance (ties).
    StressCase c{"checkerboards", Image(37, 29, 1, 128), {}};
    c.dictionary = empty_dictionary(PixelFormat::grey, 6);
    for (int k = 0; k < 32; ++k) {
      const int amp = 1 + k / 4;
      const int sign = (k % 2) ? 1 : -1;
      for (int r = 0; r < 6; ++r)
        for (int col = 0; col < 6; ++col) c.dictionary.values.push_back(static_cast<float>(128 + sign * amp * (((r + col) % 2) ? 1 : -1)));
      ++c.dictionary.textons;
    }
    cases.push_back(std::move(c));
  }
  {  // A tie the bound sees exactly: on a flat image, the flat texton 2 grey levels off (index 1,
     // bound = distance) ties with a +-2 checkerboard (index 2, much smaller bound, so the
     // likely "first"): texton 1 must still be evaluated, and win the tie.
    StressCase c{"tight_tie", Image(34, 30, 3, 100), {}};
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    push_flat_texton(c.dictionary, 103.0f);
    push_flat_texton(c.dictionary, 102.0f);
    for (int r = 0; r < 6; ++r)
      for (int col = 0; col < 6; ++col)
        for (int ch = 0; ch < 3; ++ch) c.dictionary.values.push_back(((r + col + ch) % 2) ? 102.0f : 98.0f);
    ++c.dictionary.textons;
    push_flat_texton(c.dictionary, 97.0f);
    cases.push_back(std::move(c));
  }
  {  // Textons with identical block sums (zero-sum detail inside every block): the bounds cannot
     // tell them apart, so every one of them survives the pruning at every position.
    StressCase c{"same_block_sums", multi_channel_image(39, 31, 3, 14u), {}};
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    Rng rng(23);
    for (int k = 0; k < 24; ++k) {
      std::vector<float> t(c.dictionary.texton_length(), 120.0f);
      for (int q = 0; q < 4; ++q)
        for (int ch = 0; ch < 3; ++ch) {
          const int amp = static_cast<int>(rng.below(40));
          const int r0 = (q / 2) * 3, c0 = (q % 2) * 3;
          const int i = static_cast<int>(rng.below(9)), j = (i + 1 + static_cast<int>(rng.below(8))) % 9;
          t[((r0 + i / 3) * 6 + c0 + i % 3) * 3 + ch] += static_cast<float>(amp);
          t[((r0 + j / 3) * 6 + c0 + j % 3) * 3 + ch] -= static_cast<float>(amp);
        }
      c.dictionary.values.insert(c.dictionary.values.end(), t.begin(), t.end());
      ++c.dictionary.textons;
    }
    cases.push_back(std::move(c));
  }
  {  // Step edges and noise, 2-channel (UYVY layout), patch 5 (odd: blocks leave a row out).
    StressCase c{"uyvy_patch5", multi_channel_image(46, 35, 2, 21u), {}};
    c.dictionary = dictionary_from(c.image.view(), PixelFormat::uyvy, 20, 5, 4u);
    cases.push_back(std::move(c));
  }
  {  // An imported on-board dictionary: floating-point values (16-bit fixed point, wide path).
    StressCase c{"float_q16", multi_channel_image(44, 37, 2, 8u), {}};
    c.dictionary = dictionary_from(c.image.view(), PixelFormat::uyvy, 30, 6, 6u);
    Rng rng(17);
    for (float& v : c.dictionary.values) v += static_cast<float>(rng.uniform() - 0.5);
    cases.push_back(std::move(c));
  }
  {  // Float dictionary with exact ties: duplicated float textons on a flat image.
    StressCase c{"float_ties", Image(30, 28, 3, 77), {}};
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    for (int k = 0; k < 10; ++k) {
      push_flat_texton(c.dictionary, 77.25f + 0.5f * static_cast<float>(k / 2));
      push_flat_texton(c.dictionary, 76.75f - 0.5f * static_cast<float>(k / 2));
    }
    cases.push_back(std::move(c));
  }
  {  // More textons than one lane group of 32: the x86 kernels' two groups (33, 45, 50, 64:
     // one past the first group, in the middle, the presets' 50, both full), and one past
     // two groups (65: the driver hands that to the scalar kernel, or to a dense one); 131:
     // past two of the dense path's pads of 60 textons, not a multiple of 4, 5 or 6.
    std::uint32_t seed = 2u;
    for (int textons : {33, 45, 50, 64, 65, 131}) {
      StressCase c{"textons" + std::to_string(textons), multi_channel_image(48, 36, 3, seed), {}};
      c.dictionary = dictionary_from(c.image.view(), textons == 45 ? PixelFormat::yuv : PixelFormat::bgr,
                                     textons, 6, 10u + seed);
      cases.push_back(std::move(c));
      ++seed;
    }
  }
  // Every patch size 1..10, grey and colour: 1 has no blocks (no bounds, wide path), 10 in
  // colour overflows the fast path's int32 bounds (wide path with integer textons).
  for (int p = 1; p <= 10; ++p) {
    for (PixelFormat f : {PixelFormat::grey, PixelFormat::bgr}) {
      const int ch = pixel_format_channels(f);
      StressCase c{"patch" + std::to_string(p) + "_" + std::string(pixel_format_name(f)),
                   multi_channel_image(31 + p, 27 + p, ch, 40u + static_cast<std::uint32_t>(p)), {}};
      c.dictionary = dictionary_from(c.image.view(), f, 9 + p, p, 7u + static_cast<std::uint64_t>(p));
      cases.push_back(std::move(c));
    }
  }
  {  // Pixels and textons at the byte extremes 0 and 255, where the byte products' p - 128 and
     // unsigned texton bytes reach their ends (kernels with byte products).
    StressCase c{"byte_extremes", Image(41, 33, 3, 0), {}};
    Rng rng(31);
    for (int y = 0; y < c.image.height(); ++y)
      for (int x = 0; x < c.image.width(); ++x)
        for (int ch = 0; ch < 3; ++ch) c.image.at(x, y, ch) = rng.below(3) == 0 ? 255 : (rng.below(2) ? 0 : 254);
    c.dictionary = empty_dictionary(PixelFormat::bgr, 6);
    for (int k = 0; k < 40; ++k) {
      for (std::size_t i = 0; i < c.dictionary.texton_length(); ++i)
        c.dictionary.values.push_back(rng.below(2) ? 255.0f : (rng.below(4) == 0 ? 1.0f : 0.0f));
      ++c.dictionary.textons;
    }
    cases.push_back(std::move(c));
  }
  {  // Integer textons beyond one byte (values up to 555): the int16 products, not the byte
     // ones, in both lane-group counts (20 and 40 textons); and, since avx512 labels byte
     // dictionaries densely, its bounds kernel in every channel count (1, 2, 3) and with an odd
     // patch.
    for (int textons : {20, 40}) {
      StressCase c{"beyond_bytes" + std::to_string(textons), multi_channel_image(45, 34, 3, 60u), {}};
      c.dictionary = dictionary_from(c.image.view(), PixelFormat::bgr, textons, 6, 61u);
      for (std::size_t i = 0; i < c.dictionary.values.size(); i += 7) c.dictionary.values[i] += 300.0f;
      cases.push_back(std::move(c));
    }
    const std::pair<PixelFormat, int> formats[] = {{PixelFormat::grey, 6}, {PixelFormat::uyvy, 6}, {PixelFormat::bgr, 5}};
    for (const auto& [format, patch] : formats) {
      StressCase c{"beyond_bytes_" + std::string(pixel_format_name(format)) + "_patch" + std::to_string(patch),
                   multi_channel_image(47, 35, pixel_format_channels(format), 62u), {}};
      c.dictionary = dictionary_from(c.image.view(), format, 37, patch, 63u);
      for (std::size_t i = 0; i < c.dictionary.values.size(); i += 5) c.dictionary.values[i] += 260.0f;
      cases.push_back(std::move(c));
    }
  }
  {  // One texton, far outside the pixel range (negative block sums and weights).
    StressCase c{"one_texton", multi_channel_image(25, 22, 1, 5u), {}};
    c.dictionary = empty_dictionary(PixelFormat::grey, 4);
    push_flat_texton(c.dictionary, -3000.0f);
    cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace landsight::test
