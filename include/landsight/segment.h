// Stage `segment`: the sliding-window roughness map (paper's segmentation).
//
// A window x window window moves with `stride` over the image; window (i, j) has its top-left
// corner at (j * stride, i * stride), for every position where it fits: cols = (W - window) /
// stride + 1, rows likewise. Per window, a texton histogram and its regression value eps-hat.
// Modes:
//  - sampled: `patches` patch positions drawn uniformly inside each window (the paper's). The
//    positions come from the host RNG: window w (raster order) uses seed + w, via
//    draw_patch_positions, so every backend matches the same patches.
//  - exact: every patch position inside the window (stride 1). Each image position is labelled
//    once (the label grid: nearest texton of the patch whose top-left is there); with a
//    regression in q, eps-hat(window) = intercept + sum over its positions of weights[label] / n,
//    one box sum of an integral image per window; in sqrt(q) (RegressionFeatures), each window's
//    histogram is counted from the grid (core/window_count_map.h).
//    The label grid is computed exactly (the nearest texton by the integer distances of
//    landsight/texton.h, ties to the lowest index): by most backends without testing every
//    texton everywhere (block-sum lower bounds rule most textons out, never one that could win
//    or tie; they prune less on fine, high-contrast texture), by avx512 with a dictionary of
//    bytes as every distance by byte dot products, at a cost that does not depend on the image
//    (backends/simd/segment_driver.h).
// Output contract: map row-major rows x cols, float; exact mode within 1e-5 relative of a brute
// force per-window histogram; the label grid bit-exact across backends, and the CPU backends'
// maps (scalar, sse41, avx2, avx512, neon) bit-identical to each other. run() allocates nothing after
// configure().
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "landsight/backend.h"
#include "landsight/image.h"
#include "landsight/regression.h"
#include "landsight/texton.h"

namespace landsight {

enum class SegmentMode { sampled, exact };
std::string_view segment_mode_name(SegmentMode mode);
SegmentMode parse_segment_mode(std::string_view name);  // "sampled" | "exact"

struct SegmentParams {
  int window = 50;   // px, >= patch size
  int stride = 4;    // px, >= 1
  int patches = 50;  // per window, sampled mode
  SegmentMode mode = SegmentMode::exact;
  std::uint64_t seed = 1;
  void validate() const;
};

struct SegmentGrid {
  int rows = 0;
  int cols = 0;
};

class SegmentStage {
 public:
  virtual ~SegmentStage() = default;
  virtual std::string name() const = 0;  // e.g. "segment/scalar"
  virtual void configure(Shape shape, const TextonDictionary& dictionary,
                         const LinearRegression& regression, const SegmentParams& params) = 0;
  virtual SegmentGrid grid() const = 0;
  // map.size() == grid().rows * grid().cols.
  virtual void run(const ImageView& image, std::span<float> map) = 0;
  // Exact mode: the label grid of the last run(), (H - p + 1) x (W - p + 1) row-major.
  virtual std::span<const std::uint16_t> labels() const = 0;
};

std::unique_ptr<SegmentStage> make_segment(Backend backend);

}  // namespace landsight
