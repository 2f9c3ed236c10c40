// lk/neon — the lk kernels (simd/lk_driver.h) with NEON (ARMv7 with NEON, AArch64): template,
// gradient sums, mismatch sums and pyrDown, bit-identical to lk/scalar.
//
// Lanes: a window row is cut into 8-column groups (the w8 = 8*floor(win/8) columns OpenCV
// treats with SIMD) plus one tail group (the tw = win - w8 < 8 last columns, zero-padded), one
// int16x8 per group in natural column order. Bilinear interpolation is vmull/vmlal by the four
// 14-bit weights, then a rounding narrowing shift (vrshrn: (sum + 2^(n-1)) >> n), exactly the
// integers of the scalar kernels. vmull of the low halves plus vmlal of the high halves gives
// OpenCV's column-pair sums d[k]*g[k] + d[k+4]*g[k+4] in lane k directly.
//
// Float sums and exactness: as in lk_x86.h. The gradient matrix is summed in float in the
// scalar order. The mismatch sums are computed exactly in int32 and used when the scalar float
// chain provably performs only exact operations (every pair sum and partial sum an integer of
// magnitude <= 2^24: group running sums kept in [-2^L, 2^L) with 2^L = 2^24 / P, P the power of
// two >= max(ng, 2); tail: one running sum per column, sum of their maxima <= 2^24 and twice
// the largest <= 2^24); otherwise the float chains are evaluated in the scalar order. The float
// products are exact (|g| <= 4080), so fused or not they round alike.
//
// Reads: 8-byte loads up to read_slack (16) bytes past the last byte used (the largest is 14,
// the gradient block); columns beyond the window land in tail lanes whose template gradients
// are zero. pyrDown: 8 pixels per step (vld2 de-interleaves even and odd sums), an overlapping
// last step; narrower rows use the scalar loop; it writes only the pixels of the level.
#include <arm_neon.h>

#include <cstddef>
#include <cstdint>

#include "simd/lk_driver.h"
#include "simd/pyr_down_rows.h"

namespace landsight::neon {
namespace {

using lk_driver::GradientBounds;
using lk_driver::Weights16;

constexpr int kReadSlack = 16;

// ---------------------------------------------------------------------------------------------
// Workspace layout: rows of ts = 8 (ng + 1) int16 values (the groups, then the tail group).

struct Ws {
  int win, ng, tw, ts, gs;
  std::int16_t* iv;    // win x ts: template intensities x32
  std::int16_t* tgx;   // win x ts: template gradients (tail zero beyond tw)
  std::int16_t* tgy;
  std::int16_t* diff;  // win x ts: last iteration's differences (for the exact fallback)
  std::int16_t* bx;    // (win+1) x gs: Scharr derivatives of the block
  std::int16_t* by;
};

constexpr std::size_t round16(std::size_t n) { return (n + 15) & ~static_cast<std::size_t>(15); }

// Derivative columns 0 .. 8*(ng+1) are read by the template (pairs (x, x+1) of the tail group).
constexpr int gradient_stride(int ng) { return 8 * (ng + 1) + 8; }

[[gnu::always_inline]] inline Ws carve(void* base, int win) {
  Ws s{};
  s.win = win;
  s.ng = win / 8;
  s.tw = win - 8 * s.ng;
  s.ts = 8 * (s.ng + 1);
  s.gs = gradient_stride(s.ng);
  const std::size_t t16 = round16(static_cast<std::size_t>(win) * s.ts * 2);
  const std::size_t b16 = round16(static_cast<std::size_t>(win + 1) * s.gs * 2);
  auto* p = static_cast<std::uint8_t*>(base);
  s.iv = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgx = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgy = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.diff = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.bx = reinterpret_cast<std::int16_t*>(p), p += b16;
  s.by = reinterpret_cast<std::int16_t*>(p);
  return s;
}

std::size_t workspace_bytes(int win) {
  const int ng = win / 8, ts = 8 * (ng + 1), gs = gradient_stride(ng);
  return 4 * round16(static_cast<std::size_t>(win) * ts * 2) +
         2 * round16(static_cast<std::size_t>(win + 1) * gs * 2);
}

// ---------------------------------------------------------------------------------------------
// Small helpers.

inline int16x8_t load_u8x8(const std::uint8_t* p) { return vreinterpretq_s16_u16(vmovl_u8(vld1_u8(p))); }

// A row of 8 columns and its right neighbours, as int16.
struct Row {
  int16x8_t a, b;
};
inline Row u8_row(const std::uint8_t* p) { return {load_u8x8(p), load_u8x8(p + 1)}; }
inline Row i16_row(const std::int16_t* p) { return {vld1q_s16(p), vld1q_s16(p + 1)}; }

// Bilinear sums (int32) of a top and a bottom row: lo = columns 0..3, hi = columns 4..7.
inline void bilinear(const Row& t, const Row& b, Weights16 w, int32x4_t& lo, int32x4_t& hi) {
  lo = vmull_n_s16(vget_low_s16(t.a), w.w00);
  lo = vmlal_n_s16(lo, vget_low_s16(t.b), w.w01);
  lo = vmlal_n_s16(lo, vget_low_s16(b.a), w.w10);
  lo = vmlal_n_s16(lo, vget_low_s16(b.b), w.w11);
  hi = vmull_n_s16(vget_high_s16(t.a), w.w00);
  hi = vmlal_n_s16(hi, vget_high_s16(t.b), w.w01);
  hi = vmlal_n_s16(hi, vget_high_s16(b.a), w.w10);
  hi = vmlal_n_s16(hi, vget_high_s16(b.b), w.w11);
}

// Intensity x32: (sum + 2^8) >> 9.
inline int16x8_t value8(int32x4_t lo, int32x4_t hi) {
  return vcombine_s16(vrshrn_n_s32(lo, 9), vrshrn_n_s32(hi, 9));
}

// OpenCV's final combination of the four lanes and the tail: tail + ((l0 + l2) + (l1 + l3)).
inline float combine(float32x4_t l, float tail) {
  float f[4];
  vst1q_f32(f, l);
  return tail + ((f[0] + f[2]) + (f[1] + f[3]));
}

inline bool any_set(uint32x4_t v) {
  const uint32x2_t h = vorr_u32(vget_low_u32(v), vget_high_u32(v));
  return (vget_lane_u32(h, 0) | vget_lane_u32(h, 1)) != 0;
}

inline std::int64_t lanes_sum(int32x4_t v) {
  return static_cast<std::int64_t>(vgetq_lane_s32(v, 0)) + vgetq_lane_s32(v, 1) +
         vgetq_lane_s32(v, 2) + vgetq_lane_s32(v, 3);
}

// ---------------------------------------------------------------------------------------------
// Template.

// The Scharr derivatives of the (win+1)^2 block, 8 columns at a time, sliding down the patch
// rows: with D_r = r[u+2] - r[u] and S_r = 3 (r[u] + r[u+2]) + 10 r[u+1] for patch row r,
// gx(v) = 3 (D_v + D_{v+2}) + 10 D_{v+1} and gy(v) = S_{v+2} - S_v.
[[gnu::always_inline]] inline void gradient_block(const std::uint8_t* ip, std::ptrdiff_t is,
                                                  GradientBounds valid, const Ws& s) {
  const int n1 = s.win + 1;
  const bool all_columns = valid.u0 == 0 && valid.u1 >= n1;
  const int16x8_t zero = vdupq_n_s16(0);
  static const std::int16_t kIndex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int u = 0; u < s.gs; u += 8) {
    int16x8_t keep = vdupq_n_s16(-1);
    if (!all_columns) {
      const int16x8_t idx = vaddq_s16(vdupq_n_s16(static_cast<std::int16_t>(u)), vld1q_s16(kIndex));
      keep = vreinterpretq_s16_u16(
          vandq_u16(vcgeq_s16(idx, vdupq_n_s16(static_cast<std::int16_t>(valid.u0))),
                    vcltq_s16(idx, vdupq_n_s16(static_cast<std::int16_t>(valid.u1)))));
    }
    int16x8_t d0 = zero, d1 = zero, s0 = zero, s1 = zero;
    for (int r = 0; r < n1 + 2; ++r) {
      const std::uint8_t* row = ip + static_cast<std::ptrdiff_t>(r) * is + u;
      const int16x8_t c0 = load_u8x8(row), c1 = load_u8x8(row + 1), c2 = load_u8x8(row + 2);
      const int16x8_t d2 = vsubq_s16(c2, c0);
      const int16x8_t s2 = vmlaq_n_s16(vmulq_n_s16(vaddq_s16(c0, c2), 3), c1, 10);
      if (r >= 2) {
        const int v = r - 2;
        std::int16_t* bx = s.bx + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        std::int16_t* by = s.by + static_cast<std::ptrdiff_t>(v) * s.gs + u;
        if (v < valid.v0 || v >= valid.v1) {
          vst1q_s16(bx, zero);
          vst1q_s16(by, zero);
        } else {
          const int16x8_t gx = vmlaq_n_s16(vmulq_n_s16(vaddq_s16(d0, d2), 3), d1, 10);
          const int16x8_t gy = vsubq_s16(s2, s0);
          vst1q_s16(bx, vandq_s16(gx, keep));
          vst1q_s16(by, vandq_s16(gy, keep));
        }
      }
      d0 = d1, d1 = d2, s0 = s1, s1 = s2;
    }
  }
}

inline void add_block(float32x4_t& l11, float32x4_t& l12, float32x4_t& l22, int32x4_t gx, int32x4_t gy) {
  const float32x4_t fx = vcvtq_f32_s32(gx), fy = vcvtq_f32_s32(gy);
  l22 = vaddq_f32(l22, vmulq_f32(fy, fy));
  l12 = vaddq_f32(l12, vmulq_f32(fx, fy));
  l11 = vaddq_f32(l11, vmulq_f32(fx, fx));
}

constexpr int kMaxGroups = 101 / 8;  // window <= 101

[[gnu::always_inline]] inline void prepare_body(const std::uint8_t* ip, std::ptrdiff_t is, int win,
                                                GradientBounds valid, Weights16 w, void* wsp,
                                                float* sums) {
  const Ws s = carve(wsp, win);
  gradient_block(ip, is, valid, s);
  static const std::int16_t kIndex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  const int16x8_t tmask = vreinterpretq_s16_u16(
      vcltq_s16(vld1q_s16(kIndex), vdupq_n_s16(static_cast<std::int16_t>(s.tw))));
  // Rows carried from one template row to the next (the bottom row becomes the top row); slot
  // ng is the tail.
  Row ti[kMaxGroups + 1], tx[kMaxGroups + 1], ty[kMaxGroups + 1];
  const std::uint8_t* i0 = ip + is + 1;  // template row y: patch rows y+1, y+2 from column 1
  for (int g = 0; g <= s.ng; ++g) {
    ti[g] = u8_row(i0 + 8 * g);
    tx[g] = i16_row(s.bx + 8 * g);
    ty[g] = i16_row(s.by + 8 * g);
  }
  float32x4_t l11 = vdupq_n_f32(0), l12 = l11, l22 = l11;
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
      int32x4_t r1, r2, x1, x2, y1, y2;
      const Row bi = u8_row(i1 + x), bx = i16_row(gx1 + x), by = i16_row(gy1 + x);
      bilinear(ti[g], bi, w, r1, r2);
      bilinear(tx[g], bx, w, x1, x2);
      bilinear(ty[g], by, w, y1, y2);
      ti[g] = bi, tx[g] = bx, ty[g] = by;
      // Gradients: (sum + 2^13) >> 14, kept as int32 for the float sums.
      x1 = vrshrq_n_s32(x1, 14), x2 = vrshrq_n_s32(x2, 14);
      y1 = vrshrq_n_s32(y1, 14), y2 = vrshrq_n_s32(y2, 14);
      int16x8_t v = value8(r1, r2);
      int16x8_t vx = vcombine_s16(vmovn_s32(x1), vmovn_s32(x2));
      int16x8_t vy = vcombine_s16(vmovn_s32(y1), vmovn_s32(y2));
      if (g < s.ng) {
        vst1q_s16(iv + x, v);
        vst1q_s16(tgx + x, vx);
        vst1q_s16(tgy + x, vy);
        // Columns x..x+3, then x+4..x+7: the scalar order of the lanes.
        add_block(l11, l12, l22, x1, y1);
        add_block(l11, l12, l22, x2, y2);
        continue;
      }
      vst1q_s16(iv + x, vandq_s16(v, tmask));
      vst1q_s16(tgx + x, vandq_s16(vx, tmask));
      vst1q_s16(tgy + x, vandq_s16(vy, tmask));
      // The tail, row-major in float: the products are exact (|g| <= 4080), the sums are not.
      const float32x4_t fx1 = vcvtq_f32_s32(x1), fx2 = vcvtq_f32_s32(x2);
      const float32x4_t fy1 = vcvtq_f32_s32(y1), fy2 = vcvtq_f32_s32(y2);
      float p11[8], p12[8], p22[8];
      vst1q_f32(p11, vmulq_f32(fx1, fx1));
      vst1q_f32(p11 + 4, vmulq_f32(fx2, fx2));
      vst1q_f32(p12, vmulq_f32(fx1, fy1));
      vst1q_f32(p12 + 4, vmulq_f32(fx2, fy2));
      vst1q_f32(p22, vmulq_f32(fy1, fy1));
      vst1q_f32(p22 + 4, vmulq_f32(fy2, fy2));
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

// Lane k: d[k] * g[k] + d[k+4] * g[k+4] (exact int32), OpenCV's column-pair sum.
inline int32x4_t pair_sums(int16x8_t d, int16x8_t g) {
  return vmlal_s16(vmull_s16(vget_low_s16(d), vget_low_s16(g)), vget_high_s16(d), vget_high_s16(g));
}

// The float chains of the scalar order, from the stored differences (used when the exactness
// check fails).
void mismatch_float(const Ws& s, float* b) {
  float32x4_t px = vdupq_n_f32(0), py = px;
  float tx = 0, ty = 0;
  for (int y = 0; y < s.win; ++y) {
    const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int g = 0; g < s.ng; ++g) {
      const int16x8_t d = vld1q_s16(s.diff + o + 8 * g);
      px = vaddq_f32(px, vcvtq_f32_s32(pair_sums(d, vld1q_s16(s.tgx + o + 8 * g))));
      py = vaddq_f32(py, vcvtq_f32_s32(pair_sums(d, vld1q_s16(s.tgy + o + 8 * g))));
    }
    const std::int16_t* d = s.diff + o + 8 * s.ng;
    const std::int16_t* gx = s.tgx + o + 8 * s.ng;
    const std::int16_t* gy = s.tgy + o + 8 * s.ng;
    for (int c = 0; c < s.tw; ++c) {
      tx += static_cast<float>(d[c] * gx[c]);
      ty += static_cast<float>(d[c] * gy[c]);
    }
  }
  b[0] = combine(px, tx);
  b[1] = combine(py, ty);
}

int group_bound_bits(int ng) {
  int p = 2, l = 23;
  while (p < ng) p *= 2, --l;
  return l;
}

[[gnu::always_inline]] inline void mismatch_body(const std::uint8_t* jp, std::ptrdiff_t js,
                                                 int win, Weights16 w, void* wsp, float* b) {
  const Ws s = carve(wsp, win);
  const int l = group_bound_bits(s.ng);
  const int32x4_t bias = vdupq_n_s32(1 << l);
  int32x4_t sum_x = vdupq_n_s32(0), sum_y = sum_x;  // per lane totals over the groups
  int32x4_t bits = vdupq_n_s32(0);                  // OR of every biased running sum
  for (int g = 0; g < s.ng; ++g) {
    const int x = 8 * g;
    int32x4_t ax = bias, ay = bias, ox = vdupq_n_s32(0), oy = ox;
    Row top = u8_row(jp + x);
    for (int y = 0; y < win; ++y) {
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts + x;
      const Row bot = u8_row(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      int32x4_t r1, r2;
      bilinear(top, bot, w, r1, r2);
      top = bot;
      const int16x8_t d = vsubq_s16(value8(r1, r2), vld1q_s16(s.iv + o));
      vst1q_s16(s.diff + o, d);
      ax = vaddq_s32(ax, pair_sums(d, vld1q_s16(s.tgx + o)));
      ay = vaddq_s32(ay, pair_sums(d, vld1q_s16(s.tgy + o)));
      ox = vorrq_s32(ox, ax);
      oy = vorrq_s32(oy, ay);
    }
    sum_x = vaddq_s32(sum_x, vsubq_s32(ax, bias));
    sum_y = vaddq_s32(sum_y, vsubq_s32(ay, bias));
    bits = vorrq_s32(bits, vorrq_s32(ox, oy));
  }
  // The tail: single products per column (int32), one running sum per column, |.|'s maximum.
  int32x4_t vx0 = vdupq_n_s32(0), vx1 = vx0, vy0 = vx0, vy1 = vx0;
  int32x4_t nx0 = vx0, nx1 = vx0, ny0 = vx0, ny1 = vx0;
  {
    const int x = 8 * s.ng;
    Row top = u8_row(jp + x);
    for (int y = 0; y < win; ++y) {
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts + x;
      const Row bot = u8_row(jp + static_cast<std::ptrdiff_t>(y + 1) * js + x);
      int32x4_t r1, r2;
      bilinear(top, bot, w, r1, r2);
      top = bot;
      const int16x8_t d = vsubq_s16(value8(r1, r2), vld1q_s16(s.iv + o));
      vst1q_s16(s.diff + o, d);
      const int16x8_t gx = vld1q_s16(s.tgx + o), gy = vld1q_s16(s.tgy + o);
      vx0 = vmlal_s16(vx0, vget_low_s16(d), vget_low_s16(gx));
      vx1 = vmlal_s16(vx1, vget_high_s16(d), vget_high_s16(gx));
      vy0 = vmlal_s16(vy0, vget_low_s16(d), vget_low_s16(gy));
      vy1 = vmlal_s16(vy1, vget_high_s16(d), vget_high_s16(gy));
      nx0 = vmaxq_s32(nx0, vabsq_s32(vx0));
      nx1 = vmaxq_s32(nx1, vabsq_s32(vx1));
      ny0 = vmaxq_s32(ny0, vabsq_s32(vy0));
      ny1 = vmaxq_s32(ny1, vabsq_s32(vy1));
    }
  }
  // Tail chain: exact when sum_c M_c <= 2^24 and 2 max_c M_c <= 2^24 (a wrapped |.| is
  // negative, and the running sums grow by < 2^26 per row, so a huge value was seen first).
  const int32x4_t half = vdupq_n_s32(1 << 23);
  const uint32x4_t tail_big = vorrq_u32(vorrq_u32(vcgtq_s32(nx0, half), vcgtq_s32(nx1, half)),
                                        vorrq_u32(vcgtq_s32(ny0, half), vcgtq_s32(ny1, half)));
  const uint32x4_t group_big = vshrq_n_u32(vreinterpretq_u32_s32(bits), 1);
  const uint32x4_t group_high = vshlq_u32(group_big, vdupq_n_s32(-l));  // bits >> (l + 1)
  const bool exact = !any_set(tail_big) && !any_set(group_high) &&
                     lanes_sum(vaddq_s32(nx0, nx1)) <= (1 << 24) &&
                     lanes_sum(vaddq_s32(ny0, ny1)) <= (1 << 24);
  if (!exact) {
    mismatch_float(s, b);
    return;
  }
  b[0] = combine(vcvtq_f32_s32(sum_x), static_cast<float>(lanes_sum(vaddq_s32(vx0, vx1))));
  b[1] = combine(vcvtq_f32_s32(sum_y), static_cast<float>(lanes_sum(vaddq_s32(vy0, vy1))));
}

// ---------------------------------------------------------------------------------------------
// The kernels: the presets' window (21) compiled with its sizes known (groups, tail width,
// strides), as in lk_x86.h, so that the loops over groups unroll and the rows carried down the
// window can stay in registers instead of stack arrays; any other window runs the same code with
// the sizes read at run time. The arithmetic, and so the result, is the same.
inline constexpr int kCommonWindow = 21;

void prepare(const std::uint8_t* ip, std::ptrdiff_t is, int win, GradientBounds valid, Weights16 w,
             void* wsp, float* sums) {
  if (win == kCommonWindow) return prepare_body(ip, is, kCommonWindow, valid, w, wsp, sums);
  prepare_body(ip, is, win, valid, w, wsp, sums);
}

void mismatch(const std::uint8_t* jp, std::ptrdiff_t js, int win, Weights16 w, void* wsp,
              float* b) {
  if (win == kCommonWindow) return mismatch_body(jp, js, kCommonWindow, w, wsp, b);
  mismatch_body(jp, js, win, w, wsp, b);
}

// ---------------------------------------------------------------------------------------------
// pyrDown.

// Vertical [1 4 6 4 1] of 8 columns from x.
inline void vertical8(const std::uint8_t* const* r, int x, std::uint16_t* t) {
  const uint16x8_t s = vaddq_u16(vaddl_u8(vld1_u8(r[0] + x), vld1_u8(r[4] + x)),
                                 vaddq_u16(vshlq_n_u16(vaddl_u8(vld1_u8(r[1] + x), vld1_u8(r[3] + x)), 2),
                                           vmull_u8(vld1_u8(r[2] + x), vdup_n_u8(6))));
  vst1q_u16(t + x, s);
}

// Horizontal [1 4 6 4 1] at even columns: outputs ox..ox+7 from the sums t (t[-2..] valid).
// vld2 splits even (t[2x]) and odd (t[2x+1]) sums; every sum fits 16 bits (<= 65280).
inline void horizontal8(const std::uint16_t* t, int ox, std::uint8_t* out) {
  const uint16x8x2_t m = vld2q_u16(t + 2 * ox - 2);  // t[2x-2], t[2x-1]
  const uint16x8x2_t c = vld2q_u16(t + 2 * ox);      // t[2x], t[2x+1]
  const uint16x8x2_t n = vld2q_u16(t + 2 * ox + 2);  // t[2x+2]
  const uint16x8_t sum = vaddq_u16(vaddq_u16(m.val[0], n.val[0]),
                                   vaddq_u16(vshlq_n_u16(vaddq_u16(m.val[1], c.val[1]), 2),
                                             vmulq_n_u16(c.val[0], 6)));
  vst1_u8(out + ox, vrshrn_n_u16(sum, 8));
}

void pyr_down(const std::uint8_t* src, std::ptrdiff_t ss, int w, int h, std::uint8_t* dst,
              std::ptrdiff_t ds, std::uint16_t* tmp) {
  simd_pyr::pyr_down_rows<8>(src, ss, w, h, dst, ds, tmp, vertical8, horizontal8);
}

constexpr lk_driver::LkKernels kKernels = {"neon",    kReadSlack, &workspace_bytes,
                                           &prepare,  &mismatch,  &pyr_down};

}  // namespace

const lk_driver::LkKernels* lk_kernels() { return &kKernels; }

}  // namespace landsight::neon
