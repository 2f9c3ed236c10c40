// The row loop of OpenCV's pyrDown ([1 4 6 4 1]^2 / 256, reflect-101 borders) that every SIMD lk
// backend shares: the backend supplies two kernels of `Width` columns, `vertical` (five source
// rows -> 16-bit column sums into t[x..x+Width)) and `horizontal` (t -> Width output pixels from
// ox). Rows narrower than Width are done here in scalar; a row's last partial block is redone as
// the full block that ends at the row's end (overlapping stores of the same values).
#pragma once

#include <cstddef>
#include <cstdint>

namespace landsight::simd_pyr {

// Reflect-101 index into [0, n), as OpenCV's BORDER_REFLECT_101.
inline int reflect(int p, int n) {
  if (n == 1) return 0;
  while (p < 0 || p >= n) p = p < 0 ? -p : 2 * n - 2 - p;
  return p;
}

// tmp holds w + 4 (+ Width of read slack) 16-bit values.
template <int Width, class Vertical, class Horizontal>
void pyr_down_rows(const std::uint8_t* src, std::ptrdiff_t ss, int w, int h, std::uint8_t* dst,
                   std::ptrdiff_t ds, std::uint16_t* tmp, Vertical vertical, Horizontal horizontal) {
  const int ow = (w + 1) / 2, oh = (h + 1) / 2;
  std::uint16_t* t = tmp + 2;  // t[-2..w+1] valid; up to 2 more values are read, not used
  for (int y = 0; y < oh; ++y) {
    const std::uint8_t* r[5];
    for (int i = 0; i < 5; ++i) r[i] = src + static_cast<std::ptrdiff_t>(reflect(2 * y - 2 + i, h)) * ss;
    int x = 0;
    if (w >= Width) {
      for (; x + Width <= w; x += Width) vertical(r, x, t);
      if (x < w) vertical(r, w - Width, t);
    } else {
      for (; x < w; ++x)
        t[x] = static_cast<std::uint16_t>(r[0][x] + r[4][x] + 4 * (r[1][x] + r[3][x]) + 6 * r[2][x]);
    }
    t[-2] = t[reflect(-2, w)];
    t[-1] = t[reflect(-1, w)];
    t[w] = t[reflect(w, w)];
    t[w + 1] = t[reflect(w + 1, w)];
    std::uint8_t* d = dst + static_cast<std::ptrdiff_t>(y) * ds;
    int ox = 0;
    if (ow >= Width) {
      for (; ox + Width <= ow; ox += Width) horizontal(t, ox, d);
      if (ox < ow) horizontal(t, ow - Width, d);
    } else {
      for (; ox < ow; ++ox) {
        const std::uint16_t* p = t + 2 * ox;
        const std::uint32_t sum = static_cast<std::uint32_t>(p[-2]) + p[2] +
                                  4u * (static_cast<std::uint32_t>(p[-1]) + p[1]) + 6u * p[0];
        d[ox] = static_cast<std::uint8_t>((sum + 128u) >> 8);
      }
    }
  }
}

}  // namespace landsight::simd_pyr
