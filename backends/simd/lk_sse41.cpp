// lk/sse41 — the lk kernels (simd/lk_driver.h) with SSE4.1: template, gradient sums, mismatch
// sums and pyrDown, bit-identical to lk/scalar (and so to cv::calcOpticalFlowPyrLK).
//
// The same algorithm as lk/avx2 (see lk_avx2.cpp for the lane layout and the exactness
// argument), with one 8-column group per 128-bit register: a window row is cut into 8-column
// groups (OpenCV's SIMD part) plus one zero-padded tail group; inside a group the int16 template
// and differences are stored permuted, columns (0,4,1,5,2,6,3,7), so that one pmaddwd gives
// OpenCV's column-pair sums. The mismatch sums are computed exactly in int32 and used when the
// scalar float chain provably performs only exact operations (every partial sum and pair sum
// an integer <= 2^24 in magnitude); otherwise the float chain is evaluated in the scalar order.
//
// Reads: unaligned loads of 8 bytes up to read_slack (16) bytes past the last byte used (the
// largest over-read is 14 bytes, the gradient block); columns beyond the window land in lanes
// whose template gradients are zero. The tail group is kept as int32 in natural column order
// (single products, one running sum per column). pyrDown: 8 pixels per step with an overlapping last step;
// narrower rows use the scalar loop; it writes only the pixels of the level.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "simd/lk_driver.h"
#include "simd/lk_x86_common.h"
#include "simd/pyr_down_rows.h"

namespace landsight::sse41 {
namespace {

using lk_driver::GradientBounds;
using lk_driver::Weights16;
using lk_x86::combine;
using lk_x86::mismatch_float;
using lk_x86::Ws;

constexpr int kReadSlack = 16;

// ---------------------------------------------------------------------------------------------
// Workspace layout: lk_x86_common.h, aligned to this backend's vectors.

// Derivative columns 0 .. 8*(ng+1) are read by the template (pairs (x, x+1) of the tail group).
constexpr int gradient_stride(int ng) { return 8 * (ng + 1) + 8; }

Ws carve(void* base, int win) { return lk_x86::carve<16>(base, win, gradient_stride(win / 8)); }

std::size_t workspace_bytes(int win) {
  return lk_x86::workspace_bytes<16>(win, gradient_stride(win / 8));
}

// ---------------------------------------------------------------------------------------------
// Small helpers.

using H = __m128i;

inline H load_u8x8(const std::uint8_t* p) {
  return _mm_cvtepu8_epi16(_mm_loadl_epi64(reinterpret_cast<const H*>(p)));
}
inline H load8(const std::int16_t* p) { return _mm_loadu_si128(reinterpret_cast<const H*>(p)); }
inline void store8(std::int16_t* p, H v) { _mm_storeu_si128(reinterpret_cast<H*>(p), v); }
inline H load4(const std::int32_t* p) { return _mm_load_si128(reinterpret_cast<const H*>(p)); }
inline void store4(std::int32_t* p, H v) { _mm_store_si128(reinterpret_cast<H*>(p), v); }

// The pmaddwd weight of a pair (first, second) of int16 lanes.
inline int pair_weight(std::int16_t first, std::int16_t second) {
  return static_cast<int>(static_cast<std::uint16_t>(first)) |
         static_cast<int>(static_cast<std::uint32_t>(static_cast<std::uint16_t>(second)) << 16);
}

// 8 columns as (pixel, right neighbour) int16 pairs: lo = columns 0..3, hi = columns 4..7.
struct Pairs8 {
  H lo, hi;
};
inline Pairs8 u8_pairs8(const std::uint8_t* p) {
  const H a = load_u8x8(p), b = load_u8x8(p + 1);
  return {_mm_unpacklo_epi16(a, b), _mm_unpackhi_epi16(a, b)};
}
inline Pairs8 i16_pairs8(const std::int16_t* p) {
  const H a = load8(p), b = load8(p + 1);
  return {_mm_unpacklo_epi16(a, b), _mm_unpackhi_epi16(a, b)};
}

// Bilinear sums (int32) of a top and a bottom row: r1 = columns 0..3, r2 = columns 4..7.
inline void bilinear(const Pairs8& t, const Pairs8& b, H w01, H w23, H& r1, H& r2) {
  r1 = _mm_add_epi32(_mm_madd_epi16(t.lo, w01), _mm_madd_epi16(b.lo, w23));
  r2 = _mm_add_epi32(_mm_madd_epi16(t.hi, w01), _mm_madd_epi16(b.hi, w23));
}

// Intensity x32: (sum + 2^8) >> 9 of both halves, interleaved to the permuted int16 order.
// (r2 + 2^8) << 7 has (r2 + 2^8) >> 9 in its high 16 bits (sums are < 2^22).
inline H value8(H r1, H r2) {
  const H d = _mm_set1_epi32(1 << 8);
  return _mm_blend_epi16(_mm_srai_epi32(_mm_add_epi32(r1, d), 9),
                         _mm_slli_epi32(_mm_add_epi32(r2, d), 7), 0xAA);
}
inline H value32(H r) { return _mm_srai_epi32(_mm_add_epi32(r, _mm_set1_epi32(1 << 8)), 9); }
// Gradient: (sum + 2^13) >> 14 (kept as int32 in r1/r2), interleaved to the permuted order.
inline H gradient32(H r) { return _mm_srai_epi32(_mm_add_epi32(r, _mm_set1_epi32(1 << 13)), 14); }
inline H gradient8(H& r1, H& r2) {
  r1 = gradient32(r1);
  r2 = gradient32(r2);
  return _mm_blend_epi16(r1, _mm_slli_epi32(r2, 16), 0xAA);
}

// OpenCV's final combination of the four lanes and the tail: tail + ((l0 + l2) + (l1 + l3)).
// ---------------------------------------------------------------------------------------------
// Template.

// The Scharr derivatives of the (win+1)^2 block, 8 columns at a time, sliding down the patch
// rows: with D_r = r[u+2] - r[u] and S_r = 3 (r[u] + r[u+2]) + 10 r[u+1] for patch row r,
// gx(v) = 3 (D_v + D_{v+2}) + 10 D_{v+1} and gy(v) = S_{v+2} - S_v (the separable filter of
// the scalar kernel, the same integers).
void gradient_block(const std::uint8_t* ip, std::ptrdiff_t is, GradientBounds valid, const Ws& s) {
  const int n1 = s.win + 1;
  const bool all_columns = valid.u0 == 0 && valid.u1 >= n1;
  const H three = _mm_set1_epi16(3), ten = _mm_set1_epi16(10), zero = _mm_setzero_si128();
  for (int u = 0; u < s.gs; u += 8) {
    H keep = _mm_set1_epi16(-1);
    if (!all_columns) {
      const H idx = _mm_add_epi16(_mm_set1_epi16(static_cast<short>(u)), _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7));
      keep = _mm_and_si128(_mm_cmpgt_epi16(idx, _mm_set1_epi16(static_cast<short>(valid.u0 - 1))),
                           _mm_cmpgt_epi16(_mm_set1_epi16(static_cast<short>(valid.u1)), idx));
    }
    H d0 = zero, d1 = zero, s0 = zero, s1 = zero;
    for (int r = 0; r < n1 + 2; ++r) {
      const std::uint8_t* row = ip + static_cast<std::ptrdiff_t>(r) * is + u;
      const H c0 = load_u8x8(row), c1 = load_u8x8(row + 1), c2 = load_u8x8(row + 2);
      const H d2 = _mm_sub_epi16(c2, c0);
      const H s2 = _mm_add_epi16(_mm_mullo_epi16(_mm_add_epi16(c0, c2), three), _mm_mullo_epi16(c1, ten));
      if (r >= 2) {
        const int v = r - 2;
        std::int16_t* bx = s.bx + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        std::int16_t* by = s.by + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        if (v < valid.v0 || v >= valid.v1) {
          store8(bx, zero);
          store8(by, zero);
        } else {
          const H gx = _mm_add_epi16(_mm_mullo_epi16(_mm_add_epi16(d0, d2), three), _mm_mullo_epi16(d1, ten));
          const H gy = _mm_sub_epi16(s2, s0);
          store8(bx, _mm_and_si128(gx, keep));
          store8(by, _mm_and_si128(gy, keep));
        }
      }
      d0 = d1, d1 = d2, s0 = s1, s1 = s2;
    }
  }
}

inline void add_blocks(__m128& l11, __m128& l12, __m128& l22, __m128 fx, __m128 fy) {
  l22 = _mm_add_ps(l22, _mm_mul_ps(fy, fy));
  l12 = _mm_add_ps(l12, _mm_mul_ps(fx, fy));
  l11 = _mm_add_ps(l11, _mm_mul_ps(fx, fx));
}

constexpr int kMaxGroups = 101 / 8;  // window <= 101

void prepare(const std::uint8_t* ip, std::ptrdiff_t is, int win, GradientBounds valid, Weights16 w,
             void* wsp, float* sums) {
  const Ws s = carve(wsp, win);
  gradient_block(ip, is, valid, s);
  const H h01 = _mm_set1_epi32(pair_weight(w.w00, w.w01));
  const H h23 = _mm_set1_epi32(pair_weight(w.w10, w.w11));
  const H mask0 = _mm_cmpgt_epi32(_mm_set1_epi32(s.tw), _mm_setr_epi32(0, 1, 2, 3));
  const H mask1 = _mm_cmpgt_epi32(_mm_set1_epi32(s.tw), _mm_setr_epi32(4, 5, 6, 7));
  const H low0 = _mm_and_si128(mask0, _mm_set1_epi32(0xFFFF)), low1 = _mm_and_si128(mask1, _mm_set1_epi32(0xFFFF));
  // Rows carried from one template row to the next (the bottom row becomes the top row); slot
  // ng is the tail.
  Pairs8 ti[kMaxGroups + 1], tx[kMaxGroups + 1], ty[kMaxGroups + 1];
  const std::uint8_t* i0 = ip + is + 1;  // template row y: patch rows y+1, y+2 from column 1
  for (int g = 0; g <= s.ng; ++g) {
    ti[g] = u8_pairs8(i0 + 8 * g);
    tx[g] = i16_pairs8(s.bx + 8 * g);
    ty[g] = i16_pairs8(s.by + 8 * g);
  }
  __m128 l11 = _mm_setzero_ps(), l12 = _mm_setzero_ps(), l22 = _mm_setzero_ps();
  float t11 = 0, t12 = 0, t22 = 0;
  for (int y = 0; y < win; ++y) {
    const std::uint8_t* i1 = ip + static_cast<std::ptrdiff_t>(y + 2) * is + 1;
    const std::int16_t* gx1 = s.bx + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    const std::int16_t* gy1 = s.by + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    std::int16_t* iv = s.iv + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgx = s.tgx + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgy = s.tgy + static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int g = 0; g <= s.ng; ++g) {
      const int x = 8 * g;
      H r1, r2, x1, x2, y1, y2;
      const Pairs8 bi = u8_pairs8(i1 + x), bx = i16_pairs8(gx1 + x), by = i16_pairs8(gy1 + x);
      bilinear(ti[g], bi, h01, h23, r1, r2);
      bilinear(tx[g], bx, h01, h23, x1, x2);
      bilinear(ty[g], by, h01, h23, y1, y2);
      ti[g] = bi, tx[g] = bx, ty[g] = by;
      if (g < s.ng) {
        store8(iv + x, value8(r1, r2));
        store8(tgx + x, gradient8(x1, x2));
        store8(tgy + x, gradient8(y1, y2));
        // Columns x..x+3, then x+4..x+7: the scalar order of the lanes.
        add_blocks(l11, l12, l22, _mm_cvtepi32_ps(x1), _mm_cvtepi32_ps(y1));
        add_blocks(l11, l12, l22, _mm_cvtepi32_ps(x2), _mm_cvtepi32_ps(y2));
        continue;
      }
      // The tail: natural column order, zero beyond tw.
      x1 = gradient32(x1), x2 = gradient32(x2), y1 = gradient32(y1), y2 = gradient32(y2);
      std::int32_t* ti32 = s.tiv + 8 * y;
      std::int32_t* tx32 = s.tgx32 + 8 * y;
      std::int32_t* ty32 = s.tgy32 + 8 * y;
      store4(ti32, _mm_and_si128(value32(r1), mask0));
      store4(ti32 + 4, _mm_and_si128(value32(r2), mask1));
      store4(tx32, _mm_and_si128(x1, low0));
      store4(tx32 + 4, _mm_and_si128(x2, low1));
      store4(ty32, _mm_and_si128(y1, low0));
      store4(ty32 + 4, _mm_and_si128(y2, low1));
      // Row-major in float: the products are exact (|g| <= 4080), the sums are not.
      const __m128 fx1 = _mm_cvtepi32_ps(x1), fx2 = _mm_cvtepi32_ps(x2);
      const __m128 fy1 = _mm_cvtepi32_ps(y1), fy2 = _mm_cvtepi32_ps(y2);
      alignas(16) float p11[8], p12[8], p22[8];
      _mm_store_ps(p11, _mm_mul_ps(fx1, fx1));
      _mm_store_ps(p11 + 4, _mm_mul_ps(fx2, fx2));
      _mm_store_ps(p12, _mm_mul_ps(fx1, fy1));
      _mm_store_ps(p12 + 4, _mm_mul_ps(fx2, fy2));
      _mm_store_ps(p22, _mm_mul_ps(fy1, fy1));
      _mm_store_ps(p22 + 4, _mm_mul_ps(fy2, fy2));
      for (int c = 0; c < s.tw; ++c) {
        t11 += p11[c];
        t12 += p12[c];
        t22 += p22[c];
      }
    }
  }
  sums[0] = combine(l11, t11);
  sums[1] = combine(l12, t12);
  sums[2] = combine(l22, t22);
}

// ---------------------------------------------------------------------------------------------
// Mismatch.

inline std::int64_t lanes_sum(H v) {
  alignas(16) std::int32_t a[4];
  _mm_store_si128(reinterpret_cast<H*>(a), v);
  return static_cast<std::int64_t>(a[0]) + a[1] + a[2] + a[3];
}

// The exactness bound of the group lanes (see lk_avx2.cpp): every running sum must stay in
// [-2^L, 2^L), 2^L = 2^24 / P, P the power of two >= max(ng, 2); the accumulators start at 2^L
// and no bit >= L+1 may ever be set.
int group_bound_bits(int ng) {
  int p = 2, l = 23;
  while (p < ng) p *= 2, --l;
  return l;
}

void mismatch(const std::uint8_t* jp, std::ptrdiff_t js, int win, Weights16 w, void* wsp, float* b) {
  const Ws s = carve(wsp, win);
  const H h01 = _mm_set1_epi32(pair_weight(w.w00, w.w01));
  const H h23 = _mm_set1_epi32(pair_weight(w.w10, w.w11));
  const int l = group_bound_bits(s.ng);
  const H bias = _mm_set1_epi32(1 << l);
  H sum_x = _mm_setzero_si128(), sum_y = sum_x;  // per lane totals over the groups (biased)
  H bits = _mm_setzero_si128();                 // OR of every biased running sum
  for (int g = 0; g < s.ng; ++g) {
    const int x = 8 * g;
    H ax = bias, ay = bias, ox = _mm_setzero_si128(), oy = ox;
    Pairs8 top = u8_pairs8(jp + x);
    for (int y = 0; y < win; ++y) {
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts + x;
      const Pairs8 bot = u8_pairs8(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      H r1, r2;
      bilinear(top, bot, h01, h23, r1, r2);
      top = bot;
      const H d = _mm_sub_epi16(value8(r1, r2), load8(s.iv + o));
      store8(s.diff + o, d);
      ax = _mm_add_epi32(ax, _mm_madd_epi16(d, load8(s.tgx + o)));
      ay = _mm_add_epi32(ay, _mm_madd_epi16(d, load8(s.tgy + o)));
      ox = _mm_or_si128(ox, ax);
      oy = _mm_or_si128(oy, ay);
    }
    sum_x = _mm_add_epi32(sum_x, _mm_sub_epi32(ax, bias));
    sum_y = _mm_add_epi32(sum_y, _mm_sub_epi32(ay, bias));
    bits = _mm_or_si128(bits, _mm_or_si128(ox, oy));
  }
  // The tail: single products per column (int32), one running sum per column, |.|'s maximum.
  H vx0 = _mm_setzero_si128(), vx1 = vx0, vy0 = vx0, vy1 = vx0;
  H nx0 = vx0, nx1 = vx0, ny0 = vx0, ny1 = vx0;
  {
    const int x = 8 * s.ng;
    Pairs8 top = u8_pairs8(jp + x);
    for (int y = 0; y < win; ++y) {
      const Pairs8 bot = u8_pairs8(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      H r1, r2;
      bilinear(top, bot, h01, h23, r1, r2);
      top = bot;
      std::int32_t* td = s.tdiff + 8 * y;
      const std::int32_t* tx = s.tgx32 + 8 * y;
      const std::int32_t* ty = s.tgy32 + 8 * y;
      const H d0 = _mm_sub_epi32(value32(r1), load4(s.tiv + 8 * y));
      const H d1 = _mm_sub_epi32(value32(r2), load4(s.tiv + 8 * y + 4));
      store4(td, d0);
      store4(td + 4, d1);
      // d fits int16, so as int16 pairs it is (d, sign); the gradients are (g, 0): one product.
      vx0 = _mm_add_epi32(vx0, _mm_madd_epi16(d0, load4(tx)));
      vx1 = _mm_add_epi32(vx1, _mm_madd_epi16(d1, load4(tx + 4)));
      vy0 = _mm_add_epi32(vy0, _mm_madd_epi16(d0, load4(ty)));
      vy1 = _mm_add_epi32(vy1, _mm_madd_epi16(d1, load4(ty + 4)));
      nx0 = _mm_max_epi32(nx0, _mm_abs_epi32(vx0));
      nx1 = _mm_max_epi32(nx1, _mm_abs_epi32(vx1));
      ny0 = _mm_max_epi32(ny0, _mm_abs_epi32(vy0));
      ny1 = _mm_max_epi32(ny1, _mm_abs_epi32(vy1));
    }
  }
  // Tail chain: exact when sum_c M_c <= 2^24 and 2 max_c M_c <= 2^24 (see lk_avx2.cpp).
  const H half = _mm_set1_epi32(1 << 23);
  const H tail_big = _mm_or_si128(_mm_or_si128(_mm_cmpgt_epi32(nx0, half), _mm_cmpgt_epi32(nx1, half)),
                                  _mm_or_si128(_mm_cmpgt_epi32(ny0, half), _mm_cmpgt_epi32(ny1, half)));
  const H group_big = _mm_srli_epi32(bits, l + 1);
  const bool exact = _mm_testz_si128(tail_big, tail_big) != 0 && _mm_testz_si128(group_big, group_big) != 0 &&
                     lanes_sum(_mm_add_epi32(nx0, nx1)) <= (1 << 24) &&
                     lanes_sum(_mm_add_epi32(ny0, ny1)) <= (1 << 24);
  if (!exact) {
    mismatch_float(s, b);
    return;
  }
  b[0] = combine(_mm_cvtepi32_ps(sum_x), static_cast<float>(lanes_sum(_mm_add_epi32(vx0, vx1))));
  b[1] = combine(_mm_cvtepi32_ps(sum_y), static_cast<float>(lanes_sum(_mm_add_epi32(vy0, vy1))));
}

// ---------------------------------------------------------------------------------------------
// pyrDown.

// Vertical [1 4 6 4 1] of 8 columns from x.
inline void vertical8(const std::uint8_t* const* r, int x, std::uint16_t* t) {
  const H a = load_u8x8(r[0] + x), b = load_u8x8(r[1] + x), c = load_u8x8(r[2] + x);
  const H d = load_u8x8(r[3] + x), e = load_u8x8(r[4] + x);
  const H s = _mm_add_epi16(_mm_add_epi16(a, e), _mm_add_epi16(_mm_slli_epi16(_mm_add_epi16(b, d), 2),
                                                               _mm_mullo_epi16(c, _mm_set1_epi16(6))));
  _mm_storeu_si128(reinterpret_cast<H*>(t + x), s);
}

// Horizontal [1 4 6 4 1] at even columns: outputs ox..ox+7 from the sums t (t[-2..] valid).
inline void horizontal8(const std::uint16_t* t, int ox, std::uint8_t* out) {
  const H k14 = _mm_set1_epi32(1 | (4 << 16)), k64 = _mm_set1_epi32(6 | (4 << 16));
  const H k10 = _mm_set1_epi32(1), round = _mm_set1_epi32(128);
  H s[2];
  for (int h = 0; h < 2; ++h) {
    const std::uint16_t* p = t + 2 * (ox + 4 * h);
    const H m = _mm_loadu_si128(reinterpret_cast<const H*>(p - 2));  // (t[2x-2], t[2x-1])
    const H c = _mm_loadu_si128(reinterpret_cast<const H*>(p));      // (t[2x], t[2x+1])
    const H n = _mm_loadu_si128(reinterpret_cast<const H*>(p + 2));  // (t[2x+2], -)
    const H sum = _mm_add_epi32(_mm_add_epi32(_mm_madd_epi16(m, k14), _mm_madd_epi16(c, k64)),
                                _mm_add_epi32(_mm_madd_epi16(n, k10), round));
    s[h] = _mm_srli_epi32(sum, 8);
  }
  const H p16 = _mm_packus_epi32(s[0], s[1]);
  _mm_storel_epi64(reinterpret_cast<H*>(out + ox), _mm_packus_epi16(p16, p16));
}

void pyr_down(const std::uint8_t* src, std::ptrdiff_t ss, int w, int h, std::uint8_t* dst,
              std::ptrdiff_t ds, std::uint16_t* tmp) {
  simd_pyr::pyr_down_rows<8>(src, ss, w, h, dst, ds, tmp, vertical8, horizontal8);
}

constexpr lk_driver::LkKernels kKernels = {"sse41",   kReadSlack, &workspace_bytes,
                                           &prepare,  &mismatch,  &pyr_down};

}  // namespace

const lk_driver::LkKernels* lk_kernels() { return &kKernels; }

}  // namespace landsight::sse41
