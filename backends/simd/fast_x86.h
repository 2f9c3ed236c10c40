// The x86 fast kernels (simd/fast_driver.h), written once over the vector width: fast/sse41
// runs them with 16 pixels per register, fast/avx2 with 32 (x86_vec_flow.h; the file of each
// target defines LANDSIGHT_X86_TARGET and instantiates them, see there for why).
//
// FAST-9 segment test and score, one pixel per byte lane, and the 3x3 suppression on the same
// spans of kBytes pixels; the shared driver runs the rows.
//
// Lanes: lane j of a block holds pixel i + j. Circle pixel k of all the block's centres is one
// unaligned load at center + i + offset[k] (any stride works: offsets are per call). Differences
// are thresholded: b_k = v_k -sat (c +sat t) (brighter) and d_k = (c -sat t) -sat v_k (darker),
// so a lane is a corner iff M' = max over the 16 cyclic 9-arcs of the arc's minimum is > 0 for
// one polarity, and then its score is M' + t - 1 (cv::FAST's score: the plain arc minimum is
// M' + t because saturated subtraction commutes with min and max).
//
// A row takes two passes, because most blocks hold no corner but far fewer can be rejected by
// any cheap pre-test on a few circle pixels (a textured frame has some candidate in almost every
// block):
//  1. Every block: one polarity-blind test, "some 9-arc differs from the centre by more than t
//     everywhere", on u_k = (v_k - lo) -sat (hi - lo) (wrapping subtraction first), which is
//     nonzero exactly when v_k is outside [c - t, c + t]: 2 ops per circle pixel instead of 4 and
//     one arc pass instead of two. Its lane flags are stored in the score row (where the block's
//     scores will go) and the blocks with any flag are listed, with no branch on the data.
//  2. Each listed block: the exact bright M', and the dark one only if some flagged lane is no
//     bright corner (a pixel is never a corner of both polarities, 9 + 9 > 16); the scores
//     (0 for non-corners) overwrite the flags, and the blocks with a corner are the row's spans.
// The arc maximum of minima is 43 min/max ops (see arc_max_min). Suppression then looks only at
// the spans: 8 neighbour loads, 7 max, one compare per block.
// Tails: widths that are not a multiple of the block finish with one overlapping block ending at
// the last pixel (it recomputes, and rewrites with the same values, the lanes already done; the
// suppression and collection skip them); rows shorter than a block use the scalar kernels (the
// driver picks them). All loads stay inside columns x-3..x+3 of tested pixels, so never leave
// the image; score rows are read at i-1..i+kBytes of spans, inside the driver's rows.
#pragma once

#include <cstdint>

#include "simd/fast_driver.h"
#include "simd/x86_vec_flow.h"

namespace landsight::LANDSIGHT_X86_TARGET {
namespace {
namespace fast_x86 {

constexpr int kN = fast_driver::kCircleSize;

// Bit j set when lane j is nonzero.
template <class W>
[[gnu::always_inline]] inline unsigned nonzero_bits(typename W::V v) {
  return ~W::movemask8(W::cmpeq8(v, W::zero())) & W::kByteMask;
}

// max over k of min(x[k], ..., x[k+8]), indices cyclic. The arcs starting at 2m and 2m+1 share
// their 8 middle pixels, which the pairs p_j = min(x[2j+1], x[2j+2]), j = m .. m+3, cover: the
// better of the two is min(p_m, .., p_m+3, e_m) with e_m = max(x[2m], x[2m+9]). The arcs starting
// at 2m .. 2m+3 (m even) share 6: the best of the four is min(K, max(min(p_m, e_m),
// min(p_m+4, e_m+1))) with K = min(p_m+1, p_m+2, p_m+3). 43 ops (van Herk's sliding minimum
// takes 57). kFlags replaces the max by a bitwise or, for when only "is it nonzero" matters.
template <class W, bool kFlags>
[[gnu::always_inline]] inline typename W::V arc_max_min(const typename W::V* x) {
  using V = typename W::V;
  const auto join = [](V a, V b) { return kFlags ? W::or_(a, b) : W::max_u8(a, b); };
  V p[8];
  for (int j = 0; j < 8; ++j) p[j] = W::min_u8(x[2 * j + 1], x[(2 * j + 2) % kN]);
  const V k[4] = {W::min_u8(W::min_u8(p[1], p[2]), p[3]), W::min_u8(W::min_u8(p[3], p[4]), p[5]),
                  W::min_u8(W::min_u8(p[5], p[6]), p[7]), W::min_u8(W::min_u8(p[7], p[0]), p[1])};
  V best = W::zero();
  for (int g = 0; g < 4; ++g) {
    const int m = 2 * g;
    const V left = W::min_u8(p[m], join(x[2 * m], x[(2 * m + 9) % kN]));
    const V right = W::min_u8(p[(m + 4) % 8], join(x[2 * m + 2], x[(2 * m + 11) % kN]));
    const V f = W::min_u8(k[g], join(left, right));
    best = g == 0 ? f : join(best, f);
  }
  return best;
}

// Pass 1 of one block: nonzero in the lanes with a 9-arc of circle pixels outside [lo, hi].
template <class W>
[[gnu::always_inline]] inline typename W::V differ_flags(const std::uint8_t* p,
                                                         const std::ptrdiff_t* o, typename W::V t) {
  using V = typename W::V;
  const V c = W::load(p);
  const V hi = W::adds_u8(c, t), lo = W::subs_u8(c, t);
  const V range = W::sub8(hi, lo);
  V u[kN];
  for (int k = 0; k < kN; ++k) u[k] = W::subs_u8(W::sub8(W::load(p + o[k]), lo), range);
  return arc_max_min<W, true>(u);
}

// Pass 2 of one flagged block: the scores (0 for non-corners). `flagged`: pass 1's lane bits.
template <class W>
[[gnu::always_inline]] inline typename W::V block_scores(const std::uint8_t* p,
                                                         const std::ptrdiff_t* o, typename W::V t,
                                                         unsigned flagged) {
  using V = typename W::V;
  const V c = W::load(p);
  const V hi = W::adds_u8(c, t), lo = W::subs_u8(c, t);
  V x[kN];
  for (int k = 0; k < kN; ++k) x[k] = W::subs_u8(W::load(p + o[k]), hi);
  V m = arc_max_min<W, false>(x);
  if ((flagged & ~nonzero_bits<W>(m)) != 0) {
    for (int k = 0; k < kN; ++k) x[k] = W::subs_u8(lo, W::load(p + o[k]));
    m = W::max_u8(m, arc_max_min<W, false>(x));
  }
  const V score = W::add8(m, W::sub8(t, W::set1_8(1)));
  return W::andnot(W::cmpeq8(m, W::zero()), score);
}

template <class W>
int score_row(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count, int threshold,
              std::uint8_t* scores, std::int32_t* spans) {
  using V = typename W::V;
  // The driver gives rows of at least kBytes pixels to this kernel.
  const V t = W::set1_8(threshold);
  const int tail = count - W::kBytes;  // start of the last block, overlapping when needed
  // Pass 1: flags into the score row, flagged blocks into spans (branch-free).
  int listed = 0;
  for (int i = 0;; i += W::kBytes) {
    if (i > tail) i = tail;
    const V f = differ_flags<W>(center + i, offsets, t);
    W::store(scores + i, f);
    spans[listed] = i;
    listed += W::all_zero(f) ? 0 : 1;
    if (i == tail) break;
  }
  // Pass 2, in place: the blocks with a corner stay in spans.
  int found = 0;
  for (int q = 0; q < listed; ++q) {
    const int i = spans[q];
    const V s = block_scores<W>(center + i, offsets, t, nonzero_bits<W>(W::load(scores + i)));
    W::store(scores + i, s);
    spans[found] = i;
    found += W::all_zero(s) ? 0 : 1;
  }
  return found;
}

// Lanes of the span at `start` not covered by the span before it (which ended at `next`).
inline unsigned fresh_lanes(int start, int next) {
  return start >= next ? ~0u : ~0u << (next - start);  // next - start < kBytes <= 32
}

template <class W>
int emit(unsigned mask, typename W::V s, int x, int y, Corner* out, int n) {
  alignas(W::kBytes) std::uint8_t lane[W::kBytes];
  W::store_aligned(lane, s);
  while (mask != 0) {
    const int j = __builtin_ctz(mask);
    out[n++] = Corner{x + j, y, lane[j]};
    mask &= mask - 1;
  }
  return n;
}

template <class W>
int nms_row(const std::uint8_t* above, const std::uint8_t* mid, const std::uint8_t* below,
            const std::int32_t* spans, int nspans, int /*span_width*/, int x0, int y, Corner* out) {
  using V = typename W::V;
  int n = 0;
  int next = 0;
  for (int q = 0; q < nspans; ++q) {
    const int i = spans[q];
    const V s = W::load(mid + i);
    const V row_max = W::max_u8(W::load(mid + i - 1), W::load(mid + i + 1));
    const V above_max =
        W::max_u8(W::max_u8(W::load(above + i - 1), W::load(above + i)), W::load(above + i + 1));
    const V below_max =
        W::max_u8(W::max_u8(W::load(below + i - 1), W::load(below + i)), W::load(below + i + 1));
    const V neighbours = W::max_u8(row_max, W::max_u8(above_max, below_max));
    // s > every neighbour (then also s > 0: a corner).
    const unsigned keep = nonzero_bits<W>(W::subs_u8(s, neighbours)) & fresh_lanes(i, next);
    n = emit<W>(keep, s, i + x0, y, out, n);
    next = i + W::kBytes;
  }
  return n;
}

template <class W>
int collect_row(const std::uint8_t* row, const std::int32_t* spans, int nspans, int /*span_width*/,
                int x0, int y, Corner* out) {
  int n = 0;
  int next = 0;
  for (int q = 0; q < nspans; ++q) {
    const int i = spans[q];
    const typename W::V s = W::load(row + i);
    n = emit<W>(nonzero_bits<W>(s) & fresh_lanes(i, next), s, i + x0, y, out, n);
    next = i + W::kBytes;
  }
  return n;
}

// The driver's kernel table for W.
template <class W>
fast_driver::CpuKernels kernels(const char* name) {
  return {name, W::kBytes, &score_row<W>, &nms_row<W>, &collect_row<W>};
}

}  // namespace fast_x86
}  // namespace
}  // namespace landsight::LANDSIGHT_X86_TARGET
