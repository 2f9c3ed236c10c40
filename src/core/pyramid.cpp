// Gaussian pyramid (see pyramid.h). Separable: per output row, a vertical [1 4 6 4 1] pass over
// five source rows into 16-bit sums (at most 16 * 255 = 4080), then a horizontal pass at even
// columns (at most 16 * 4080 + 128 = 65408, still 16-bit, but done in 32 bits for clarity).
// Both loops are branch-free over the row so the compiler can vectorise them; the borders cost
// only a choice of row pointers (top/bottom) and four reflected entries in the sum row
// (left/right). Reflecting the vertical sums is the same as summing reflected columns, so the
// result equals the 2-D reflect-101 filter exactly.
#include "core/pyramid.h"

#include <cstring>
#include <string>

#include "landsight/error.h"

namespace landsight {

void pyr_down(const GreyView& src, std::uint8_t* dst, std::ptrdiff_t dst_stride,
              std::uint16_t* tmp) {
  pyr_down_scalar(src.data, src.stride, src.width, src.height, dst, dst_stride, tmp);
}

void pyr_down_scalar(const std::uint8_t* src, std::ptrdiff_t src_stride, int w, int h,
                     std::uint8_t* dst, std::ptrdiff_t dst_stride, std::uint16_t* tmp) {
  const Shape out = pyr_down_shape({w, h});
  auto row = [&](int y) { return src + static_cast<std::ptrdiff_t>(reflect101(y, h)) * src_stride; };
  std::uint16_t* t = tmp + 2;  // t[-2..w+1] valid
  for (int y = 0; y < out.height; ++y) {
    const std::uint8_t* r0 = row(2 * y - 2);
    const std::uint8_t* r1 = row(2 * y - 1);
    const std::uint8_t* r2 = row(2 * y);
    const std::uint8_t* r3 = row(2 * y + 1);
    const std::uint8_t* r4 = row(2 * y + 2);
    for (int x = 0; x < w; ++x)
      t[x] = static_cast<std::uint16_t>(r0[x] + r4[x] + 4 * (r1[x] + r3[x]) + 6 * r2[x]);
    t[-2] = t[reflect101(-2, w)];
    t[-1] = t[reflect101(-1, w)];
    t[w] = t[reflect101(w, w)];
    t[w + 1] = t[reflect101(w + 1, w)];
    std::uint8_t* d = dst + static_cast<std::ptrdiff_t>(y) * dst_stride;
    for (int x = 0; x < out.width; ++x) {
      const std::uint16_t* s = t + 2 * x;
      const std::uint32_t sum = static_cast<std::uint32_t>(s[-2]) + s[2] +
                                4u * (static_cast<std::uint32_t>(s[-1]) + s[1]) + 6u * s[0];
      d[x] = static_cast<std::uint8_t>((sum + 128u) >> 8);
    }
  }
}

int Pyramid::usable_levels(Shape base, int max_levels, int window) {
  int levels = 0;
  Shape s = base;
  while (levels < max_levels) {
    const Shape next = pyr_down_shape(s);
    if (next.width <= window || next.height <= window) break;
    s = next;
    ++levels;
  }
  return levels;
}

void Pyramid::configure(Shape base, int max_levels, int window, int border, PyrDownFn kernel) {
  require(base.width > 0 && base.height > 0,
          "pyramid: image shape " + std::to_string(base.width) + "x" +
              std::to_string(base.height) + " is empty");
  require(max_levels >= 0, "pyramid: levels = " + std::to_string(max_levels) + " must be >= 0");
  require(border >= 0, "pyramid: border = " + std::to_string(border) + " must be >= 0");
  base_ = base;
  border_ = border;
  levels_ = usable_levels(base, max_levels, window);
  offsets_.assign(static_cast<std::size_t>(levels_) + 1, 0);
  views_.assign(static_cast<std::size_t>(levels_) + 1, GreyView{});
  std::size_t total = 0;
  Shape s = base;
  for (int i = 1; i <= levels_; ++i) {
    s = pyr_down_shape(s);
    offsets_[static_cast<std::size_t>(i)] = total;
    total += static_cast<std::size_t>(s.width + 2 * border) * (s.height + 2 * border);
  }
  storage_.assign(total + kPyramidSlack, 0);
  s = base;
  for (int i = 1; i <= levels_; ++i) {
    s = pyr_down_shape(s);
    const std::ptrdiff_t stride = s.width + 2 * border;
    std::uint8_t* origin = storage_.data() + offsets_[static_cast<std::size_t>(i)] +
                           static_cast<std::ptrdiff_t>(border) * stride + border;
    views_[static_cast<std::size_t>(i)] = {origin, s.width, s.height, 1, stride};
  }
  tmp_.assign(static_cast<std::size_t>(base.width) + 4 + kPyramidSlack, 0);
  kernel_ = kernel != nullptr ? kernel : &pyr_down_scalar;
}

namespace {

// dst[i] = src[n - 1 - i] for i in [0, n) (the ranges do not overlap): eight bytes at a time,
// each chunk byte-swapped, the last chunk overlapping the one before it. The margins of every
// level are this mirror, and a byte loop over them cost about 6 % of the lk stage at 320x240.
void reverse_copy_bytes(const std::uint8_t* src, int n, std::uint8_t* dst) {
  if (n < 8) {
    for (int i = 0; i < n; ++i) dst[i] = src[n - 1 - i];
    return;
  }
  auto chunk = [&](int j) {  // dst[j, j + 8) from src[n - 8 - j, n - j)
    std::uint64_t v;
    std::memcpy(&v, src + (n - 8 - j), 8);
    v = __builtin_bswap64(v);
    std::memcpy(dst + j, &v, 8);
  };
  int j = 0;
  for (; j + 8 <= n; j += 8) chunk(j);
  if (j < n) chunk(n - 8);
}

}  // namespace

void Pyramid::build(const GreyView& base) {
  // Messages are built only on failure: build() allocates nothing.
  if (base.empty() || base.channels != 1 || base.stride < base.width) require_grey(base, "pyramid");
  if (!(base.shape() == base_))
    throw Error("pyramid: image shape " + std::to_string(base.width) + "x" +
                std::to_string(base.height) + " differs from the configured " +
                std::to_string(base_.width) + "x" + std::to_string(base_.height));
  views_[0] = base;
  const int b = border_;
  for (int i = 1; i <= levels_; ++i) {
    const GreyView& v = views_[static_cast<std::size_t>(i)];
    std::uint8_t* origin = storage_.data() + (v.data - storage_.data());
    const GreyView& src = views_[static_cast<std::size_t>(i) - 1];
    kernel_(src.data, src.stride, src.width, src.height, origin, v.stride, tmp_.data());
    if (b == 0) continue;
    // Left and right margins of the interior rows, then whole padded rows above and below.
    // When the margin is narrower than the level, reflect-101 is a single mirror: x -> -x on the
    // left, w + k -> w - 2 - k on the right, without the general index loop.
    const bool single = b < v.width;
    for (int y = 0; y < v.height; ++y) {
      std::uint8_t* row = origin + static_cast<std::ptrdiff_t>(y) * v.stride;
      if (single) {
        reverse_copy_bytes(row + 1, b, row - b);                // row[-x] = row[x], x = 1..b
        reverse_copy_bytes(row + v.width - 1 - b, b, row + v.width);  // row[w+k] = row[w-2-k]
        continue;
      }
      for (int x = -b; x < 0; ++x) row[x] = row[reflect101(x, v.width)];
      for (int x = v.width; x < v.width + b; ++x) row[x] = row[reflect101(x, v.width)];
    }
    const std::size_t row_bytes = static_cast<std::size_t>(v.stride);
    for (int y = -b; y < 0; ++y)
      std::memcpy(origin + static_cast<std::ptrdiff_t>(y) * v.stride - b,
                  origin + static_cast<std::ptrdiff_t>(reflect101(y, v.height)) * v.stride - b, row_bytes);
    for (int y = v.height; y < v.height + b; ++y)
      std::memcpy(origin + static_cast<std::ptrdiff_t>(y) * v.stride - b,
                  origin + static_cast<std::ptrdiff_t>(reflect101(y, v.height)) * v.stride - b, row_bytes);
  }
}

}  // namespace landsight
