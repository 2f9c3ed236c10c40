// lk/avx2 — the lk kernels (simd/lk_driver.h) with AVX2: template, gradient sums, mismatch sums
// and pyrDown, bit-identical to lk/scalar (and so to cv::calcOpticalFlowPyrLK).
//
// Lanes: a window row is cut into 8-column groups (the w8 = 8*floor(win/8) columns OpenCV
// treats with SIMD) plus one tail group (the tw = win - w8 < 8 last columns, zero-padded). Two
// groups share a 256-bit register (group g in the low 128 bits, g+1 in the high), a last odd
// group uses a 128-bit one. Inside a group the int16 template and differences are stored
// permuted, columns (0,4,1,5,2,6,3,7), so that one pmaddwd gives OpenCV's column-pair sums
// d[k]*g[k] + d[k+4]*g[k+4] in lane k (the unpack/madd/blend sequence produces that order
// directly). The tail group is one 256-bit register of int32 in natural column order (single
// products, needed by its exactness check). Bilinear interpolation is pmaddwd on (pixel, right
// neighbour) pairs with (w00, w01) and (w10, w11), exactly the integers of the scalar kernels.
// Rows are walked top to bottom with the bottom row's pairs kept as the next top row, and the
// Scharr block slides down the patch the same way, so every source row is widened once.
//
// Float sums and exactness. The gradient matrix is summed in float in the scalar order (lanes
// of 4 columns, then the tail row-major), with the same float operations, so it rounds alike.
// The mismatch sums, which every iteration needs, are first computed exactly in int32: the
// float chain of the scalar order (lane k: pair sums added group after group, row after row;
// tail: single products row-major) performs only exact operations as long as every pair sum
// and every partial sum is an integer of magnitude <= 2^24. With A_g(y) the int32 running sum of
// group g's pair sums through row y, every partial sum of lane k's chain is a sum of one A_g per
// group, and every pair sum is A_g(y) - A_g(y-1); so with M_g = max over y of |A_g(y)|, the
// chain is exact when sum_g M_g <= 2^24 and 2 max_g M_g <= 2^24; then the float sum equals the
// integer sum. The groups use the cheaper sufficient form "every |A_g| < 2^24 / P" (P the power
// of two >= max(ng, 2)), tested with one OR per row on biased accumulators; the tail is checked
// with one running sum per column and sum_c M_c. When the check fails (about 3% of iterations
// on real frames: large residuals in the first iterations), the float chains are evaluated in
// the scalar order from the stored differences.
//
// Reads: patches are read with unaligned loads of 8 or 16 bytes up to read_slack (32) bytes
// past the last byte used (22 at most, the gradient block); the driver guarantees they exist.
// Columns beyond the window carry garbage into lanes whose template gradients are zero
// (masked), so they add nothing.
// pyrDown: 16 pixels per step with an overlapping last step; rows narrower than a step are
// done by the scalar loop. It writes only the pixels of the level.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "simd/lk_driver.h"
#include "simd/lk_x86_common.h"
#include "simd/pyr_down_rows.h"

namespace landsight::avx2 {
namespace {

using lk_driver::GradientBounds;
using lk_driver::Weights16;
using lk_x86::combine;
using lk_x86::mismatch_float;
using lk_x86::Ws;

constexpr int kReadSlack = 32;

// ---------------------------------------------------------------------------------------------
// Workspace layout: lk_x86_common.h, aligned to this backend's vectors.

// Derivative columns 0 .. 8*(ng+1) are read by the template (pairs (x, x+1) of the tail group).
constexpr int gradient_stride(int ng) { return 16 * ((8 * (ng + 1) + 1 + 15) / 16); }

Ws carve(void* base, int win) { return lk_x86::carve<32>(base, win, gradient_stride(win / 8)); }

std::size_t workspace_bytes(int win) {
  return lk_x86::workspace_bytes<32>(win, gradient_stride(win / 8));
}

// ---------------------------------------------------------------------------------------------
// Small helpers.

using V = __m256i;
using H = __m128i;

inline V load_u8x16(const std::uint8_t* p) {
  return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const H*>(p)));
}
inline H load_u8x8(const std::uint8_t* p) {
  return _mm_cvtepu8_epi16(_mm_loadl_epi64(reinterpret_cast<const H*>(p)));
}
inline V load16(const std::int16_t* p) { return _mm256_loadu_si256(reinterpret_cast<const V*>(p)); }
inline H load8(const std::int16_t* p) { return _mm_loadu_si128(reinterpret_cast<const H*>(p)); }
inline void store16(std::int16_t* p, V v) { _mm256_storeu_si256(reinterpret_cast<V*>(p), v); }
inline void store8(std::int16_t* p, H v) { _mm_storeu_si128(reinterpret_cast<H*>(p), v); }
inline V load32(const std::int32_t* p) { return _mm256_load_si256(reinterpret_cast<const V*>(p)); }
inline void store32(std::int32_t* p, V v) { _mm256_store_si256(reinterpret_cast<V*>(p), v); }

// The pmaddwd weight of a pair (first, second) of int16 lanes.
inline int pair_weight(std::int16_t first, std::int16_t second) {
  return static_cast<int>(static_cast<std::uint16_t>(first)) |
         static_cast<int>(static_cast<std::uint32_t>(static_cast<std::uint16_t>(second)) << 16);
}

// Rows as (pixel, right neighbour) int16 pairs, for pmaddwd with a pair of weights.
struct Pairs16 {  // 16 columns: lo = columns 0..3 | 8..11, hi = columns 4..7 | 12..15
  V lo, hi;
};
struct Pairs8 {  // 8 columns: lo = columns 0..3, hi = columns 4..7
  H lo, hi;
};
inline Pairs16 u8_pairs16(const std::uint8_t* p) {
  const V a = load_u8x16(p), b = load_u8x16(p + 1);
  return {_mm256_unpacklo_epi16(a, b), _mm256_unpackhi_epi16(a, b)};
}
inline Pairs8 u8_pairs8(const std::uint8_t* p) {
  const H a = load_u8x8(p), b = load_u8x8(p + 1);
  return {_mm_unpacklo_epi16(a, b), _mm_unpackhi_epi16(a, b)};
}
inline Pairs16 i16_pairs16(const std::int16_t* p) {
  const V a = load16(p), b = load16(p + 1);
  return {_mm256_unpacklo_epi16(a, b), _mm256_unpackhi_epi16(a, b)};
}
inline Pairs8 i16_pairs8(const std::int16_t* p) {
  const H a = load8(p), b = load8(p + 1);
  return {_mm_unpacklo_epi16(a, b), _mm_unpackhi_epi16(a, b)};
}
// 8 columns in natural order, one ymm: columns 0..3 | 4..7.
inline V u8_pairs_tail(const std::uint8_t* p) {
  const H a = _mm_loadl_epi64(reinterpret_cast<const H*>(p));
  const H b = _mm_loadl_epi64(reinterpret_cast<const H*>(p + 1));
  return _mm256_cvtepu8_epi16(_mm_unpacklo_epi8(a, b));
}
inline V i16_pairs_tail(const std::int16_t* p) {
  const H a = load8(p), b = load8(p + 1);
  return _mm256_set_m128i(_mm_unpackhi_epi16(a, b), _mm_unpacklo_epi16(a, b));
}

// Bilinear sums (int32) of a top and a bottom row: r1/r2 as the Pairs halves.
inline void bilinear(const Pairs16& t, const Pairs16& b, V w01, V w23, V& r1, V& r2) {
  r1 = _mm256_add_epi32(_mm256_madd_epi16(t.lo, w01), _mm256_madd_epi16(b.lo, w23));
  r2 = _mm256_add_epi32(_mm256_madd_epi16(t.hi, w01), _mm256_madd_epi16(b.hi, w23));
}
inline void bilinear(const Pairs8& t, const Pairs8& b, H w01, H w23, H& r1, H& r2) {
  r1 = _mm_add_epi32(_mm_madd_epi16(t.lo, w01), _mm_madd_epi16(b.lo, w23));
  r2 = _mm_add_epi32(_mm_madd_epi16(t.hi, w01), _mm_madd_epi16(b.hi, w23));
}
inline V bilinear(V t, V b, V w01, V w23) {
  return _mm256_add_epi32(_mm256_madd_epi16(t, w01), _mm256_madd_epi16(b, w23));
}

// Intensity x32: (sum + 2^8) >> 9 of both halves, interleaved to the permuted int16 order.
// (r2 + 2^8) << 7 has (r2 + 2^8) >> 9 in its high 16 bits (sums are < 2^22).
inline V value16(V r1, V r2) {
  const V d = _mm256_set1_epi32(1 << 8);
  return _mm256_blend_epi16(_mm256_srai_epi32(_mm256_add_epi32(r1, d), 9),
                            _mm256_slli_epi32(_mm256_add_epi32(r2, d), 7), 0xAA);
}
inline H value8(H r1, H r2) {
  const H d = _mm_set1_epi32(1 << 8);
  return _mm_blend_epi16(_mm_srai_epi32(_mm_add_epi32(r1, d), 9),
                         _mm_slli_epi32(_mm_add_epi32(r2, d), 7), 0xAA);
}
inline V value32(V r) { return _mm256_srai_epi32(_mm256_add_epi32(r, _mm256_set1_epi32(1 << 8)), 9); }
// Gradient: (sum + 2^13) >> 14 (kept as int32 in r1/r2), interleaved to the permuted order.
inline V gradient16(V& r1, V& r2) {
  const V d = _mm256_set1_epi32(1 << 13);
  r1 = _mm256_srai_epi32(_mm256_add_epi32(r1, d), 14);
  r2 = _mm256_srai_epi32(_mm256_add_epi32(r2, d), 14);
  return _mm256_blend_epi16(r1, _mm256_slli_epi32(r2, 16), 0xAA);
}
inline H gradient8(H& r1, H& r2) {
  const H d = _mm_set1_epi32(1 << 13);
  r1 = _mm_srai_epi32(_mm_add_epi32(r1, d), 14);
  r2 = _mm_srai_epi32(_mm_add_epi32(r2, d), 14);
  return _mm_blend_epi16(r1, _mm_slli_epi32(r2, 16), 0xAA);
}
inline V gradient32(V r) { return _mm256_srai_epi32(_mm256_add_epi32(r, _mm256_set1_epi32(1 << 13)), 14); }

// OpenCV's final combination of the four lanes and the tail: tail + ((l0 + l2) + (l1 + l3)).
// ---------------------------------------------------------------------------------------------
// Template.

// The Scharr derivatives of the (win+1)^2 block, 16 columns at a time, sliding down the patch
// rows: with D_r = r[u+2] - r[u] and S_r = 3 (r[u] + r[u+2]) + 10 r[u+1] for patch row r,
// gx(v) = 3 (D_v + D_{v+2}) + 10 D_{v+1} and gy(v) = S_{v+2} - S_v (the separable filter of
// the scalar kernel, the same integers).
void gradient_block(const std::uint8_t* ip, std::ptrdiff_t is, GradientBounds valid, const Ws& s) {
  const int n1 = s.win + 1;
  const bool all_columns = valid.u0 == 0 && valid.u1 >= n1;
  const V three = _mm256_set1_epi16(3), ten = _mm256_set1_epi16(10), zero = _mm256_setzero_si256();
  for (int u = 0; u < s.gs; u += 16) {
    V keep = _mm256_set1_epi16(-1);
    if (!all_columns) {
      const V idx = _mm256_add_epi16(_mm256_set1_epi16(static_cast<short>(u)),
                                     _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
      keep = _mm256_and_si256(_mm256_cmpgt_epi16(idx, _mm256_set1_epi16(static_cast<short>(valid.u0 - 1))),
                              _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<short>(valid.u1)), idx));
    }
    V d0 = zero, d1 = zero, s0 = zero, s1 = zero;
    for (int r = 0; r < n1 + 2; ++r) {
      const std::uint8_t* row = ip + static_cast<std::ptrdiff_t>(r) * is + u;
      const V c0 = load_u8x16(row), c1 = load_u8x16(row + 1), c2 = load_u8x16(row + 2);
      const V d2 = _mm256_sub_epi16(c2, c0);
      const V s2 = _mm256_add_epi16(_mm256_mullo_epi16(_mm256_add_epi16(c0, c2), three),
                                    _mm256_mullo_epi16(c1, ten));
      if (r >= 2) {
        const int v = r - 2;
        std::int16_t* bx = s.bx + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        std::int16_t* by = s.by + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        if (v < valid.v0 || v >= valid.v1) {
          store16(bx, zero);
          store16(by, zero);
        } else {
          const V gx = _mm256_add_epi16(_mm256_mullo_epi16(_mm256_add_epi16(d0, d2), three),
                                        _mm256_mullo_epi16(d1, ten));
          const V gy = _mm256_sub_epi16(s2, s0);
          store16(bx, _mm256_and_si256(gx, keep));
          store16(by, _mm256_and_si256(gy, keep));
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
  const V w01 = _mm256_set1_epi32(pair_weight(w.w00, w.w01));
  const V w23 = _mm256_set1_epi32(pair_weight(w.w10, w.w11));
  const H h01 = _mm256_castsi256_si128(w01), h23 = _mm256_castsi256_si128(w23);
  const V tmask = _mm256_cmpgt_epi32(_mm256_set1_epi32(s.tw), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  const V low16 = _mm256_and_si256(tmask, _mm256_set1_epi32(0xFFFF));
  const int pairs = s.ng / 2;
  const bool odd = (s.ng & 1) != 0;
  const int xo = 16 * pairs, xt = 8 * s.ng;  // columns of the odd group and of the tail
  // Rows carried from one template row to the next (the bottom row becomes the top row).
  Pairs16 ti[kMaxGroups / 2 + 1], tx[kMaxGroups / 2 + 1], ty[kMaxGroups / 2 + 1];
  Pairs8 oi{}, ox{}, oy{};
  const std::uint8_t* i0 = ip + is + 1;  // template row y: patch rows y+1, y+2 from column 1
  for (int p = 0; p < pairs; ++p) {
    ti[p] = u8_pairs16(i0 + 16 * p);
    tx[p] = i16_pairs16(s.bx + 16 * p);
    ty[p] = i16_pairs16(s.by + 16 * p);
  }
  if (odd) {
    oi = u8_pairs8(i0 + xo);
    ox = i16_pairs8(s.bx + xo);
    oy = i16_pairs8(s.by + xo);
  }
  V tti = u8_pairs_tail(i0 + xt), ttx = i16_pairs_tail(s.bx + xt), tty = i16_pairs_tail(s.by + xt);
  __m128 l11 = _mm_setzero_ps(), l12 = _mm_setzero_ps(), l22 = _mm_setzero_ps();
  float t11 = 0, t12 = 0, t22 = 0;
  for (int y = 0; y < win; ++y) {
    const std::uint8_t* i1 = ip + static_cast<std::ptrdiff_t>(y + 2) * is + 1;
    const std::int16_t* gx1 = s.bx + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    const std::int16_t* gy1 = s.by + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    std::int16_t* iv = s.iv + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgx = s.tgx + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgy = s.tgy + static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int p = 0; p < pairs; ++p) {
      const int x = 16 * p;
      V r1, r2, x1, x2, y1, y2;
      const Pairs16 bi = u8_pairs16(i1 + x), bx = i16_pairs16(gx1 + x), by = i16_pairs16(gy1 + x);
      bilinear(ti[p], bi, w01, w23, r1, r2);
      bilinear(tx[p], bx, w01, w23, x1, x2);
      bilinear(ty[p], by, w01, w23, y1, y2);
      ti[p] = bi, tx[p] = bx, ty[p] = by;
      store16(iv + x, value16(r1, r2));
      store16(tgx + x, gradient16(x1, x2));
      store16(tgy + x, gradient16(y1, y2));
      // Columns x..x+3, x+4..x+7 (low halves), then x+8..x+11, x+12..x+15 (high halves).
      const __m256 fx1 = _mm256_cvtepi32_ps(x1), fx2 = _mm256_cvtepi32_ps(x2);
      const __m256 fy1 = _mm256_cvtepi32_ps(y1), fy2 = _mm256_cvtepi32_ps(y2);
      add_blocks(l11, l12, l22, _mm256_castps256_ps128(fx1), _mm256_castps256_ps128(fy1));
      add_blocks(l11, l12, l22, _mm256_castps256_ps128(fx2), _mm256_castps256_ps128(fy2));
      add_blocks(l11, l12, l22, _mm256_extractf128_ps(fx1, 1), _mm256_extractf128_ps(fy1, 1));
      add_blocks(l11, l12, l22, _mm256_extractf128_ps(fx2, 1), _mm256_extractf128_ps(fy2, 1));
    }
    if (odd) {
      H r1, r2, x1, x2, y1, y2;
      const Pairs8 bi = u8_pairs8(i1 + xo), bx = i16_pairs8(gx1 + xo), by = i16_pairs8(gy1 + xo);
      bilinear(oi, bi, h01, h23, r1, r2);
      bilinear(ox, bx, h01, h23, x1, x2);
      bilinear(oy, by, h01, h23, y1, y2);
      oi = bi, ox = bx, oy = by;
      store8(iv + xo, value8(r1, r2));
      store8(tgx + xo, gradient8(x1, x2));
      store8(tgy + xo, gradient8(y1, y2));
      add_blocks(l11, l12, l22, _mm_cvtepi32_ps(x1), _mm_cvtepi32_ps(y1));
      add_blocks(l11, l12, l22, _mm_cvtepi32_ps(x2), _mm_cvtepi32_ps(y2));
    }
    {  // The tail: natural column order, zero beyond tw.
      const V bi = u8_pairs_tail(i1 + xt), bx = i16_pairs_tail(gx1 + xt), by = i16_pairs_tail(gy1 + xt);
      const V vi = value32(bilinear(tti, bi, w01, w23));
      const V vx = gradient32(bilinear(ttx, bx, w01, w23));
      const V vy = gradient32(bilinear(tty, by, w01, w23));
      tti = bi, ttx = bx, tty = by;
      store32(s.tiv + 8 * y, _mm256_and_si256(vi, tmask));
      store32(s.tgx32 + 8 * y, _mm256_and_si256(vx, low16));
      store32(s.tgy32 + 8 * y, _mm256_and_si256(vy, low16));
      // Row-major in float: the products are exact (|g| <= 4080), the sums are not.
      const __m256 fx = _mm256_cvtepi32_ps(vx), fy = _mm256_cvtepi32_ps(vy);
      alignas(32) float p11[8], p12[8], p22[8];
      _mm256_store_ps(p11, _mm256_mul_ps(fx, fx));
      _mm256_store_ps(p12, _mm256_mul_ps(fx, fy));
      _mm256_store_ps(p22, _mm256_mul_ps(fy, fy));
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

inline std::int64_t lanes_sum(V v) {
  alignas(32) std::int32_t a[8];
  _mm256_store_si256(reinterpret_cast<V*>(a), v);
  std::int64_t t = 0;
  for (int i = 0; i < 8; ++i) t += a[i];
  return t;
}

// The exactness bound of the group lanes: every running sum A_g of a group-lane must stay in
// [-2^L, 2^L) with 2^L = 2^24 / P, P the power of two >= max(ng, 2). Then every partial sum
// of a lane's float chain (one A_g per group) is below 2^24 and every pair sum
// (A_g(y) - A_g(y-1)) below 2^25 / P <= 2^24. The accumulators start at 2^L, so the test is
// that no accumulator ever has a bit >= L+1 set (sign included): one OR per row.
int group_bound_bits(int ng) {
  int p = 2, l = 23;
  while (p < ng) p *= 2, --l;
  return l;
}

void mismatch(const std::uint8_t* jp, std::ptrdiff_t js, int win, Weights16 w, void* wsp, float* b) {
  const Ws s = carve(wsp, win);
  const V w01 = _mm256_set1_epi32(pair_weight(w.w00, w.w01));
  const V w23 = _mm256_set1_epi32(pair_weight(w.w10, w.w11));
  const H h01 = _mm256_castsi256_si128(w01), h23 = _mm256_castsi256_si128(w23);
  const int l = group_bound_bits(s.ng);
  const V bias = _mm256_set1_epi32(1 << l);
  V sum_x = _mm256_setzero_si256(), sum_y = sum_x;  // per group-lane totals (biased)
  V bits = _mm256_setzero_si256();                  // OR of every biased running sum
  int biased = 0;                                   // groups added to each lane of sum_x
  int g = 0;
  for (; g + 2 <= s.ng; g += 2) {
    const int x = 8 * g;
    V ax = bias, ay = bias, ox = _mm256_setzero_si256(), oy = ox;
    Pairs16 top = u8_pairs16(jp + x);
    for (int y = 0; y < win; ++y) {
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts + x;
      const Pairs16 bot = u8_pairs16(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      V r1, r2;
      bilinear(top, bot, w01, w23, r1, r2);
      top = bot;
      const V d = _mm256_sub_epi16(value16(r1, r2), load16(s.iv + o));
      store16(s.diff + o, d);
      ax = _mm256_add_epi32(ax, _mm256_madd_epi16(d, load16(s.tgx + o)));
      ay = _mm256_add_epi32(ay, _mm256_madd_epi16(d, load16(s.tgy + o)));
      ox = _mm256_or_si256(ox, ax);
      oy = _mm256_or_si256(oy, ay);
    }
    sum_x = _mm256_add_epi32(sum_x, ax);
    sum_y = _mm256_add_epi32(sum_y, ay);
    bits = _mm256_or_si256(bits, _mm256_or_si256(ox, oy));
    ++biased;
  }
  V odd_x = _mm256_setzero_si256(), odd_y = odd_x;  // the odd group, in the low half
  if (g < s.ng) {
    const int x = 8 * g;
    const H hb = _mm256_castsi256_si128(bias);
    H ax = hb, ay = hb, ox = _mm_setzero_si128(), oy = ox;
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
    odd_x = _mm256_zextsi128_si256(_mm_sub_epi32(ax, hb));
    odd_y = _mm256_zextsi128_si256(_mm_sub_epi32(ay, hb));
    bits = _mm256_or_si256(bits, _mm256_zextsi128_si256(_mm_or_si128(ox, oy)));
  }
  // The tail: single products per column (int32), one running sum per column, |.|'s maximum.
  V vx = _mm256_setzero_si256(), vy = vx, nx = vx, ny = vx;
  {
    const int x = 8 * s.ng;
    V top = u8_pairs_tail(jp + x);
    for (int y = 0; y < win; ++y) {
      const V bot = u8_pairs_tail(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      const V d = _mm256_sub_epi32(value32(bilinear(top, bot, w01, w23)), load32(s.tiv + 8 * y));
      top = bot;
      store32(s.tdiff + 8 * y, d);
      // d fits int16, so as int16 pairs it is (d, sign); the gradients are (g, 0): one product.
      vx = _mm256_add_epi32(vx, _mm256_madd_epi16(d, load32(s.tgx32 + 8 * y)));
      vy = _mm256_add_epi32(vy, _mm256_madd_epi16(d, load32(s.tgy32 + 8 * y)));
      nx = _mm256_max_epi32(nx, _mm256_abs_epi32(vx));
      ny = _mm256_max_epi32(ny, _mm256_abs_epi32(vy));
    }
  }
  // Tail chain: a partial sum is one running sum per column, a product the difference of two:
  // exact when sum_c M_c <= 2^24 and 2 max_c M_c <= 2^24 (a wrapped |.| is negative, and the
  // running sums grow by < 2^26 per row, so a huge value was seen first: max stays huge).
  const V half = _mm256_set1_epi32(1 << 23);
  const V tail_big = _mm256_or_si256(_mm256_cmpgt_epi32(nx, half), _mm256_cmpgt_epi32(ny, half));
  const V group_big = _mm256_srli_epi32(bits, l + 1);
  const bool exact = _mm256_testz_si256(tail_big, tail_big) != 0 &&
                     _mm256_testz_si256(group_big, group_big) != 0 && lanes_sum(nx) <= (1 << 24) &&
                     lanes_sum(ny) <= (1 << 24);
  if (!exact) {
    mismatch_float(s, b);
    return;
  }
  // Remove the biases (biased = groups per lane of sum_x), fold the two halves: lane k = sum
  // over the groups of A_g,k.
  const V unbias = _mm256_set1_epi32(biased << l);
  sum_x = _mm256_add_epi32(_mm256_sub_epi32(sum_x, unbias), odd_x);
  sum_y = _mm256_add_epi32(_mm256_sub_epi32(sum_y, unbias), odd_y);
  const H sx = _mm_add_epi32(_mm256_castsi256_si128(sum_x), _mm256_extracti128_si256(sum_x, 1));
  const H sy = _mm_add_epi32(_mm256_castsi256_si128(sum_y), _mm256_extracti128_si256(sum_y, 1));
  b[0] = combine(_mm_cvtepi32_ps(sx), static_cast<float>(lanes_sum(vx)));
  b[1] = combine(_mm_cvtepi32_ps(sy), static_cast<float>(lanes_sum(vy)));
}

// ---------------------------------------------------------------------------------------------
// pyrDown.

// Vertical [1 4 6 4 1] of 16 columns from x.
inline void vertical16(const std::uint8_t* const* r, int x, std::uint16_t* t) {
  const V a = load_u8x16(r[0] + x), b = load_u8x16(r[1] + x), c = load_u8x16(r[2] + x);
  const V d = load_u8x16(r[3] + x), e = load_u8x16(r[4] + x);
  const V s = _mm256_add_epi16(_mm256_add_epi16(a, e),
                               _mm256_add_epi16(_mm256_slli_epi16(_mm256_add_epi16(b, d), 2),
                                                _mm256_mullo_epi16(c, _mm256_set1_epi16(6))));
  _mm256_storeu_si256(reinterpret_cast<V*>(t + x), s);
}

// Horizontal [1 4 6 4 1] at even columns: outputs ox..ox+15 from the sums t (t[-2..] valid).
inline void horizontal16(const std::uint16_t* t, int ox, std::uint8_t* out) {
  const V k14 = _mm256_set1_epi32(1 | (4 << 16)), k64 = _mm256_set1_epi32(6 | (4 << 16));
  const V k10 = _mm256_set1_epi32(1), round = _mm256_set1_epi32(128);
  V s[2];
  for (int h = 0; h < 2; ++h) {
    const std::uint16_t* p = t + 2 * (ox + 8 * h);
    const V m = _mm256_loadu_si256(reinterpret_cast<const V*>(p - 2));  // (t[2x-2], t[2x-1])
    const V c = _mm256_loadu_si256(reinterpret_cast<const V*>(p));      // (t[2x], t[2x+1])
    const V n = _mm256_loadu_si256(reinterpret_cast<const V*>(p + 2));  // (t[2x+2], -)
    const V sum = _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(m, k14), _mm256_madd_epi16(c, k64)),
                                   _mm256_add_epi32(_mm256_madd_epi16(n, k10), round));
    s[h] = _mm256_srli_epi32(sum, 8);
  }
  const V p16 = _mm256_packus_epi32(s[0], s[1]);  // [s0 0..3, s1 0..3 | s0 4..7, s1 4..7]
  const V p8 = _mm256_packus_epi16(p16, p16);
  const V ordered = _mm256_permutevar8x32_epi32(p8, _mm256_setr_epi32(0, 4, 1, 5, 0, 0, 0, 0));
  _mm_storeu_si128(reinterpret_cast<H*>(out + ox), _mm256_castsi256_si128(ordered));
}

void pyr_down(const std::uint8_t* src, std::ptrdiff_t ss, int w, int h, std::uint8_t* dst,
              std::ptrdiff_t ds, std::uint16_t* tmp) {
  simd_pyr::pyr_down_rows<16>(src, ss, w, h, dst, ds, tmp, vertical16, horizontal16);
}

constexpr lk_driver::LkKernels kKernels = {"avx2",    kReadSlack, &workspace_bytes,
                                           &prepare,  &mismatch,  &pyr_down};

}  // namespace

const lk_driver::LkKernels* lk_kernels() { return &kKernels; }

}  // namespace landsight::avx2
