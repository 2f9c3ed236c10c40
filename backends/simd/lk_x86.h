// The x86 lk kernels (simd/lk_driver.h), written once over the vector width (x86_vec_flow.h; the
// file of each target defines LANDSIGHT_X86_TARGET and instantiates them, see there for why):
// template, gradient sums, mismatch sums and pyrDown, bit-identical to lk/scalar (and so to
// cv::calcOpticalFlowPyrLK).
//
// Lanes: a window row is cut into 8-column groups (the w8 = 8*floor(win/8) columns OpenCV
// treats with SIMD) plus one tail group (the tw = win - w8 < 8 last columns, zero-padded). A
// register holds kI32 / 4 groups (one at SSE4.1; two at AVX2: group g in the low 128 bits, g+1 in
// the high, and a last odd group uses a 128-bit one). Inside a group the int16 template and
// differences are stored permuted, columns (0,4,1,5,2,6,3,7), so that one pmaddwd gives OpenCV's
// column-pair sums d[k]*g[k] + d[k+4]*g[k+4] in lane k (the unpack/madd/blend sequence produces
// that order directly). The tail group is 8 int32 lanes in natural column order (single
// products, needed by its exactness check: two registers at SSE4.1, one at AVX2). Bilinear
// interpolation is pmaddwd on (pixel, right neighbour) pairs with (w00, w01) and (w10, w11),
// exactly the integers of the scalar kernels. Rows are walked top to bottom with the bottom row's
// pairs kept as the next top row, and the Scharr block slides down the patch the same way, so
// every source row is widened once.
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
// Reads: patches are read with unaligned loads of kI16 bytes (8 bytes for the tail and an odd
// group) up to read_slack (kBytes) bytes past the last byte used (14 at SSE4.1, 22 at AVX2 at
// most, the gradient block); the driver guarantees they exist. Columns beyond the window carry
// garbage into lanes whose template gradients are zero (masked), so they add nothing.
// pyrDown: kI16 pixels per step with an overlapping last step; rows narrower than a step are
// done by the scalar loop. It writes only the pixels of the level.
#pragma once

#include <cstddef>
#include <cstdint>

#include "simd/lk_driver.h"
#include "simd/pyr_down_rows.h"
#include "simd/x86_vec_flow.h"

namespace landsight::LANDSIGHT_X86_TARGET {
namespace {
namespace lk_x86 {

using lk_driver::GradientBounds;
using lk_driver::Weights16;

// ---------------------------------------------------------------------------------------------
// Workspace: the same buffers at every width, each aligned to the backend's vectors.

// Groups: rows of `ts` int16 values, 8 permuted values per group. Tail: rows of 8 int32 values
// in natural column order, zero beyond tw.
struct Ws {
  int win, ng, tw, ts, gs;
  std::int16_t* iv;   // win x ts: template intensities x32
  std::int16_t* tgx;  // win x ts: template gradients
  std::int16_t* tgy;
  std::int16_t* diff;   // win x ts: last iteration's differences (for the exact fallback)
  std::int32_t* tiv;    // win x 8: tail intensities x32
  std::int32_t* tgx32;  // win x 8: tail gradients in the low 16 bits (high 16 bits zero)
  std::int32_t* tgy32;
  std::int32_t* tdiff;  // win x 8: tail differences
  std::int16_t* bx;     // (win+1) x gs: Scharr derivatives of the block
  std::int16_t* by;
};

template <class W>
constexpr std::size_t round_up(std::size_t n) {
  return (n + W::kBytes - 1) & ~static_cast<std::size_t>(W::kBytes - 1);
}

// Derivative columns 0 .. 8*(ng+1) are read by the template (pairs (x, x+1) of the tail group),
// in steps of kI16 columns.
template <class W>
constexpr int gradient_stride(int ng) {
  return W::kI16 * ((8 * (ng + 1) + 1 + W::kI16 - 1) / W::kI16);
}

template <class W>
std::size_t workspace_bytes(int win) {
  const int ts = 8 * (win / 8), gs = gradient_stride<W>(win / 8);
  return 4 * round_up<W>(static_cast<std::size_t>(win) * ts * 2) +
         4 * round_up<W>(static_cast<std::size_t>(win) * 8 * 4) +
         2 * round_up<W>(static_cast<std::size_t>(win + 1) * gs * 2);
}

template <class W>
[[gnu::always_inline]] inline Ws carve(void* base, int win) {
  Ws s{};
  s.win = win;
  s.ng = win / 8;
  s.tw = win - 8 * s.ng;
  s.ts = 8 * s.ng;
  s.gs = gradient_stride<W>(s.ng);
  const std::size_t t16 = round_up<W>(static_cast<std::size_t>(win) * s.ts * 2);
  const std::size_t t32 = round_up<W>(static_cast<std::size_t>(win) * 8 * 4);
  const std::size_t b16 = round_up<W>(static_cast<std::size_t>(win + 1) * s.gs * 2);
  auto* p = static_cast<std::uint8_t*>(base);
  s.iv = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgx = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgy = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.diff = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tiv = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tgx32 = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tgy32 = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tdiff = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.bx = reinterpret_cast<std::int16_t*>(p), p += b16;
  s.by = reinterpret_cast<std::int16_t*>(p);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Small helpers.

// The pmaddwd weight of a pair (first, second) of int16 lanes.
inline int pair_weight(std::int16_t first, std::int16_t second) {
  return static_cast<int>(static_cast<std::uint16_t>(first)) |
         static_cast<int>(static_cast<std::uint32_t>(static_cast<std::uint16_t>(second)) << 16);
}

// kI16 columns as (pixel, right neighbour) int16 pairs: lo = columns 0..3 (| 8..11 at AVX2),
// hi = columns 4..7 (| 12..15).
template <class W>
struct Pairs {
  typename W::V lo, hi;
};
template <class W>
inline Pairs<W> u8_pairs(const std::uint8_t* p) {
  const typename W::V a = W::load_u8_to16(p), b = W::load_u8_to16(p + 1);
  return {W::unpacklo16(a, b), W::unpackhi16(a, b)};
}
template <class W>
inline Pairs<W> i16_pairs(const std::int16_t* p) {
  const typename W::V a = W::load(p), b = W::load(p + 1);
  return {W::unpacklo16(a, b), W::unpackhi16(a, b)};
}

// The tail group: 8 int32 lanes in natural column order, in kI32-lane registers.
template <class W>
struct Tail {
  static constexpr int kRegs = 8 / W::kI32;
  typename W::V v[kRegs];
};
template <class W>
inline Tail<W> tail_u8(const std::uint8_t* p) {
  Tail<W> t;
  W::tail_pairs_u8(p, t.v);
  return t;
}
template <class W>
inline Tail<W> tail_i16(const std::int16_t* p) {
  Tail<W> t;
  W::tail_pairs_i16(p, t.v);
  return t;
}

template <class W>
inline typename W::V bilinear(typename W::V t, typename W::V b, typename W::V w01,
                              typename W::V w23) {
  return W::add32(W::madd16(t, w01), W::madd16(b, w23));
}
// Bilinear sums (int32) of a top and a bottom row: r1/r2 as the Pairs halves.
template <class W>
inline void bilinear(const Pairs<W>& t, const Pairs<W>& b, typename W::V w01, typename W::V w23,
                     typename W::V& r1, typename W::V& r2) {
  r1 = bilinear<W>(t.lo, b.lo, w01, w23);
  r2 = bilinear<W>(t.hi, b.hi, w01, w23);
}

// Intensity x32: (sum + 2^8) >> 9 of both halves, interleaved to the permuted int16 order.
// (r2 + 2^8) << 7 has (r2 + 2^8) >> 9 in its high 16 bits (sums are < 2^22).
template <class W>
inline typename W::V value16(typename W::V r1, typename W::V r2) {
  const typename W::V d = W::set1_32(1 << 8);
  return W::blend16_odd(W::srai32(W::add32(r1, d), 9), W::slli32(W::add32(r2, d), 7));
}
template <class W>
inline typename W::V value32(typename W::V r) {
  return W::srai32(W::add32(r, W::set1_32(1 << 8)), 9);
}
// Gradient: (sum + 2^13) >> 14 (kept as int32 in r1/r2), interleaved to the permuted order.
template <class W>
inline typename W::V gradient32(typename W::V r) {
  return W::srai32(W::add32(r, W::set1_32(1 << 13)), 14);
}
template <class W>
inline typename W::V gradient16(typename W::V& r1, typename W::V& r2) {
  r1 = gradient32<W>(r1);
  r2 = gradient32<W>(r2);
  return W::blend16_odd(r1, W::slli32(r2, 16));
}

// OpenCV's final combination of the four lanes and the tail: tail + ((l0 + l2) + (l1 + l3)).
inline float combine(__m128 l, float tail) {
  alignas(16) float f[4];
  _mm_store_ps(f, l);
  return tail + ((f[0] + f[2]) + (f[1] + f[3]));
}

// ---------------------------------------------------------------------------------------------
// Template.

// The Scharr derivatives of the (win+1)^2 block, kI16 columns at a time, sliding down the patch
// rows: with D_r = r[u+2] - r[u] and S_r = 3 (r[u] + r[u+2]) + 10 r[u+1] for patch row r,
// gx(v) = 3 (D_v + D_{v+2}) + 10 D_{v+1} and gy(v) = S_{v+2} - S_v (the separable filter of
// the scalar kernel, the same integers).
template <class W>
[[gnu::always_inline]] inline void gradient_block(const std::uint8_t* ip, std::ptrdiff_t is,
                                                  GradientBounds valid, const Ws& s) {
  using V = typename W::V;
  const int n1 = s.win + 1;
  const bool all_columns = valid.u0 == 0 && valid.u1 >= n1;
  const V three = W::set1_16(3), ten = W::set1_16(10), zero = W::zero();
  for (int u = 0; u < s.gs; u += W::kI16) {
    V keep = W::set1_16(-1);
    if (!all_columns) {
      const V idx = W::add16(W::set1_16(u), W::iota16());
      keep =
          W::and_(W::cmpgt16(idx, W::set1_16(valid.u0 - 1)), W::cmpgt16(W::set1_16(valid.u1), idx));
    }
    V d0 = zero, d1 = zero, s0 = zero, s1 = zero;
    for (int r = 0; r < n1 + 2; ++r) {
      const std::uint8_t* row = ip + static_cast<std::ptrdiff_t>(r) * is + u;
      const V c0 = W::load_u8_to16(row), c1 = W::load_u8_to16(row + 1),
              c2 = W::load_u8_to16(row + 2);
      const V d2 = W::sub16(c2, c0);
      const V s2 = W::add16(W::mullo16(W::add16(c0, c2), three), W::mullo16(c1, ten));
      if (r >= 2) {
        const int v = r - 2;
        std::int16_t* bx = s.bx + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        std::int16_t* by = s.by + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        if (v < valid.v0 || v >= valid.v1) {
          W::store(bx, zero);
          W::store(by, zero);
        } else {
          const V gx = W::add16(W::mullo16(W::add16(d0, d2), three), W::mullo16(d1, ten));
          const V gy = W::sub16(s2, s0);
          W::store(bx, W::and_(gx, keep));
          W::store(by, W::and_(gy, keep));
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

// The float gradient-matrix sums, per lane of 4 columns.
struct MatrixLanes {
  __m128 l11, l12, l22;
};

// One template row of the kI32 / 4 groups at column x: `t*` are the rows carried from the row
// above (replaced by this row's bottom), i1/gx1/gy1 the bottom rows, iv/tgx/tgy the outputs.
template <class U>
[[gnu::always_inline]] inline void template_groups(Pairs<U>& ti, Pairs<U>& tx, Pairs<U>& ty,
                                                   const std::uint8_t* i1, const std::int16_t* gx1,
                                                   const std::int16_t* gy1, typename U::V w01,
                                                   typename U::V w23, std::int16_t* iv,
                                                   std::int16_t* tgx, std::int16_t* tgy,
                                                   MatrixLanes& m) {
  typename U::V r1, r2, x1, x2, y1, y2;
  const Pairs<U> bi = u8_pairs<U>(i1), bx = i16_pairs<U>(gx1), by = i16_pairs<U>(gy1);
  bilinear<U>(ti, bi, w01, w23, r1, r2);
  bilinear<U>(tx, bx, w01, w23, x1, x2);
  bilinear<U>(ty, by, w01, w23, y1, y2);
  ti = bi, tx = bx, ty = by;
  U::store(iv, value16<U>(r1, r2));
  U::store(tgx, gradient16<U>(x1, x2));
  U::store(tgy, gradient16<U>(y1, y2));
  // Per group h: columns 8h..8h+3, then 8h+4..8h+7: the scalar order of the lanes.
  const typename U::F fx1 = U::cvt_ps(x1), fx2 = U::cvt_ps(x2);
  const typename U::F fy1 = U::cvt_ps(y1), fy2 = U::cvt_ps(y2);
  for (int h = 0; h < U::kI32 / 4; ++h) {
    add_blocks(m.l11, m.l12, m.l22, U::ps_group(fx1, h), U::ps_group(fy1, h));
    add_blocks(m.l11, m.l12, m.l22, U::ps_group(fx2, h), U::ps_group(fy2, h));
  }
}

constexpr int kMaxGroups = 101 / 8;  // window <= 101

template <class W>
[[gnu::always_inline]] inline void prepare_body(const std::uint8_t* ip, std::ptrdiff_t is, int win,
                                                GradientBounds valid, Weights16 w, void* wsp,
                                                float* sums) {
  using V = typename W::V;
  using H = typename W::Half;
  constexpr int kPerReg = W::kI32 / 4;  // groups per register
  constexpr int kRegs = Tail<W>::kRegs;
  const Ws s = carve<W>(wsp, win);
  gradient_block<W>(ip, is, valid, s);
  const V w01 = W::set1_32(pair_weight(w.w00, w.w01));
  const V w23 = W::set1_32(pair_weight(w.w10, w.w11));
  const typename H::V h01 = H::set1_32(pair_weight(w.w00, w.w01));
  const typename H::V h23 = H::set1_32(pair_weight(w.w10, w.w11));
  Tail<W> tmask, low16;
  for (int i = 0; i < kRegs; ++i) {
    tmask.v[i] = W::cmpgt32(W::set1_32(s.tw), W::add32(W::iota32(), W::set1_32(W::kI32 * i)));
    low16.v[i] = W::and_(tmask.v[i], W::set1_32(0xFFFF));
  }
  const int blocks = s.ng / kPerReg;
  const bool odd = blocks * kPerReg < s.ng;            // one group left (AVX2 only)
  const int xo = 8 * kPerReg * blocks, xt = 8 * s.ng;  // columns of the odd group and of the tail
  // Rows carried from one template row to the next (the bottom row becomes the top row).
  Pairs<W> ti[kMaxGroups / kPerReg + 1], tx[kMaxGroups / kPerReg + 1], ty[kMaxGroups / kPerReg + 1];
  Pairs<H> oi{}, ox{}, oy{};
  const std::uint8_t* i0 = ip + is + 1;  // template row y: patch rows y+1, y+2 from column 1
  for (int p = 0; p < blocks; ++p) {
    ti[p] = u8_pairs<W>(i0 + 8 * kPerReg * p);
    tx[p] = i16_pairs<W>(s.bx + 8 * kPerReg * p);
    ty[p] = i16_pairs<W>(s.by + 8 * kPerReg * p);
  }
  if (odd) {
    oi = u8_pairs<H>(i0 + xo);
    ox = i16_pairs<H>(s.bx + xo);
    oy = i16_pairs<H>(s.by + xo);
  }
  Tail<W> tti = tail_u8<W>(i0 + xt), ttx = tail_i16<W>(s.bx + xt), tty = tail_i16<W>(s.by + xt);
  MatrixLanes m{_mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps()};
  float t11 = 0, t12 = 0, t22 = 0;
  for (int y = 0; y < win; ++y) {
    const std::uint8_t* i1 = ip + static_cast<std::ptrdiff_t>(y + 2) * is + 1;
    const std::int16_t* gx1 = s.bx + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    const std::int16_t* gy1 = s.by + static_cast<std::ptrdiff_t>(y + 1) * s.gs;
    std::int16_t* iv = s.iv + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgx = s.tgx + static_cast<std::ptrdiff_t>(y) * s.ts;
    std::int16_t* tgy = s.tgy + static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int p = 0; p < blocks; ++p) {
      const int x = 8 * kPerReg * p;
      template_groups<W>(ti[p], tx[p], ty[p], i1 + x, gx1 + x, gy1 + x, w01, w23, iv + x, tgx + x,
                         tgy + x, m);
    }
    if (odd) {
      template_groups<H>(oi, ox, oy, i1 + xo, gx1 + xo, gy1 + xo, h01, h23, iv + xo, tgx + xo,
                         tgy + xo, m);
    }
    // The tail: natural column order, zero beyond tw.
    const Tail<W> bi = tail_u8<W>(i1 + xt), bx = tail_i16<W>(gx1 + xt), by = tail_i16<W>(gy1 + xt);
    alignas(W::kBytes) float p11[8], p12[8], p22[8];
    for (int i = 0; i < kRegs; ++i) {
      const V vi = value32<W>(bilinear<W>(tti.v[i], bi.v[i], w01, w23));
      const V vx = gradient32<W>(bilinear<W>(ttx.v[i], bx.v[i], w01, w23));
      const V vy = gradient32<W>(bilinear<W>(tty.v[i], by.v[i], w01, w23));
      W::store_aligned(s.tiv + 8 * y + W::kI32 * i, W::and_(vi, tmask.v[i]));
      W::store_aligned(s.tgx32 + 8 * y + W::kI32 * i, W::and_(vx, low16.v[i]));
      W::store_aligned(s.tgy32 + 8 * y + W::kI32 * i, W::and_(vy, low16.v[i]));
      // Row-major in float: the products are exact (|g| <= 4080), the sums are not.
      const typename W::F fx = W::cvt_ps(vx), fy = W::cvt_ps(vy);
      W::store_ps_aligned(p11 + W::kI32 * i, W::mul_ps(fx, fx));
      W::store_ps_aligned(p12 + W::kI32 * i, W::mul_ps(fx, fy));
      W::store_ps_aligned(p22 + W::kI32 * i, W::mul_ps(fy, fy));
    }
    tti = bi, ttx = bx, tty = by;
    for (int c = 0; c < s.tw; ++c) {
      t11 += p11[c];
      t12 += p12[c];
      t22 += p22[c];
    }
  }
  sums[0] = combine(m.l11, t11);
  sums[1] = combine(m.l12, t12);
  sums[2] = combine(m.l22, t22);
}

// ---------------------------------------------------------------------------------------------
// Mismatch.

// The exactness bound of the group lanes: every running sum A_g of a group-lane must stay in
// [-2^L, 2^L) with 2^L = 2^24 / P, P the power of two >= max(ng, 2). Then every partial sum
// of a lane's float chain (one A_g per group) is below 2^24 and every pair sum
// (A_g(y) - A_g(y-1)) below 2^25 / P <= 2^24. The accumulators start at 2^L, so the test is
// that no accumulator ever has a bit >= L+1 set (sign included): one OR per row.
inline int group_bound_bits(int ng) {
  int p = 2, l = 23;
  while (p < ng) p *= 2, --l;
  return l;
}

// The float chains of the scalar order, from the stored differences (used when the exactness
// check fails).
inline void mismatch_float(const Ws& s, float* b) {
  __m128 px = _mm_setzero_ps(), py = _mm_setzero_ps();
  float tx = 0, ty = 0;
  for (int y = 0; y < s.win; ++y) {
    const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int g = 0; g < s.ng; ++g) {
      const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.diff + o + 8 * g));
      const __m128i gx = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.tgx + o + 8 * g));
      const __m128i gy = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.tgy + o + 8 * g));
      px = _mm_add_ps(px, _mm_cvtepi32_ps(_mm_madd_epi16(d, gx)));
      py = _mm_add_ps(py, _mm_cvtepi32_ps(_mm_madd_epi16(d, gy)));
    }
    const std::int32_t* d = s.tdiff + 8 * y;
    const std::int32_t* gx = s.tgx32 + 8 * y;
    const std::int32_t* gy = s.tgy32 + 8 * y;
    for (int c = 0; c < s.tw; ++c) {
      tx += static_cast<float>(d[c] * static_cast<std::int16_t>(gx[c]));
      ty += static_cast<float>(d[c] * static_cast<std::int16_t>(gy[c]));
    }
  }
  b[0] = combine(px, tx);
  b[1] = combine(py, ty);
}

// The group lanes' totals of kI32 / 4 groups from column x (biases removed) and the OR of their
// biased running sums.
template <class U>
struct GroupSums {
  typename U::V x, y, bits;
};
template <class U>
[[gnu::always_inline]] inline GroupSums<U> mismatch_groups(const std::uint8_t* jp,
                                                           std::ptrdiff_t js, const Ws& s, int x,
                                                           typename U::V w01, typename U::V w23,
                                                           int l) {
  using V = typename U::V;
  const V bias = U::set1_32(1 << l);
  V ax = bias, ay = bias, ox = U::zero(), oy = ox;
  Pairs<U> top = u8_pairs<U>(jp + x);
  for (int y = 0; y < s.win; ++y) {
    const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts + x;
    const Pairs<U> bot = u8_pairs<U>(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
    V r1, r2;
    bilinear<U>(top, bot, w01, w23, r1, r2);
    top = bot;
    const V d = U::sub16(value16<U>(r1, r2), U::load(s.iv + o));
    U::store(s.diff + o, d);
    ax = U::add32(ax, U::madd16(d, U::load(s.tgx + o)));
    ay = U::add32(ay, U::madd16(d, U::load(s.tgy + o)));
    ox = U::or_(ox, ax);
    oy = U::or_(oy, ay);
  }
  return {U::sub32(ax, bias), U::sub32(ay, bias), U::or_(ox, oy)};
}

template <class W>
[[gnu::always_inline]] inline void mismatch_body(const std::uint8_t* jp, std::ptrdiff_t js,
                                                 int win, Weights16 w, void* wsp, float* b) {
  using V = typename W::V;
  using H = typename W::Half;
  constexpr int kPerReg = W::kI32 / 4;
  constexpr int kRegs = Tail<W>::kRegs;
  const Ws s = carve<W>(wsp, win);
  const V w01 = W::set1_32(pair_weight(w.w00, w.w01));
  const V w23 = W::set1_32(pair_weight(w.w10, w.w11));
  const int l = group_bound_bits(s.ng);
  V sum_x = W::zero(), sum_y = sum_x;  // per group-lane totals
  V bits = W::zero();                  // OR of every biased running sum
  int g = 0;
  for (; g + kPerReg <= s.ng; g += kPerReg) {
    const GroupSums<W> r = mismatch_groups<W>(jp, js, s, 8 * g, w01, w23, l);
    sum_x = W::add32(sum_x, r.x);
    sum_y = W::add32(sum_y, r.y);
    bits = W::or_(bits, r.bits);
  }
  // Fold the halves (AVX2): lane k = sum over the groups of A_g,k; then the odd group.
  __m128i sx = W::fold_add32(sum_x), sy = W::fold_add32(sum_y), group_bits = W::fold_or(bits);
  if (g < s.ng) {
    const GroupSums<H> r =
        mismatch_groups<H>(jp, js, s, 8 * g, H::set1_32(pair_weight(w.w00, w.w01)),
                           H::set1_32(pair_weight(w.w10, w.w11)), l);
    sx = H::add32(sx, r.x);
    sy = H::add32(sy, r.y);
    group_bits = H::or_(group_bits, r.bits);
  }
  // The tail: single products per column (int32), one running sum per column, |.|'s maximum.
  Tail<W> vx, vy, nx, ny;
  for (int i = 0; i < kRegs; ++i) vx.v[i] = vy.v[i] = nx.v[i] = ny.v[i] = W::zero();
  {
    const int x = 8 * s.ng;
    Tail<W> top = tail_u8<W>(jp + x);
    for (int y = 0; y < win; ++y) {
      const Tail<W> bot = tail_u8<W>(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      for (int i = 0; i < kRegs; ++i) {
        const int o = 8 * y + W::kI32 * i;
        const V d = W::sub32(value32<W>(bilinear<W>(top.v[i], bot.v[i], w01, w23)),
                             W::load_aligned(s.tiv + o));
        W::store_aligned(s.tdiff + o, d);
        // d fits int16, so as int16 pairs it is (d, sign); the gradients are (g, 0): one product.
        vx.v[i] = W::add32(vx.v[i], W::madd16(d, W::load_aligned(s.tgx32 + o)));
        vy.v[i] = W::add32(vy.v[i], W::madd16(d, W::load_aligned(s.tgy32 + o)));
        nx.v[i] = W::max32(nx.v[i], W::abs32(vx.v[i]));
        ny.v[i] = W::max32(ny.v[i], W::abs32(vy.v[i]));
      }
      top = bot;
    }
  }
  // Tail chain: a partial sum is one running sum per column, a product the difference of two:
  // exact when sum_c M_c <= 2^24 and 2 max_c M_c <= 2^24 (a wrapped |.| is negative, and the
  // running sums grow by < 2^26 per row, so a huge value was seen first: max stays huge). The
  // registers are added only once every M_c is known to be <= 2^23 (no int32 overflow).
  const V half = W::set1_32(1 << 23);
  V tail_big = W::zero(), sum_nx = W::zero(), sum_ny = W::zero(), sum_vx = W::zero(),
    sum_vy = W::zero();
  for (int i = 0; i < kRegs; ++i) {
    tail_big = W::or_(tail_big, W::or_(W::cmpgt32(nx.v[i], half), W::cmpgt32(ny.v[i], half)));
    sum_nx = W::add32(sum_nx, nx.v[i]);
    sum_ny = W::add32(sum_ny, ny.v[i]);
    sum_vx = W::add32(sum_vx, vx.v[i]);
    sum_vy = W::add32(sum_vy, vy.v[i]);
  }
  const bool exact = W::all_zero(tail_big) && H::all_zero(H::srli32(group_bits, l + 1)) &&
                     W::lanes_sum64(sum_nx) <= (1 << 24) && W::lanes_sum64(sum_ny) <= (1 << 24);
  if (!exact) {
    mismatch_float(s, b);
    return;
  }
  b[0] = combine(_mm_cvtepi32_ps(sx), static_cast<float>(W::lanes_sum64(sum_vx)));
  b[1] = combine(_mm_cvtepi32_ps(sy), static_cast<float>(W::lanes_sum64(sum_vy)));
}

// ---------------------------------------------------------------------------------------------
// The kernels: the presets' window (21) compiled with its sizes known (groups, tail width,
// strides), so that the loops over groups unroll and the rows carried down the window stay in
// registers instead of stack arrays (about 8 % of the stage); any other window the same code
// with the sizes read at run time. The arithmetic, and so the result, is the same.
inline constexpr int kCommonWindow = 21;

template <class W>
void prepare(const std::uint8_t* ip, std::ptrdiff_t is, int win, GradientBounds valid, Weights16 w,
             void* wsp, float* sums) {
  if (win == kCommonWindow) return prepare_body<W>(ip, is, kCommonWindow, valid, w, wsp, sums);
  prepare_body<W>(ip, is, win, valid, w, wsp, sums);
}

template <class W>
void mismatch(const std::uint8_t* jp, std::ptrdiff_t js, int win, Weights16 w, void* wsp,
              float* b) {
  if (win == kCommonWindow) return mismatch_body<W>(jp, js, kCommonWindow, w, wsp, b);
  mismatch_body<W>(jp, js, win, w, wsp, b);
}

// ---------------------------------------------------------------------------------------------
// pyrDown.

// Vertical [1 4 6 4 1] of kI16 columns from x.
template <class W>
inline void vertical(const std::uint8_t* const* r, int x, std::uint16_t* t) {
  using V = typename W::V;
  const V a = W::load_u8_to16(r[0] + x), b = W::load_u8_to16(r[1] + x),
          c = W::load_u8_to16(r[2] + x);
  const V d = W::load_u8_to16(r[3] + x), e = W::load_u8_to16(r[4] + x);
  const V s = W::add16(W::add16(a, e),
                       W::add16(W::slli16(W::add16(b, d), 2), W::mullo16(c, W::set1_16(6))));
  W::store(t + x, s);
}

// Horizontal [1 4 6 4 1] at even columns: outputs ox..ox+kI16-1 from the sums t (t[-2..] valid).
template <class W>
inline void horizontal(const std::uint16_t* t, int ox, std::uint8_t* out) {
  using V = typename W::V;
  const V k14 = W::set1_32(1 | (4 << 16)), k64 = W::set1_32(6 | (4 << 16));
  const V k10 = W::set1_32(1), round = W::set1_32(128);
  V s[2];
  for (int h = 0; h < 2; ++h) {
    const std::uint16_t* p = t + 2 * (ox + W::kI32 * h);
    const V m = W::load(p - 2);  // (t[2x-2], t[2x-1])
    const V c = W::load(p);      // (t[2x], t[2x+1])
    const V n = W::load(p + 2);  // (t[2x+2], -)
    const V sum = W::add32(W::add32(W::madd16(m, k14), W::madd16(c, k64)),
                           W::add32(W::madd16(n, k10), round));
    s[h] = W::srli32(sum, 8);
  }
  W::store_u8_from32(out + ox, s[0], s[1]);
}

template <class W>
void pyr_down(const std::uint8_t* src, std::ptrdiff_t ss, int w, int h, std::uint8_t* dst,
              std::ptrdiff_t ds, std::uint16_t* tmp) {
  simd_pyr::pyr_down_rows<W::kI16>(src, ss, w, h, dst, ds, tmp, vertical<W>, horizontal<W>);
}

// The driver's kernel table for W (read_slack: one register).
template <class W>
constexpr lk_driver::LkKernels kernels(const char* name) {
  return {name, W::kBytes, &workspace_bytes<W>, &prepare<W>, &mismatch<W>, &pyr_down<W>};
}

}  // namespace lk_x86
}  // namespace
}  // namespace landsight::LANDSIGHT_X86_TARGET
