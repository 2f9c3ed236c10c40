// fit/neon — the scoring and residual kernels of simd/fit_driver.h with NEON; the shared driver
// solves, chooses and refits.
//
// AArch64: points are the two double lanes of float64x2_t; the prediction p0 + p1 c1 + ... in
// the scalar order with separate vmulq/vaddq (the file is built with -ffp-contract=off, so no
// fmla is formed), |r| by vabsq: every residual and inlier test is bit-identical to scalar's.
// score() accumulates counts (compare masks subtracted as int64) and sums (|r| and-ed with the
// mask) in two vector pairs; the driver settles the order-dependent sum where it matters. Tails:
// an odd last point through the same arithmetic in scalar code.
// ARMv7 NEON has no double lanes, and float lanes would change inlier sets; there the kernels
// are plain double code (residuals, then the driver's count and sum in point order), so
// fit/neon on armhf gives scalar's results at scalar's speed.
#include <cstddef>
#include <cstdint>

#include "simd/fit_driver.h"

#if defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace landsight::neon {
namespace {

using fit_driver::Points;
using fit_driver::Score;

template <int K>
inline double residual_one(const Points& c, std::ptrdiff_t i, const double* p) {
  double predicted = p[0];
  for (int k = 1; k < K; ++k) predicted += p[k] * c.column[k][i];
  return __builtin_fabs(c.target[i] - predicted);
}

#if defined(__aarch64__)
template <int K>
inline float64x2_t residual2(const Points& c, std::ptrdiff_t i, const float64x2_t* p) {
  float64x2_t predicted = p[0];
  for (int k = 1; k < K; ++k) predicted = vaddq_f64(predicted, vmulq_f64(p[k], vld1q_f64(c.column[k] + i)));
  return vabsq_f64(vsubq_f64(vld1q_f64(c.target + i), predicted));
}

template <int K>
void residuals_k(const Points& c, const double* params, double* out) {
  float64x2_t p[K];
  for (int k = 0; k < K; ++k) p[k] = vdupq_n_f64(params[k]);
  std::ptrdiff_t i = 0;
  for (; i + 2 <= c.n; i += 2) vst1q_f64(out + i, residual2<K>(c, i, p));
  for (; i < c.n; ++i) out[i] = residual_one<K>(c, i, params);
}

template <int K>
Score score_k(const Points& c, const double* params, double threshold) {
  float64x2_t p[K];
  for (int k = 0; k < K; ++k) p[k] = vdupq_n_f64(params[k]);
  const float64x2_t limit = vdupq_n_f64(threshold);
  int64x2_t count0 = vdupq_n_s64(0), count1 = vdupq_n_s64(0);
  float64x2_t sum0 = vdupq_n_f64(0.0), sum1 = vdupq_n_f64(0.0);
  std::ptrdiff_t i = 0;
  for (; i + 4 <= c.n; i += 4) {
    const float64x2_t r0 = residual2<K>(c, i, p), r1 = residual2<K>(c, i + 2, p);
    const uint64x2_t in0 = vcltq_f64(r0, limit), in1 = vcltq_f64(r1, limit);
    count0 = vsubq_s64(count0, vreinterpretq_s64_u64(in0));
    count1 = vsubq_s64(count1, vreinterpretq_s64_u64(in1));
    sum0 = vaddq_f64(sum0, vreinterpretq_f64_u64(vandq_u64(in0, vreinterpretq_u64_f64(r0))));
    sum1 = vaddq_f64(sum1, vreinterpretq_f64_u64(vandq_u64(in1, vreinterpretq_u64_f64(r1))));
  }
  Score s;
  s.inliers = static_cast<int>(vaddvq_s64(vaddq_s64(count0, count1)));
  s.error = vaddvq_f64(vaddq_f64(sum0, sum1));
  for (; i < c.n; ++i) {
    const double r = residual_one<K>(c, i, params);
    const bool inlier = r < threshold;
    s.inliers += inlier ? 1 : 0;
    s.error += inlier ? r : 0.0;
  }
  return s;
}

Score score(const Points& points, int terms, const double* params, double threshold) {
  return terms == 5 ? score_k<5>(points, params, threshold) : score_k<3>(points, params, threshold);
}
#else
template <int K>
void residuals_k(const Points& c, const double* params, double* out) {
  for (std::ptrdiff_t i = 0; i < c.n; ++i) out[i] = residual_one<K>(c, i, params);
}
#endif

void residuals(const Points& points, int terms, const double* params, double* residual) {
  if (terms == 5) {
    residuals_k<5>(points, params, residual);
  } else {
    residuals_k<3>(points, params, residual);
  }
}

#if defined(__aarch64__)
constexpr fit_driver::FitKernels kKernels = {"neon", &score, &residuals};
#else
constexpr fit_driver::FitKernels kKernels = {"neon", nullptr, &residuals};
#endif

}  // namespace

const fit_driver::FitKernels* fit_kernels() { return &kKernels; }

}  // namespace landsight::neon
