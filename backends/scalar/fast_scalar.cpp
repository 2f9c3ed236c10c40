// fast/scalar — the reference FAST-9 stage, and the shared CPU driver every CPU backend uses.
//
// Mapping: one pixel at a time. The kernel first tries the compass pixels (0, 4, 8, 12): a 9-arc
// always contains two adjacent compass pixels of its polarity, so a pixel without such a pair
// cannot be a corner; the rest get the plain segment test (longest run over the circle walked
// one and a half times). Borders: only rows and columns 3..size-4 are tested, as in cv::FAST,
// so every circle read stays inside the image; there is no tail.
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

class CpuFastStage final : public FastStage {
 public:
  CpuFastStage(const char* backend_name, DetectRowFn detect)
      : name_(std::string("fast/") + backend_name), detect_(detect) {}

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
    for (auto& r : scores_) r.assign(w, 0);
    for (auto& r : row_xs_) r.assign(inner_w, 0);
    row_scores_.assign(inner_w, 0);
    row_count_.fill(0);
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
  std::span<const Corner> run_all(const GreyView& image, const std::ptrdiff_t* offsets) {
    const int h = shape_.height, count = shape_.width - 2 * kBorder;
    std::int32_t* xs = row_xs_[0].data();
    std::size_t n = 0;
    for (int y = kBorder; y < h - kBorder; ++y) {
      const std::uint8_t* center = image.row(y) + kBorder;
      const int found = detect_(center, offsets, count, params_.threshold, xs, row_scores_.data());
      for (int i = 0; i < found; ++i) corners_[n++] = Corner{xs[i] + kBorder, y, row_scores_[i]};
    }
    return {corners_.data(), n};
  }

  // cv::FAST's suppression: a corner survives when its score is strictly greater than each of
  // its 8 neighbours' (0 for non-corners and for rows/columns outside 3..size-4).
  std::span<const Corner> run_nonmax(const GreyView& image, const std::ptrdiff_t* offsets) {
    const int h = shape_.height, count = shape_.width - 2 * kBorder;
    // Slot y % 3 holds row y. Every slot is all zero between runs except at the positions in
    // row_xs_/row_count_, which are cleared when the slot is reused.
    for (int s = 0; s < 3; ++s) {
      for (int i = 0; i < row_count_[s]; ++i) scores_[s][row_xs_[s][i]] = 0;
      row_count_[s] = 0;
    }
    std::size_t n = 0;
    // One extra iteration (y = h - 3, which has no corners) decides row h - 4.
    for (int y = kBorder; y <= h - kBorder; ++y) {
      const int slot = y % 3;
      std::uint8_t* score_row = scores_[slot].data();
      std::int32_t* xs = row_xs_[slot].data();
      for (int i = 0; i < row_count_[slot]; ++i) score_row[xs[i]] = 0;
      row_count_[slot] = 0;
      if (y < h - kBorder) {
        const std::uint8_t* center = image.row(y) + kBorder;
        const int found =
            detect_(center, offsets, count, params_.threshold, xs, row_scores_.data());
        for (int i = 0; i < found; ++i) {
          const int x = xs[i] + kBorder;
          xs[i] = x;
          score_row[x] = row_scores_[i];
        }
        row_count_[slot] = found;
      }
      const int py = y - 1;
      if (py < kBorder) continue;
      const std::uint8_t* above = scores_[(py - 1) % 3].data();
      const std::uint8_t* mid = scores_[py % 3].data();
      const std::uint8_t* below = score_row;
      const std::int32_t* pxs = row_xs_[py % 3].data();
      const int pcount = row_count_[py % 3];
      for (int i = 0; i < pcount; ++i) {
        const int x = pxs[i];
        const std::uint8_t s = mid[x];
        // Branch-free: survival is data-dependent and mispredicts often, so the candidate is
        // always written and kept only by advancing n (corners_ has room for every pixel).
        const bool keep = (s > mid[x - 1]) & (s > mid[x + 1]) & (s > above[x - 1]) &
                          (s > above[x]) & (s > above[x + 1]) & (s > below[x - 1]) &
                          (s > below[x]) & (s > below[x + 1]);
        corners_[n] = Corner{x, py, s};
        n += keep ? 1 : 0;
      }
    }
    return {corners_.data(), n};
  }

  std::string name_;
  DetectRowFn detect_;
  Shape shape_{};
  FastParams params_{};
  bool configured_ = false;
  std::array<std::vector<std::uint8_t>, 3> scores_;  // scores fit a byte: at most 254
  std::array<std::vector<std::int32_t>, 3> row_xs_;  // corner x per ring slot
  std::array<int, 3> row_count_{};
  std::vector<std::uint8_t> row_scores_;  // the kernel's scores of the current row
  std::vector<Corner> corners_;
};

}  // namespace

int detect_row_scalar(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                      int threshold, std::int32_t* xs, std::uint8_t* scores) {
  int found = 0;
  for (int i = 0; i < count; ++i) {
    if (is_corner(center + i, offsets, threshold)) {
      scores[found] = static_cast<std::uint8_t>(corner_score(center + i, offsets));
      xs[found++] = i;
    }
  }
  return found;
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

std::unique_ptr<FastStage> make_cpu_fast_stage(const char* backend_name, DetectRowFn detect) {
  return std::make_unique<CpuFastStage>(backend_name, detect);
}

}  // namespace fast_driver

namespace scalar {
std::unique_ptr<FastStage> make_fast_stage() {
  return fast_driver::make_cpu_fast_stage("scalar", &fast_driver::detect_row_scalar);
}
}  // namespace scalar
}  // namespace landsight
