// fast/neon — FAST-9 segment test and score, 16 pixels of one row per NEON q register (one
// pixel per byte lane), for ARMv7 (Cortex-A8/A9, -mfpu=neon) and AArch64 alike: only intrinsics
// common to both are used (no vqtbl, vaddv, vmaxv). The shared driver (simd/fast_driver.h) does
// NMS and collection, with its portable span kernels.
//
// Lanes: lane j of a block holds pixel i + j. Circle pixel k of all 16 centres is one unaligned
// vld1q_u8 at center + i + offset[k] (any stride: offsets are per call). Per lane and circle
// pixel, saturated differences b_k = max(v_k - c, 0) and d_k = max(c - v_k, 0); M = max over the
// 16 cyclic 9-arcs of the arc's minimum, both polarities, via a sliding minimum (van Herk).
// "Corner" is M > t and the score is M - 1: the strict segment test and cv::FAST's score in one
// pass. A block first checks the compass pixels (0, 4, 8, 12 and 2, 6, 10, 14): every 9-arc holds
// two adjacent ones of each set, so a block where no lane has such pairs above t is skipped
// (then, per polarity still possible, the same for 1, 5, 9, 13 and 3, 7, 11, 15). Every block's
// scores (0 for non-corners) go to the dense score row; the blocks with a corner are the row's
// spans. Tails: widths that are not a multiple of 16 finish with one overlapping block ending at
// the last pixel (it rewrites the lanes already done with the same values; the driver's span
// kernels skip them); rows shorter than 16 pixels use the scalar kernels (the driver picks them).
// All loads stay inside columns x-3..x+3 of tested pixels, so never leave the image.
#include <arm_neon.h>

#include "core/backend_factories.h"
#include "simd/fast_driver.h"

namespace landsight::neon {
namespace {

constexpr int kLanes = 16;
constexpr int kN = fast_driver::kCircleSize;

// max over k of min(x[k], ..., x[k+8]), indices cyclic (x[16 + i] = x[i]). Van Herk /
// Gil-Werman sliding minimum: the extended sequence is cut into blocks [0,8], [9,17], [18,23];
// a window is a suffix minimum of one block and a prefix minimum of the next (57 ops, not the
// 80 of doubling).
[[gnu::always_inline]] inline uint8x16_t best_arc_min(const uint8x16_t* x) {
  auto e = [&](int i) { return x[i % kN]; };
  uint8x16_t suf_a[9], pre_b[9], suf_b[9], pre_c[6];
  suf_a[8] = e(8);
  for (int i = 7; i >= 0; --i) suf_a[i] = vminq_u8(e(i), suf_a[i + 1]);
  pre_b[0] = e(9);
  for (int i = 1; i < 9; ++i) pre_b[i] = vminq_u8(pre_b[i - 1], e(9 + i));
  suf_b[8] = e(17);
  for (int i = 7; i >= 1; --i) suf_b[i] = vminq_u8(e(9 + i), suf_b[i + 1]);
  pre_c[0] = e(18);
  for (int i = 1; i < 6; ++i) pre_c[i] = vminq_u8(pre_c[i - 1], e(18 + i));
  uint8x16_t best = vmaxq_u8(suf_a[0], pre_b[8]);  // windows 0 and 9
  for (int k = 1; k <= 8; ++k) best = vmaxq_u8(best, vminq_u8(suf_a[k], pre_b[k - 1]));  // [k, k+8]
  for (int k = 10; k <= 15; ++k) best = vmaxq_u8(best, vminq_u8(suf_b[k - 9], pre_c[k - 10]));
  return best;
}

bool any_lane(uint8x16_t v) {
  const uint8x8_t folded = vorr_u8(vget_low_u8(v), vget_high_u8(v));
  return vget_lane_u64(vreinterpret_u64_u8(folded), 0) != 0;
}

// Per lane, max over the adjacent pairs (s, s+4), (s+4, s+8), (s+8, s+12), (s+12, s) of the
// pair's minimum: every 9-arc holds one such pair of each residue class s mod 4, so the arc's
// minimum (and M) is at most this, for every s.
[[gnu::always_inline]] inline uint8x16_t pair_bound(const uint8x16_t* x, int s) {
  const uint8x16_t x0 = x[s], x1 = x[s + 4], x2 = x[s + 8], x3 = x[s + 12];
  return vmaxq_u8(vmaxq_u8(vminq_u8(x0, x1), vminq_u8(x1, x2)),
                  vmaxq_u8(vminq_u8(x2, x3), vminq_u8(x3, x0)));
}

[[gnu::always_inline]] inline bool any_above(uint8x16_t v, uint8x16_t t) {
  return any_lane(vcgtq_u8(v, t));
}

// The scores of pixels p .. p + 15: corner_score for corners, 0 for the others.
[[gnu::always_inline]] inline uint8x16_t block(const std::uint8_t* p, const std::ptrdiff_t* o,
                                               uint8x16_t t) {
  const uint8x16_t c = vld1q_u8(p);
  // Stage 1: residue classes 0 (the compass pixels 0, 4, 8, 12) and 2 (2, 6, 10, 14), both
  // polarities. A lane can be a corner of a polarity only if both bounds are above t.
  uint8x16_t b[kN], d[kN];
  for (int k = 0; k < kN; k += 2) {
    const uint8x16_t v = vld1q_u8(p + o[k]);
    b[k] = vqsubq_u8(v, c);
    d[k] = vqsubq_u8(c, v);
  }
  uint8x16_t pre_b = vminq_u8(pair_bound(b, 0), pair_bound(b, 2));
  uint8x16_t pre_d = vminq_u8(pair_bound(d, 0), pair_bound(d, 2));
  const bool need_bright = any_above(pre_b, t);
  const bool need_dark = any_above(pre_d, t);
  if (!need_bright && !need_dark) return vdupq_n_u8(0);
  // Stage 2, only for the polarities still possible: classes 1 and 3 as well, which rejects
  // many more blocks for 8 more loads; the differences are kept for the full test. A pixel is
  // never a corner of both polarities (9 + 9 > 16), so a polarity no lane can have adds nothing
  // to the score of a corner of the other one and is skipped.
  uint8x16_t m = vdupq_n_u8(0);
  if (need_bright) {
    for (int k = 1; k < kN; k += 2) b[k] = vqsubq_u8(vld1q_u8(p + o[k]), c);
    pre_b = vminq_u8(pre_b, vminq_u8(pair_bound(b, 1), pair_bound(b, 3)));
    if (any_above(pre_b, t)) m = best_arc_min(b);
  }
  if (need_dark) {
    for (int k = 1; k < kN; k += 2) d[k] = vqsubq_u8(c, vld1q_u8(p + o[k]));
    pre_d = vminq_u8(pre_d, vminq_u8(pair_bound(d, 1), pair_bound(d, 3)));
    if (any_above(pre_d, t)) m = vmaxq_u8(m, best_arc_min(d));
  }
  return vandq_u8(vcgtq_u8(m, t), vsubq_u8(m, vdupq_n_u8(1)));
}

int score_row(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count, int threshold,
              std::uint8_t* scores, std::int32_t* spans) {
  // The driver gives rows of at least kLanes pixels to this kernel.
  const uint8x16_t t = vdupq_n_u8(static_cast<std::uint8_t>(threshold));
  const int tail = count - kLanes;  // start of the last block, overlapping when count % 16 != 0
  int found = 0;
  for (int i = 0;; i += kLanes) {
    if (i > tail) i = tail;
    const uint8x16_t s = block(center + i, offsets, t);
    vst1q_u8(scores + i, s);
    spans[found] = i;
    found += any_lane(s) ? 1 : 0;
    if (i == tail) break;
  }
  return found;
}

}  // namespace

std::unique_ptr<FastStage> make_fast_stage() {
  return fast_driver::make_cpu_fast_stage({"neon", kLanes, &score_row,
                                           &fast_driver::nms_row_scalar,
                                           &fast_driver::collect_row_scalar});
}

}  // namespace landsight::neon
