// Gaussian image pyramid for the lk stage, bit-exact with cv::pyrDown / cv::buildOpticalFlowPyramid.
//
// Each level is the previous one filtered with the 5x5 kernel [1 4 6 4 1]^T [1 4 6 4 1] / 256
// (integer sums, +128, >> 8: exactly cv::pyrDown's rounding), sampled at even pixels, borders
// reflect-101 (OpenCV's BORDER_DEFAULT), size ((w+1)/2, (h+1)/2).
//
// Level 0 is the caller's view itself (no copy: any stride works, and nothing is built that the
// tracker does not need). Levels 1..levels() live in one buffer allocated at configure(); build()
// allocates nothing. Levels 1.. can carry a border of `border` px on every side, filled
// reflect-101 (as OpenCV pads its levels), so a tracker may read that far outside them without
// any border logic; level(i) is the interior, and level(i).stride includes the border.
//
// How many levels: cv::buildOpticalFlowPyramid builds level k+1 only while its size would be
// strictly larger than the window in both dimensions (it stops as soon as
// (w+1)/2 <= window or (h+1)/2 <= window), so the number of levels used by
// cv::calcOpticalFlowPyrLK can be smaller than the maxLevel asked for. usable_levels() is that
// rule; checked against OpenCV in tests/test_lk_opencv.cpp.
//
// The storage of levels 1.. is followed by kPyramidSlack spare bytes, so a vector loop may read
// a little past the last pixel of the last level.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "landsight/image.h"

namespace landsight {

// The size of the level above one of size `s`: ((w+1)/2, (h+1)/2), as cv::pyrDown's default.
inline Shape pyr_down_shape(Shape s) { return {(s.width + 1) / 2, (s.height + 1) / 2}; }

// Reflect-101 index (cv::borderInterpolate with BORDER_REFLECT_101): ... 2 1 | 0 1 2 ... n-1 |
// n-2 ...; repeated for indices more than one image length outside, so any p is valid for n >= 1.
inline int reflect101(int p, int n) {
  if (n == 1) return 0;
  while (p < 0 || p >= n) p = p < 0 ? -p : 2 * n - 2 - p;
  return p;
}

// One cv::pyrDown: `dst` (dst_stride bytes per row) receives pyr_down_shape(src.shape()) pixels.
// `tmp` has room for src.width + 4 values (one row of vertical sums plus two reflected columns
// on each side).
void pyr_down(const GreyView& src, std::uint8_t* dst, std::ptrdiff_t dst_stride,
              std::uint16_t* tmp);

// The same with raw pointers: the shape of the SIMD kernels (simd/lk_driver.h), which may use
// up to kPyramidSlack more values of `tmp` (src.width + 4 + kPyramidSlack in all).
using PyrDownFn = void (*)(const std::uint8_t* src, std::ptrdiff_t src_stride, int width,
                           int height, std::uint8_t* dst, std::ptrdiff_t dst_stride,
                           std::uint16_t* tmp);
void pyr_down_scalar(const std::uint8_t* src, std::ptrdiff_t src_stride, int width, int height,
                     std::uint8_t* dst, std::ptrdiff_t dst_stride, std::uint16_t* tmp);

// Spare bytes after the last level's storage (SIMD readers may read that far past the last
// pixel they use) and spare values in the pyr_down row buffer.
inline constexpr int kPyramidSlack = 64;

class Pyramid {
 public:
  // Levels above the base kept for `base` when at most `max_levels` are asked for and every
  // level must be larger than `window` px in both dimensions (OpenCV's rule, see above).
  static int usable_levels(Shape base, int max_levels, int window);

  // Allocates every level for images of shape `base`. Throws Error for an empty shape,
  // max_levels < 0 or border < 0. `kernel` builds each level (nullptr: pyr_down_scalar).
  void configure(Shape base, int max_levels, int window, int border = 0,
                 PyrDownFn kernel = nullptr);

  // Builds the levels from `base` (grey, the configured shape, any stride). Throws Error on a
  // shape mismatch or a non-grey view. The level views stay valid until the next build(); level
  // 0 refers to the caller's pixels.
  void build(const GreyView& base);

  int levels() const { return levels_; }  // levels above the base
  int border() const { return border_; }  // readable margin around levels 1.. (not level 0)
  Shape base_shape() const { return base_; }
  const GreyView& level(int i) const { return views_[static_cast<std::size_t>(i)]; }

 private:
  Shape base_{};
  int levels_ = 0;
  int border_ = 0;
  std::vector<std::uint8_t> storage_;       // levels 1..levels_, each tightly packed
  std::vector<std::size_t> offsets_;        // start of level i in storage_ (index 0 unused)
  std::vector<GreyView> views_;             // levels_ + 1 views
  std::vector<std::uint16_t> tmp_;          // pyr_down's row of vertical sums
  PyrDownFn kernel_ = nullptr;
};

}  // namespace landsight
