// The work one call of a stage does, counted from the algorithm and its parameters (not
// measured): arithmetic operations and the bytes it must move between the core and memory.
// The benchmarks attach these as the counters `ops` and `bytes` (per iteration), and
// scripts/bench-table.py divides them by the measured time to give each backend's achieved
// rate and its share of this machine's limits (the roofline: min(peak ops, bandwidth x ops /
// bytes)). bench/WORK.md derives every formula; the comments below say what each term counts.
//
// Conventions (the same for every stage):
//  - An operation is one arithmetic or compare operation on one element of the stage's own
//    type: a multiply-add counts as two. The element type decides which peak the table compares
//    with (op_class below): u8 for FAST, f32 for LK, f64 for the fit, i16 for textons and
//    segmentation (the nearest-texton distances: a 16-bit multiply-add per value).
//  - Counts are lower bounds of what an implementation has to do: data-dependent extras that
//    the parameters do not fix (FAST's arc test and score on candidates, LK iterations beyond
//    the first, the fit's rank checks) are left out, so a share of the limit is a lower bound.
//  - Bytes count each input read once and each output written once (compulsory traffic): what
//    the stage must move even with a perfect cache. Re-reads that a cache serves are not counted.
//  - Segmentation (exact mode) counts the brute-force work: every texton at every position.
//    The stage rules most textons out with lower bounds, so its achieved "rate" is the rate of
//    brute-force work it replaced, and can exceed the hardware's peak.
#pragma once

#include <string_view>

namespace landsight::bench {

struct Work {
  double ops = 0;    // operations per call
  double bytes = 0;  // bytes read + written per call
};

// The element type whose peak a stage is compared with.
enum class OpClass { u8, i16, f32, f64 };
std::string_view op_class_name(OpClass c);  // "u8", "i16", "f32", "f64"

// FAST-9 on a w x h grey image that yields `corners` corners after non-maximum suppression.
Work fast_work(int w, int h, double corners);

// Pyramidal LK of `points` points between two w x h frames: `levels` levels above the base,
// a window x window window; one iteration per level counted (the minimum).
Work lk_work(int w, int h, int levels, int window, double points);

// RANSAC fit of `points` flow vectors: `hypotheses` minimal samples of `terms` terms (5
// quadratic, 3 linear) per component (u and v), scoring every point, and the refit.
Work fit_work(double points, int hypotheses, int terms);

// Nearest texton for `patches` patches of `length` values (patch_size^2 x channels) among
// `textons` textons, and the histogram.
Work texton_work(double patches, int textons, int length);

// Exact segmentation of a w x h image with `channels` channels: a label at every patch
// position (brute-force equivalent), an integral image of the labels' weights and one box sum
// per window (window, stride).
Work segment_exact_work(int w, int h, int channels, int patch_size, int textons, int window, int stride);

}  // namespace landsight::bench
