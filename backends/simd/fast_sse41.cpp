// fast/sse41 — FAST-9 segment test and score, 16 pixels of one row per SSE register (one pixel
// per byte lane); the shared driver (simd/fast_driver.h) does NMS and collection.
//
// Lanes: lane j of a block holds pixel i + j. Circle pixel k of all 16 centres is one unaligned
// 16-byte load at center + i + offset[k] (any stride works: offsets are per call). Per lane and
// circle pixel, saturated differences b_k = max(v_k - c, 0) (brighter) and d_k = max(c - v_k, 0)
// (darker). M = max over the 16 cyclic 9-arcs of the arc's minimum, for both polarities, via
// a sliding minimum (van Herk). Then "corner" is M > t and the score is M - 1,
// which is exactly the segment test (strict comparisons) and cv::FAST's score in one pass.
// A block first checks the compass pixels (0, 4, 8, 12 and 2, 6, 10, 14): every 9-arc holds two
// adjacent ones of each set, so a block where no lane has such pairs above t is skipped; then,
// per polarity still possible, the same for 1, 5, 9, 13 and 3, 7, 11, 15.
// Tails: widths that are not a multiple of 16 finish with one overlapping block ending at the
// last pixel (lanes already done are masked off); rows shorter than 16 pixels use the scalar
// kernel. All loads stay inside columns x-3..x+3 of tested pixels, so never leave the image.
#include <immintrin.h>

#include "core/backend_factories.h"
#include "simd/fast_driver.h"

namespace landsight::sse41 {
namespace {

using Vec = __m128i;
constexpr int kLanes = 16;
constexpr int kN = fast_driver::kCircleSize;

Vec load(const std::uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const Vec*>(p)); }

// max over k of min(x[k], ..., x[k+8]), indices cyclic (x[16 + i] = x[i]). Van Herk /
// Gil-Werman sliding minimum: the extended sequence is cut into blocks [0,8], [9,17], [18,23];
// a window is a suffix minimum of one block and a prefix minimum of the next (57 ops, not the
// 80 of doubling).
[[gnu::always_inline]] inline Vec best_arc_min(const Vec* x) {
  auto e = [&](int i) { return x[i % kN]; };
  Vec suf_a[9], pre_b[9], suf_b[9], pre_c[6];
  suf_a[8] = e(8);
  for (int i = 7; i >= 0; --i) suf_a[i] = _mm_min_epu8(e(i), suf_a[i + 1]);
  pre_b[0] = e(9);
  for (int i = 1; i < 9; ++i) pre_b[i] = _mm_min_epu8(pre_b[i - 1], e(9 + i));
  suf_b[8] = e(17);
  for (int i = 7; i >= 1; --i) suf_b[i] = _mm_min_epu8(e(9 + i), suf_b[i + 1]);
  pre_c[0] = e(18);
  for (int i = 1; i < 6; ++i) pre_c[i] = _mm_min_epu8(pre_c[i - 1], e(18 + i));
  Vec best = _mm_max_epu8(suf_a[0], pre_b[8]);  // windows 0 and 9
  for (int k = 1; k <= 8; ++k)
    best = _mm_max_epu8(best, _mm_min_epu8(suf_a[k], pre_b[k - 1]));  // [k, k+8]
  for (int k = 10; k <= 15; ++k)
    best = _mm_max_epu8(best, _mm_min_epu8(suf_b[k - 9], pre_c[k - 10]));
  return best;
}

// Per lane, max over the adjacent pairs (s, s+4), (s+4, s+8), (s+8, s+12), (s+12, s) of the
// pair's minimum: every 9-arc holds one such pair of each residue class s mod 4, so the arc's
// minimum (and M) is at most this, for every s.
[[gnu::always_inline]] inline Vec pair_bound(const Vec* x, int s) {
  const Vec x0 = x[s], x1 = x[s + 4], x2 = x[s + 8], x3 = x[s + 12];
  return _mm_max_epu8(_mm_max_epu8(_mm_min_epu8(x0, x1), _mm_min_epu8(x1, x2)),
                      _mm_max_epu8(_mm_min_epu8(x2, x3), _mm_min_epu8(x3, x0)));
}

[[gnu::always_inline]] inline bool any_above(Vec v, Vec t) {
  const Vec a = _mm_subs_epu8(v, t);
  return !_mm_testz_si128(a, a);
}

// Bit j set when pixel p + j is a corner; its score goes to score[j].
[[gnu::always_inline]] inline unsigned block(const std::uint8_t* p, const std::ptrdiff_t* o,
                                             Vec t, std::uint8_t* score) {
  const Vec c = load(p);
  // Stage 1: residue classes 0 (the compass pixels 0, 4, 8, 12) and 2 (2, 6, 10, 14), both
  // polarities. A lane can be a corner of a polarity only if both bounds are above t.
  Vec b[kN], d[kN];
  for (int k = 0; k < kN; k += 2) {
    const Vec v = load(p + o[k]);
    b[k] = _mm_subs_epu8(v, c);
    d[k] = _mm_subs_epu8(c, v);
  }
  Vec pre_b = _mm_min_epu8(pair_bound(b, 0), pair_bound(b, 2));
  Vec pre_d = _mm_min_epu8(pair_bound(d, 0), pair_bound(d, 2));
  const bool need_bright = any_above(pre_b, t);
  const bool need_dark = any_above(pre_d, t);
  if (!need_bright && !need_dark) return 0;
  // Stage 2, only for the polarities still possible: classes 1 and 3 as well, which rejects
  // many more blocks for 8 more loads; the differences are kept for the full test. A pixel is
  // never a corner of both polarities (9 + 9 > 16), so a polarity no lane can have adds nothing
  // to the score of a corner of the other one and is skipped.
  Vec m = _mm_setzero_si128();
  if (need_bright) {
    for (int k = 1; k < kN; k += 2) b[k] = _mm_subs_epu8(load(p + o[k]), c);
    pre_b = _mm_min_epu8(pre_b, _mm_min_epu8(pair_bound(b, 1), pair_bound(b, 3)));
    if (any_above(pre_b, t)) m = best_arc_min(b);
  }
  if (need_dark) {
    for (int k = 1; k < kN; k += 2) d[k] = _mm_subs_epu8(c, load(p + o[k]));
    pre_d = _mm_min_epu8(pre_d, _mm_min_epu8(pair_bound(d, 1), pair_bound(d, 3)));
    if (any_above(pre_d, t)) m = _mm_max_epu8(m, best_arc_min(d));
  }
  const Vec not_corner = _mm_cmpeq_epi8(_mm_subs_epu8(m, t), _mm_setzero_si128());
  const unsigned mask = ~static_cast<unsigned>(_mm_movemask_epi8(not_corner)) & 0xFFFFu;
  if (mask != 0) _mm_storeu_si128(reinterpret_cast<Vec*>(score), _mm_sub_epi8(m, _mm_set1_epi8(1)));
  return mask;
}

int emit(unsigned mask, int base, const std::uint8_t* block_scores, std::int32_t* xs,
         std::uint8_t* scores, int found) {
  while (mask != 0) {
    const int j = __builtin_ctz(mask);
    xs[found] = base + j;
    scores[found++] = block_scores[j];
    mask &= mask - 1;
  }
  return found;
}

int detect_row(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count, int threshold,
               std::int32_t* xs, std::uint8_t* scores) {
  if (count < kLanes) {
    return fast_driver::detect_row_scalar(center, offsets, count, threshold, xs, scores);
  }
  const Vec t = _mm_set1_epi8(static_cast<char>(threshold));
  alignas(16) std::uint8_t block_scores[kLanes];
  int found = 0;
  int i = 0;
  for (; i + kLanes <= count; i += kLanes) {
    const unsigned mask = block(center + i, offsets, t, block_scores);
    found = emit(mask, i, block_scores, xs, scores, found);
  }
  if (i < count) {
    const int start = count - kLanes;  // overlaps the last full block
    const unsigned fresh = ~0u << (i - start);
    const unsigned mask = block(center + start, offsets, t, block_scores) & fresh;
    found = emit(mask, start, block_scores, xs, scores, found);
  }
  return found;
}

}  // namespace

std::unique_ptr<FastStage> make_fast_stage() {
  return fast_driver::make_cpu_fast_stage("sse41", &detect_row);
}

}  // namespace landsight::sse41
