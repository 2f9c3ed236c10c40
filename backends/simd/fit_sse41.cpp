// fit/sse41 — the scoring and residual kernels of simd/fit_x86.h on 128-bit vectors (2 double
// lanes); the shared driver (simd/fit_driver.h) solves, chooses and refits.
#include "simd/fit_driver.h"
#include "simd/fit_x86.h"
#include "simd/x86_vec.h"

namespace landsight::sse41 {
namespace {

fit_driver::Score score(const fit_driver::Points& points, int terms, const double* params,
                        double threshold) {
  return fit_x86::score_any<simd_x86::Sse41>(points, terms, params, threshold);
}

void residuals(const fit_driver::Points& points, int terms, const double* params,
               double* residual) {
  fit_x86::residuals_any<simd_x86::Sse41>(points, terms, params, residual);
}

constexpr fit_driver::FitKernels kKernels = {"sse41", &score, &residuals};

}  // namespace

const fit_driver::FitKernels* fit_kernels() { return &kKernels; }

}  // namespace landsight::sse41
