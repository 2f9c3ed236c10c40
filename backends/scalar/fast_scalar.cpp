// fast/scalar — the reference FAST-9 stage, and the shared CPU driver every CPU backend uses.
//
// Mapping: one pixel at a time. The kernel first tries the compass pixels (0, 4, 8, 12): a 9-arc
// always contains two adjacent compass pixels of its polarity, so a pixel without such a pair
// cannot be a corner; the rest get the plain segment test (longest run over the circle walked
// one and a half times). Borders: only rows and columns 3..size-4 are tested, as in cv::FAST,
// so every circle read stays inside the image; there is no tail.
//
// Output: a dense row of scores (0 = no corner) and one span of width 1 per corner; the generic
// nms_row / collect_row below then look only at those pixels.
//
// The driver (see simd/fast_driver.h) lives here because this file is always built and compiled
// with the generic flags of the target.
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "simd/fast_driver.h"

namespace landsight {
namespace fast_driver {
namespace {

bool is_corner(const std::uint8_t* p, const std::ptrdiff_t* o, int threshold) {
  const int c = p[0];
  const int hi = c + threshold, lo = c - threshold;
  const int v0 = p[o[0]], v4 = p[o[4]], v8 = p[o[8]], v12 = p[o[12]];
  const bool bright = (v0 > hi && v4 > hi) || (v4 > hi && v8 > hi) || (v8 > hi && v12 > hi) ||
                      (v12 > hi && v0 > hi);
  const bool dark = (v0 < lo && v4 < lo) || (v4 < lo && v8 < lo) || (v8 < lo && v12 < lo) ||
                    (v12 < lo && v0 < lo);
  if (!bright && !dark) return false;
  // Walking 16 + 8 positions sees every 9-arc, also those that wrap past index 15.
  int run_bright = 0, run_dark = 0;
  for (int k = 0; k < kCircleSize + kArc - 1; ++k) {
    const int v = p[o[k % kCircleSize]];
    run_bright = v > hi ? run_bright + 1 : 0;
    run_dark = v < lo ? run_dark + 1 : 0;
    if (run_bright >= kArc || run_dark >= kArc) return true;
  }
  return false;
}

std::string shape_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

constexpr CpuKernels kScalarKernels{"scalar", 1, &score_row_scalar, &nms_row_scalar,
                                   &collect_row_scalar};

class CpuFastStage final : public FastStage {
 public:
  explicit CpuFastStage(const CpuKernels& kernels)
      : name_(std::string("fast/") + kernels.backend_name), kernels_(kernels) {}

  std::string name() const override { return name_; }

  void configure(Shape shape, const FastParams& params) override {
    configured_ = false;
    params.validate();
    require(shape.width >= 7 && shape.height >= 7, name_ + ": image shape " +
                                                       shape_text(shape.width, shape.height) +
                                                       " is too small: must be at least 7x7");
    shape_ = shape;
    params_ = params;
    const auto w = static_cast<std::size_t>(shape.width);
    const auto inner_w = w - 2 * kBorder;
    const auto inner_h = static_cast<std::size_t>(shape.height) - 2 * kBorder;
    // Rows too short for one span of the vector kernels take the portable ones.
    active_ = static_cast<int>(inner_w) >= kernels_.span_width ? kernels_ : kScalarKernels;
    // Score rows are indexed by column; the kernels write columns 3..w-4 only, so the border
    // columns stay 0, which is what the suppression reads for pixels that are never tested.
    for (auto& r : scores_) r.assign(w, 0);
    for (auto& s : spans_) s.assign(inner_w + 1, 0);
    nspans_.fill(0);
    // Room for every testable pixel: run() can never need more.
    corners_.assign(inner_w * inner_h, Corner{});
    configured_ = true;
  }

  std::span<const Corner> run(const GreyView& image) override {
    require(configured_, [&] { return name_ + ": run() called before configure()"; });
    require_grey(image, "fast image");
    require(image.shape() == shape_, [&] {
      return name_ + ": image shape " + shape_text(image.width, image.height) +
             " does not match the configured " + shape_text(shape_.width, shape_.height);
    });
    std::array<std::ptrdiff_t, kCircleSize> offsets{};
    for (int k = 0; k < kCircleSize; ++k) offsets[k] = kCircle[k][0] + kCircle[k][1] * image.stride;
    return params_.nonmax ? run_nonmax(image, offsets.data()) : run_all(image, offsets.data());
  }

 private:
  std::uint8_t* score_row(int slot) { return scores_[slot].data() + kBorder; }

  std::span<const Corner> run_all(const GreyView& image, const std::ptrdiff_t* offsets) {
    const int h = shape_.height, count = shape_.width - 2 * kBorder;
    std::size_t n = 0;
    for (int y = kBorder; y < h - kBorder; ++y) {
      const int found = active_.score_row(image.row(y) + kBorder, offsets, count,
                                          params_.threshold, score_row(0), spans_[0].data());
      n += static_cast<std::size_t>(active_.collect_row(score_row(0), spans_[0].data(), found,
                                                        active_.span_width, kBorder, y,
                                                        corners_.data() + n));
    }
    return {corners_.data(), n};
  }

  // cv::FAST's suppression: a corner survives when its score is strictly greater than each of
  // its 8 neighbours' (0 for non-corners and for rows/columns outside 3..size-4).
  std::span<const Corner> run_nonmax(const GreyView& image, const std::ptrdiff_t* offsets) {
    const int h = shape_.height, count = shape_.width - 2 * kBorder;
    // Slot y % 3 holds row y. Row 2 (above the first tested row) is all zero.
    std::fill(scores_[(kBorder - 1) % 3].begin(), scores_[(kBorder - 1) % 3].end(), 0);
    std::size_t n = 0;
    // One extra iteration (y = h - 3, which has no corners: an all-zero row) decides row h - 4.
    for (int y = kBorder; y <= h - kBorder; ++y) {
      const int slot = y % 3;
      if (y < h - kBorder) {
        nspans_[slot] = active_.score_row(image.row(y) + kBorder, offsets, count,
                                          params_.threshold, score_row(slot),
                                          spans_[slot].data());
      } else {
        std::fill(scores_[slot].begin(), scores_[slot].end(), 0);
        nspans_[slot] = 0;
      }
      const int py = y - 1;
      if (py < kBorder) continue;
      const int mid = py % 3;
      n += static_cast<std::size_t>(
          active_.nms_row(score_row((py - 1) % 3), score_row(mid), score_row(slot),
                          spans_[mid].data(), nspans_[mid], active_.span_width, kBorder, py,
                          corners_.data() + n));
    }
    return {corners_.data(), n};
  }

  std::string name_;
  CpuKernels kernels_;
  CpuKernels active_ = kScalarKernels;  // kernels_, or the scalar set for very narrow images
  Shape shape_{};
  FastParams params_{};
  bool configured_ = false;
  std::array<std::vector<std::uint8_t>, 3> scores_;  // ring of dense score rows (<= 254 each)
  std::array<std::vector<std::int32_t>, 3> spans_;   // their spans
  std::array<int, 3> nspans_{};
  std::vector<Corner> corners_;
};

}  // namespace

int score_row_scalar(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                     int threshold, std::uint8_t* scores, std::int32_t* spans) {
  int found = 0;
  for (int i = 0; i < count; ++i) {
    std::uint8_t score = 0;
    if (is_corner(center + i, offsets, threshold)) {
      score = static_cast<std::uint8_t>(corner_score(center + i, offsets));
      spans[found++] = i;
    }
    scores[i] = score;
  }
  return found;
}

int nms_row_scalar(const std::uint8_t* above, const std::uint8_t* mid, const std::uint8_t* below,
                   const std::int32_t* spans, int nspans, int span_width, int x0, int y,
                   Corner* out) {
  int n = 0;
  int next = 0;  // pixels before this were seen in an earlier (overlapping) span
  for (int q = 0; q < nspans; ++q) {
    const int end = spans[q] + span_width;
    for (int i = std::max(spans[q], next); i < end; ++i) {
      const std::uint8_t s = mid[i];
      if (s == 0) continue;
      // Branch-free: survival is data-dependent and mispredicts often, so the candidate is
      // always written and kept only by advancing n (out has room for every corner).
      const bool keep = (s > mid[i - 1]) & (s > mid[i + 1]) & (s > above[i - 1]) &
                        (s > above[i]) & (s > above[i + 1]) & (s > below[i - 1]) &
                        (s > below[i]) & (s > below[i + 1]);
      out[n] = Corner{i + x0, y, s};
      n += keep ? 1 : 0;
    }
    next = end;
  }
  return n;
}

int collect_row_scalar(const std::uint8_t* row, const std::int32_t* spans, int nspans,
                       int span_width, int x0, int y, Corner* out) {
  int n = 0;
  int next = 0;
  for (int q = 0; q < nspans; ++q) {
    const int end = spans[q] + span_width;
    for (int i = std::max(spans[q], next); i < end; ++i) {
      if (row[i] != 0) out[n++] = Corner{i + x0, y, row[i]};
    }
    next = end;
  }
  return n;
}

int corner_score(const std::uint8_t* center, const std::ptrdiff_t* offsets) {
  const int c = center[0];
  // d > 0: circle pixel darker than the centre; d < 0: brighter. Doubled so arcs can wrap.
  std::array<int, kCircleSize + kArc - 1> d{};
  for (int k = 0; k < kCircleSize + kArc - 1; ++k) d[k] = c - center[offsets[k % kCircleSize]];
  int best = 0;
  for (int k = 0; k < kCircleSize; ++k) {
    int dark_min = d[k], bright_max = d[k];
    for (int j = 1; j < kArc; ++j) {
      dark_min = std::min(dark_min, d[k + j]);
      bright_max = std::max(bright_max, d[k + j]);
    }
    best = std::max({best, dark_min, -bright_max});
  }
  return best - 1;
}

std::unique_ptr<FastStage> make_cpu_fast_stage(const CpuKernels& kernels) {
  return std::make_unique<CpuFastStage>(kernels);
}

}  // namespace fast_driver

namespace scalar {
std::unique_ptr<FastStage> make_fast_stage() {
  return fast_driver::make_cpu_fast_stage(fast_driver::kScalarKernels);
}
}  // namespace scalar
}  // namespace landsight
