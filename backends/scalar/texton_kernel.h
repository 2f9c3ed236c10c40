// The exact integer nearest-texton kernel, shared by every CPU stage that labels given patch
// positions (texton/scalar, segment's sampled mode). Segment's exact mode labels every position
// with its own pruned search (simd/segment_driver.h), which gives the labels this kernel would.
//
// Why integers: labels must be bit-identical on every backend and board, and a float distance
// summed in a different order can round to a different winner. So the dictionary is converted
// once, at configure(), to fixed point with `fraction_bits` fractional bits:
//  - 0 when every value is an integer (dictionaries landsight learns are rounded to integers).
//    If moreover every |patch - texton| <= 32767 and length * max|diff|^2 fits in int32 (true for
//    any dictionary whose values lie in [0, 255]), the "narrow" kernel runs: int16 values, int32
//    sums, each texton (and the patch) zero-padded to a multiple of kPad values, so the inner
//    loop is a plain int16 dot-product reduction that GCC/Clang turn into pmaddwd (x86) /
//    vmlal (NEON) without intrinsics. Measured on x86-64 baseline (SSE2), 25 patches 6x6x3
//    against 30 textons: 3.9 us texton-major like this, 9.6 us with a transposed texton matrix
//    (textons as lanes, widening multiplies), 15 us with transposed value pairs.
//  - 16 otherwise (imported float dictionaries): texton = round(value * 2^16), patch values are
//    shifted by 16 bits, squared differences summed in int64. configure() checks that the sum
//    cannot overflow (length * (max|diff| * 2^16)^2 < 2^63) and throws Error when it could.
//    A float dictionary therefore matches exactly what its rounded fixed-point copy would; it
//    can differ from a float/double computation only where two distances differ by less than
//    the rounding (about length * max|diff| * 2^-16).
// Nearest = smallest distance; ties go to the lowest texton index (strict < in the scan).
//
// Patches: patch_size x patch_size pixels x channels, read (row, column, channel) from an
// ImageView of any stride; the caller guarantees the patch is inside the view and the view has
// the dictionary's channel count (stages check this once per run, not per patch).
// Allocation: configure() only; nearest() and label_*() allocate nothing.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "landsight/error.h"
#include "landsight/image.h"
#include "landsight/texton.h"

namespace landsight::texton_kernel {

inline constexpr int kPad = 16;               // narrow kernel: values per texton padded to a multiple
inline constexpr int kFloatFractionBits = 16;  // fixed-point bits for non-integer dictionaries

class NearestTexton {
 public:
  // Converts and lays out `dictionary` (validated here). Throws Error if it cannot be matched
  // exactly without overflow.
  void configure(const TextonDictionary& dictionary) {
    dictionary.validate();
    textons_ = dictionary.textons;
    patch_size_ = dictionary.patch_size;
    channels_ = dictionary.channels();
    length_ = static_cast<int>(dictionary.texton_length());
    row_values_ = patch_size_ * channels_;

    bool all_integer = true;
    double max_diff = 255.0;  // max |patch - texton| over patch values 0..255
    for (float v : dictionary.values) {
      if (v != std::nearbyint(v)) all_integer = false;
      max_diff = std::max({max_diff, std::fabs(double(v)), std::fabs(255.0 - double(v))});
    }
    fraction_bits_ = all_integer ? 0 : kFloatFractionBits;
    narrow_ = all_integer && max_diff <= 32767.0 &&
              double(length_) * max_diff * max_diff <= double(std::numeric_limits<std::int32_t>::max());

    wide_.clear();
    values16_.clear();
    if (narrow_) {
      padded_ = (length_ + kPad - 1) / kPad * kPad;
      // Padding holds 0 in the patch and in every texton: it adds nothing to any distance.
      patch16_.assign(static_cast<std::size_t>(padded_), 0);
      values16_.assign(static_cast<std::size_t>(textons_) * padded_, 0);
      for (int k = 0; k < textons_; ++k) {
        for (int i = 0; i < length_; ++i) {
          values16_[static_cast<std::size_t>(k) * padded_ + i] =
              static_cast<std::int16_t>(dictionary.values[static_cast<std::size_t>(k) * length_ + i]);
        }
      }
    } else {
      const double scale = std::ldexp(1.0, fraction_bits_);
      const double limit = std::ldexp(1.0, 63) * 0.999;  // margin for the double estimate itself
      const double scaled = (max_diff + 1.0) * scale;
      if (double(length_) * scaled * scaled >= limit) {
        throw Error("texton dictionary: values that differ from pixel values 0..255 by up to " +
                    std::to_string(max_diff) + " are too large to match exactly in " +
                    std::to_string(fraction_bits_) + "-bit fixed point with int64 sums (" +
                    std::to_string(length_) + " values per texton)");
      }
      wide_.resize(dictionary.values.size());
      for (std::size_t j = 0; j < wide_.size(); ++j) {
        wide_[j] = std::llround(double(dictionary.values[j]) * scale);
      }
      patch64_.assign(static_cast<std::size_t>(length_), 0);
    }
  }

  int textons() const { return textons_; }
  int patch_size() const { return patch_size_; }
  int channels() const { return channels_; }
  int fraction_bits() const { return fraction_bits_; }
  bool narrow() const { return narrow_; }

  // Index of the nearest texton to the patch whose top-left pixel is (x, y).
  std::uint16_t nearest(const ImageView& image, int x, int y) {
    return narrow_ ? nearest_narrow(image, x, y) : nearest_wide(image, x, y);
  }

 private:
  std::uint16_t nearest_narrow(const ImageView& image, int x, int y) {
    std::int16_t* p = patch16_.data();
    for (int r = 0; r < patch_size_; ++r) {
      const std::uint8_t* src = image.row(y + r) + static_cast<std::ptrdiff_t>(x) * channels_;
      for (int j = 0; j < row_values_; ++j) p[j] = src[j];
      p += row_values_;
    }
    std::uint16_t best = 0;
    std::int32_t best_dist = std::numeric_limits<std::int32_t>::max();
    const std::int16_t* pv = patch16_.data();
    const std::int16_t* t = values16_.data();
    for (int k = 0; k < textons_; ++k, t += padded_) {
      // int16 difference, widening square, int32 sum: exact because |diff| <= 32767 and the sum
      // fits int32 (checked at configure).
      std::int32_t dist = 0;
      for (int i = 0; i < padded_; ++i) {
        const auto d = static_cast<std::int16_t>(pv[i] - t[i]);
        dist += static_cast<std::int32_t>(d) * d;
      }
      if (dist < best_dist) {
        best_dist = dist;
        best = static_cast<std::uint16_t>(k);
      }
    }
    return best;
  }

  std::uint16_t nearest_wide(const ImageView& image, int x, int y) {
    std::int64_t* p = patch64_.data();
    for (int r = 0; r < patch_size_; ++r) {
      const std::uint8_t* src = image.row(y + r) + static_cast<std::ptrdiff_t>(x) * channels_;
      for (int j = 0; j < row_values_; ++j) p[j] = static_cast<std::int64_t>(src[j]) << fraction_bits_;
      p += row_values_;
    }
    std::uint16_t best = 0;
    std::int64_t best_dist = std::numeric_limits<std::int64_t>::max();
    const std::int64_t* t = wide_.data();
    for (int k = 0; k < textons_; ++k, t += length_) {
      std::int64_t dist = 0;
      for (int i = 0; i < length_; ++i) {
        const std::int64_t d = patch64_[static_cast<std::size_t>(i)] - t[i];
        dist += d * d;
      }
      if (dist < best_dist) {
        best_dist = dist;
        best = static_cast<std::uint16_t>(k);
      }
    }
    return best;
  }

  int textons_ = 0;
  int patch_size_ = 0;
  int channels_ = 1;
  int length_ = 0;
  int row_values_ = 0;
  int fraction_bits_ = 0;
  bool narrow_ = false;
  int padded_ = 0;                      // narrow kernel: length_ rounded up to kPad
  std::vector<std::int16_t> values16_;  // [texton][padded value], narrow kernel
  std::vector<std::int64_t> wide_;      // [texton][value] in fixed point, wide kernel
  std::vector<std::int16_t> patch16_;
  std::vector<std::int64_t> patch64_;
};

// Labels every patch position: labels[i] = nearest texton of the patch at positions[i].
// Bounds are the caller's responsibility (see above). Allocates nothing.
inline void label_positions(NearestTexton& kernel, const ImageView& image,
                            std::span<const PatchPosition> positions,
                            std::span<std::uint16_t> labels) {
  for (std::size_t i = 0; i < positions.size(); ++i) {
    labels[i] = kernel.nearest(image, positions[i].x, positions[i].y);
  }
}

}  // namespace landsight::texton_kernel
