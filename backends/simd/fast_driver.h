// Shared CPU driver of the `fast` stage: every CPU backend (scalar, sse41, avx2, neon) is this
// one driver plus a small inner kernel that runs the segment test along one row.
//
// Split of work:
//  - The kernel (DetectRowFn) classifies `count` consecutive pixels of one row and writes the
//    indices (relative to `center`, ascending) and scores of those that pass the full FAST-9
//    segment test. Only this part differs per backend (vector width, compass pre-test, tail).
//    Vector kernels get test and score in one pass: with M = max over 9-arcs of the arc's
//    smallest saturated difference, a pixel is a corner iff M > t, and its score is M - 1.
//  - The driver (row loop over rows 3..H-4, 3x3 non-maximum suppression over a ring of 3 score
//    rows, collection sorted by (y, x), no allocation in run()) is generic code, compiled once,
//    in backends/scalar/fast_scalar.cpp.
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

// Segment test of pixels center[0 .. count-1] of one row. `offsets[k]` is the byte offset of
// circle pixel k from its centre (dx + dy * stride). Writes the indices i of the corners, in
// ascending order, to xs and their scores (corner_score) to scores (room for `count` each) and
// returns how many. threshold is 1..254; a pixel is a corner when 9 contiguous circle pixels
// are all > c + threshold or all < c - threshold.
using DetectRowFn = int (*)(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                            int threshold, std::int32_t* xs, std::uint8_t* scores);

// The portable kernel: the scalar backend's, and the short-row fallback of the vector kernels.
int detect_row_scalar(const std::uint8_t* center, const std::ptrdiff_t* offsets, int count,
                      int threshold, std::int32_t* xs, std::uint8_t* scores);

// cv::FAST's score of one pixel (KeyPoint::response with nonmaxSuppression): with M the largest,
// over all 9-arcs and both polarities, of the smallest |I(p) - I(circle)| on the arc, the score
// is M - 1 = the largest threshold at which p is still a corner. For a corner found at
// threshold t it is >= t; it is at most 254.
int corner_score(const std::uint8_t* center, const std::ptrdiff_t* offsets);

// The driver with `detect` as its inner kernel; name() returns "fast/<backend_name>".
// `backend_name` must be a string literal (it is kept, not copied).
std::unique_ptr<FastStage> make_cpu_fast_stage(const char* backend_name, DetectRowFn detect);

}  // namespace landsight::fast_driver
