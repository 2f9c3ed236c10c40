// fast/avx2 — FAST-9 segment test and score, 32 pixels of one row per AVX2 register (one pixel
// per byte lane), and the 3x3 suppression on the same 32-pixel spans; the shared driver
// (simd/fast_driver.h) runs the rows.
//
// Lanes: lane j of a block holds pixel i + j. Circle pixel k of all 32 centres is one unaligned
// 32-byte load at center + i + offset[k] (any stride works: offsets are per call). Differences
// are thresholded: b_k = v_k -sat (c +sat t) (brighter) and d_k = (c -sat t) -sat v_k (darker),
// so a lane is a corner iff M' = max over the 16 cyclic 9-arcs of the arc's minimum is > 0 for
// one polarity, and then its score is M' + t - 1 (cv::FAST's score: the plain arc minimum is
// M' + t because saturated subtraction commutes with min and max).
//
// A row takes two passes, because most 32-pixel blocks hold no corner but far fewer can be
// rejected by any cheap pre-test on a few circle pixels (a textured frame has some candidate
// in almost every block):
//  1. Every block: one polarity-blind test, "some 9-arc differs from the centre by more than t
//     everywhere", on u_k = (v_k - lo) -sat (hi - lo) (wrapping subtraction first), which is
//     nonzero exactly when v_k is outside [c - t, c + t]: 2 ops per circle pixel instead of 4 and
//     one arc pass instead of two. Its lane flags are stored in the score row (where the block's
//     scores will go) and the blocks with any flag are listed, with no branch on the data.
//  2. Each listed block: the exact bright M', and the dark one only if some flagged lane is no
//     bright corner (a pixel is never a corner of both polarities, 9 + 9 > 16); the scores
//     (0 for non-corners) overwrite the flags, and the blocks with a corner are the row's spans.
// The arc maximum of minima is 43 min/max ops (see best_arc_min). Suppression then looks only at
// the spans: 8 neighbour loads, 7 max, one compare per 32 pixels.
// Tails: widths that are not a multiple of 32 finish with one overlapping block ending at the
// last pixel (it recomputes, and rewrites with the same values, the lanes already done; the
// suppression and collection skip them); rows shorter than 32 pixels use the scalar kernels
// (the driver picks them). All loads stay inside columns x-3..x+3 of tested pixels, so never
// leave the image; score rows are read at i-1..i+32 of spans, inside the driver's rows.
#include <immintrin.h>

#include "core/backend_factories.h"
#include "simd/fast_driver.h"

namespace landsight::avx2 {
namespace {

using Vec = __m256i;
constexpr int kLanes = 32;
constexpr int kN = fast_driver::kCircleSize;

Vec load(const std::uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const Vec*>(p)); }
void store(std::uint8_t* p, Vec v) { _mm256_storeu_si256(reinterpret_cast<Vec*>(p), v); }
Vec vmin(Vec a, Vec b) { return _mm256_min_epu8(a, b); }
Vec vmax(Vec a, Vec b) { return _mm256_max_epu8(a, b); }
Vec vor(Vec a, Vec b) { return _mm256_or_si256(a, b); }
bool any(Vec v) { return !_mm256_testz_si256(v, v); }
// Bit j set when lane j is nonzero.
unsigned nonzero_bits(Vec v) {
  return ~static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi8(v, _mm256_setzero_si256())));
}

// max over k of min(x[k], ..., x[k+8]), indices cyclic. The arcs starting at 2m and 2m+1 share
// their 8 middle pixels, which the pairs p_j = min(x[2j+1], x[2j+2]), j = m .. m+3, cover: the
// better of the two is min(p_m, .., p_m+3, e_m) with e_m = max(x[2m], x[2m+9]). The arcs starting
// at 2m .. 2m+3 (m even) share 6: the best of the four is min(K, max(min(p_m, e_m),
// min(p_m+4, e_m+1))) with K = min(p_m+1, p_m+2, p_m+3). 43 ops (van Herk's sliding minimum
// takes 57). kFlags replaces the max by a bitwise or, for when only "is it nonzero" matters.
template <bool kFlags>
[[gnu::always_inline]] inline Vec arc_max_min(const Vec* x) {
  const auto join = [](Vec a, Vec b) { return kFlags ? vor(a, b) : vmax(a, b); };
  Vec p[8];
  for (int j = 0; j < 8; ++j) p[j] = vmin(x[2 * j + 1], x[(2 * j + 2) % kN]);
  const Vec k[4] = {vmin(vmin(p[1], p[2]), p[3]), vmin(vmin(p[3], p[4]), p[5]),
                    vmin(vmin(p[5], p[6]), p[7]), vmin(vmin(p[7], p[0]), p[1])};
  Vec best = _mm256_setzero_si256();
  for (int g = 0; g < 4; ++g) {
    const int m = 2 * g;
    const Vec left = vmin(p[m], join(x[2 * m], x[(2 * m + 9) % kN]));
    const Vec right = vmin(p[(m + 4) % 8], join(x[2 * m + 2], x[(2 * m + 11) % kN]));
    const Vec f = vmin(k[g], join(left, right));
    best = g == 0 ? f : join(best, f);
  }
  return best;
}
[[gnu::always_inline]] inline Vec best_arc_min(const Vec* x) { return arc_max_min<false>(x); }

// Pass 1 of one block: nonzero in the lanes with a 9-arc of circle pixels outside [lo, hi].
[[gnu::always_inline]] inline Vec differ_flags(const std::uint8_t* p, const std::ptrdiff_t* o,
                                               Vec t) {
  const Vec c = load(p);
  const Vec hi = _mm256_adds_epu8(c, t), lo = _mm256_subs_epu8(c, t);
  const Vec range = _mm256_sub_epi8(hi, lo);
  Vec u[kN];
  for (int k = 0; k < kN; ++k) u[k] = _mm256_subs_epu8(_mm256_sub_epi8(load(p + o[k]), lo), range);
  return arc_max_min<true>(u);
}

// Pass 2 of one flagged block: the scores (0 for non-corners). `flagged`: pass 1's lane bits.
[[gnu::always_inline]] inline Vec block_scores(const std::uint8_t* p, const std::ptrdiff_t* o,
                                               Vec t, unsigned flagged) {
  const Vec c = load(p);
  const Vec hi = _mm256_adds_epu8(c, t), lo = _mm256_subs_epu8(c, t);
  Vec x[kN];
  for (int k = 0; k < kN; ++k) x[k] = _mm256_subs_epu8(load(p + o[k]), hi);
  Vec m = best_arc_min(x);
  if ((flagged & ~nonzero_bits(m)) != 0) {
    for (int k = 0; k < kN; ++k) x[k] = _mm256_subs_epu8(lo, load(p + o[k]));
    m = vmax(m, best_arc_min(x));
  }
  const Vec score = _mm256_add_epi8(m, _mm256_sub_epi8(t, _mm256_set1_epi8(1)));
  return _mm256_andnot_si256(_mm256_cmpeq_epi8(m, _mm256_setzero_si256()), score);
}

int score_row(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count, int threshold,
              std::uint8_t* scores, std::int32_t* spans) {
  // The driver gives rows of at least kLanes pixels to this kernel.
  const Vec t = _mm256_set1_epi8(static_cast<char>(threshold));
  const int tail = count - kLanes;  // start of the last block, overlapping when count % 32 != 0
  // Pass 1: flags into the score row, flagged blocks into spans (branch-free).
  int listed = 0;
  for (int i = 0;; i += kLanes) {
    if (i > tail) i = tail;
    const Vec f = differ_flags(center + i, offsets, t);
    store(scores + i, f);
    spans[listed] = i;
    listed += any(f) ? 1 : 0;
    if (i == tail) break;
  }
  // Pass 2, in place: the blocks with a corner stay in spans.
  int found = 0;
  for (int q = 0; q < listed; ++q) {
    const int i = spans[q];
    const Vec s = block_scores(center + i, offsets, t, nonzero_bits(load(scores + i)));
    store(scores + i, s);
    spans[found] = i;
    found += any(s) ? 1 : 0;
  }
  return found;
}

// Lanes of the span at `start` not covered by the span before it (which ended at `next`).
unsigned fresh_lanes(int start, int next) {
  return start >= next ? ~0u : ~0u << (next - start);  // next - start < 32
}

int emit(unsigned mask, Vec s, int x, int y, Corner* out, int n) {
  alignas(32) std::uint8_t lane[kLanes];
  _mm256_store_si256(reinterpret_cast<Vec*>(lane), s);
  while (mask != 0) {
    const int j = __builtin_ctz(mask);
    out[n++] = Corner{x + j, y, lane[j]};
    mask &= mask - 1;
  }
  return n;
}

int nms_row(const std::uint8_t* above, const std::uint8_t* mid, const std::uint8_t* below,
            const std::int32_t* spans, int nspans, int /*span_width*/, int x0, int y,
            Corner* out) {
  int n = 0;
  int next = 0;
  for (int q = 0; q < nspans; ++q) {
    const int i = spans[q];
    const Vec s = load(mid + i);
    const Vec row_max = vmax(load(mid + i - 1), load(mid + i + 1));
    const Vec above_max = vmax(vmax(load(above + i - 1), load(above + i)), load(above + i + 1));
    const Vec below_max = vmax(vmax(load(below + i - 1), load(below + i)), load(below + i + 1));
    const Vec neighbours = vmax(row_max, vmax(above_max, below_max));
    // s > every neighbour (then also s > 0: a corner).
    const unsigned keep = nonzero_bits(_mm256_subs_epu8(s, neighbours)) & fresh_lanes(i, next);
    n = emit(keep, s, i + x0, y, out, n);
    next = i + kLanes;
  }
  return n;
}

int collect_row(const std::uint8_t* row, const std::int32_t* spans, int nspans,
                int /*span_width*/, int x0, int y, Corner* out) {
  int n = 0;
  int next = 0;
  for (int q = 0; q < nspans; ++q) {
    const int i = spans[q];
    const Vec s = load(row + i);
    n = emit(nonzero_bits(s) & fresh_lanes(i, next), s, i + x0, y, out, n);
    next = i + kLanes;
  }
  return n;
}

}  // namespace

std::unique_ptr<FastStage> make_fast_stage() {
  return fast_driver::make_cpu_fast_stage({"avx2", kLanes, &score_row, &nms_row, &collect_row});
}

}  // namespace landsight::avx2
