// Shared CPU driver of the `fast` stage: every CPU backend (scalar, sse41, avx2, neon) is this
// one driver plus three small per-row kernels (CpuKernels).
//
// Split of work:
//  - score_row classifies the `count` pixels of one row and writes a dense row of scores: the
//    FAST score of each corner, 0 elsewhere (a corner's score is >= threshold >= 1, so 0 is free).
//    It also lists "spans": starts of windows of span_width pixels that together hold every
//    corner of the row (ascending; a vector backend's tail window may overlap the one before).
//    Vector kernels get test and score in one pass: with M = max over 9-arcs of the arc's
//    smallest saturated difference, a pixel is a corner iff M > t, and its score is M - 1.
//  - nms_row / collect_row turn the dense rows into corners, looking only inside the spans:
//    3x3 non-maximum suppression over three score rows, or every corner of one row.
//  - The driver (row loop over rows 3..H-4, a ring of 3 dense score rows with zero borders,
//    collection sorted by (y, x), no allocation in run()) is generic code, compiled once, in
//    backends/scalar/fast_scalar.cpp, as are the portable kernels that the scalar backend uses and
//    that every vector backend falls back to for rows shorter than its span width.
//
// Why plain function pointers and not a driver template instantiated per backend: the SIMD
// files are compiled with -msse4.1 / -mavx2. A template instantiated there would also
// instantiate std::vector, std::fill, std::string, ... as inline (COMDAT) functions compiled
// with those flags, and the linker may keep that copy for the generic callers too: AVX2
// instructions in code that must run on any x86-64. So this header has only declarations and
// constant data, and the SIMD files define their kernels in their own namespaces and export
// nothing but plain functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "landsight/fast.h"

namespace landsight::fast_driver {

// The 16-pixel Bresenham circle of radius 3 in cyclic order (dx, dy), as cv::FAST orders it.
// Indices 0, 4, 8, 12 are the compass pixels: every 9-arc holds two adjacent ones.
inline constexpr int kCircleSize = 16;
inline constexpr int kArc = 9;     // contiguous circle pixels needed (FAST-9)
inline constexpr int kBorder = 3;  // pixels this close to the image border are never tested
inline constexpr std::array<std::array<int, 2>, kCircleSize> kCircle = {{{0, 3},
                                                                         {1, 3},
                                                                         {2, 2},
                                                                         {3, 1},
                                                                         {3, 0},
                                                                         {3, -1},
                                                                         {2, -2},
                                                                         {1, -3},
                                                                         {0, -3},
                                                                         {-1, -3},
                                                                         {-2, -2},
                                                                         {-3, -1},
                                                                         {-3, 0},
                                                                         {-3, 1},
                                                                         {-2, 2},
                                                                         {-1, 3}}};

// Scores pixels center[0 .. count-1] of one row. `offsets[k]` is the byte offset of circle pixel
// k from its centre (dx + dy * stride). threshold is 1..254; a pixel is a corner when 9
// contiguous circle pixels are all > c + threshold or all < c - threshold. Writes scores[i] =
// corner_score of pixel i for corners and 0 for the others, for every i in [0, count), and
// nothing outside that range. Writes to spans the starts i (ascending) of windows [i, i + w) of
// the backend's span width w that together hold every corner (room for count + 1 entries) and
// returns how many. A window may overlap the one before it; every window lies in [0, count).
using ScoreRowFn = int (*)(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                           int threshold, std::uint8_t* scores, std::int32_t* spans);

// The corners of one scored row, from its spans (nspans windows of span_width pixels, as
// score_row wrote them), in ascending x, each once even where windows overlap; writes them to out
// as Corner{x + x0, y, score} and returns how many. `mid` is the row (index i as in score_row).
// nms_row keeps a corner only when its score is strictly greater than each of its 8 neighbours';
// for a span starting at i it reads indices i - 1 .. i + span_width of above, mid and below, so
// the rows need one more score on each side (0: pixels that are never tested are no corners).
using NmsRowFn = int (*)(const std::uint8_t* above, const std::uint8_t* mid,
                         const std::uint8_t* below, const std::int32_t* spans, int nspans,
                         int span_width, int x0, int y, Corner* out);
using CollectRowFn = int (*)(const std::uint8_t* row, const std::int32_t* spans, int nspans,
                             int span_width, int x0, int y, Corner* out);

struct CpuKernels {
  const char* backend_name;  // a string literal (kept, not copied); name() is "fast/<this>"
  int span_width;            // the pixels of one span; rows shorter than this use the scalar set
  ScoreRowFn score_row;
  NmsRowFn nms_row;
  CollectRowFn collect_row;
};

// The portable kernels: the scalar backend's (span width 1, one span per corner), and the
// short-row fallback of the vector backends. nms_row_scalar and collect_row_scalar take spans of
// any width and are what a vector backend without its own uses.
int score_row_scalar(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                     int threshold, std::uint8_t* scores, std::int32_t* spans);
int nms_row_scalar(const std::uint8_t* above, const std::uint8_t* mid, const std::uint8_t* below,
                   const std::int32_t* spans, int nspans, int span_width, int x0, int y,
                   Corner* out);
int collect_row_scalar(const std::uint8_t* row, const std::int32_t* spans, int nspans,
                       int span_width, int x0, int y, Corner* out);

// cv::FAST's score of one pixel (KeyPoint::response with nonmaxSuppression): with M the largest,
// over all 9-arcs and both polarities, of the smallest |I(p) - I(circle)| on the arc, the score
// is M - 1 = the largest threshold at which p is still a corner. For a corner found at
// threshold t it is >= t; it is at most 254.
int corner_score(const std::uint8_t* center, const std::ptrdiff_t* offsets);

// The driver with `kernels`; name() returns "fast/<backend_name>".
std::unique_ptr<FastStage> make_cpu_fast_stage(const CpuKernels& kernels);

}  // namespace landsight::fast_driver
