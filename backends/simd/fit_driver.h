// Shared CPU driver of the `fit` stage: every CPU backend (scalar, sse41, avx2, neon) is this one
// driver plus two small kernels over the points of one flow component.
//
// Split of work:
//  - The driver (validation, normalised coordinates, the host-drawn samples of
//    core/ransac_samples.h, the K x K sample solves, the choice of the winner, the Givens refit
//    on its inliers, eps and divergence; no allocation in run()) is generic code, compiled once,
//    in backends/scalar/fit_scalar.cpp. Its rule is the scalar one of landsight/fit.h.
//  - residuals: |target_i - prediction_i| of every point, the prediction evaluated as
//    p0 + p1 c1_i + p2 c2_i + ... in that order with separate multiplies and adds (no fused
//    multiply-add: the files are built with -ffp-contract=off), so every backend's residuals
//    are bit-identical to the scalar ones and so are the inlier tests (|r| < threshold) made
//    from them. The driver uses it for the winner's inlier set, the refit and eps.
//  - score: the same residuals, in double lanes, reduced to the inlier count (exact) and the
//    sum of the inliers' |r| added in the kernel's own order. The scalar rule breaks a tie in
//    the count by the sum added in point order; a lane-wise sum can differ from that in the last
//    bits. So for equal counts the driver compares the kernel's sums only when they differ by
//    more than both could be off (any order of adding n non-negative terms is within
//    (n - 1) 2^-53 (1 + O(2^-53 n)) of the exact sum; the driver allows 4x that), and otherwise
//    adds both hypotheses' residuals in point order, as scalar does. The winner is therefore
//    exactly the scalar one, and with it the inlier sets, the refit and eps.
//    A null score is the scalar backend: residuals, then a count and a sum in point order.
//
// Why plain function pointers and not a driver template instantiated per backend: see
// simd/fast_driver.h. This header has only declarations and plain structs.
#pragma once

#include <memory>

#include "landsight/config.h"
#include "landsight/fit.h"

namespace landsight::fit_driver {

inline constexpr int kMaxTerms = 5;

// The points of one flow component: term 0 is the constant 1 (column[0] unused); column[k]
// (1 <= k < terms) holds term k of every point (structure of arrays), target the flow.
struct Points {
  const double* column[kMaxTerms] = {};
  const double* target = nullptr;
  int n = 0;
};

// residual[i] = |target[i] - (params[0] + params[1] column[1][i] + ...)| for i < n, terms 3 or 5.
using ResidualsFn = void (*)(const Points& points, int terms, const double* params,
                             double* residual);

struct Score {
  int inliers = 0;     // points with |r| < threshold
  double error = 0.0;  // sum of their |r|, in the kernel's order
};
using ScoreFn = Score (*)(const Points& points, int terms, const double* params,
                          double threshold);

struct FitKernels {
  const char* name;  // the backend's name: name() of the stage is "fit/<name>"
  ScoreFn score;     // nullptr: residuals, then count and sum in point order (scalar)
  ResidualsFn residuals;
};

// The scalar kernels (the reference).
const FitKernels* scalar_kernels();

// The driver with `kernels` (static tables: they outlive the stage).
std::unique_ptr<FitStage> make_cpu_fit_stage(const FitKernels* kernels);

}  // namespace landsight::fit_driver

namespace landsight {
#if LANDSIGHT_HAVE_SSE41
namespace sse41 {
const fit_driver::FitKernels* fit_kernels();
}
#endif
#if LANDSIGHT_HAVE_AVX2
namespace avx2 {
const fit_driver::FitKernels* fit_kernels();
}
#endif
#if LANDSIGHT_HAVE_NEON
namespace neon {
const fit_driver::FitKernels* fit_kernels();
}
#endif
}  // namespace landsight
