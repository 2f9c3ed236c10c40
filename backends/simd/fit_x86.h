// The x86 fit kernels (simd/fit_driver.h), written once over the vector traits of
// simd/x86_vec.h and instantiated by fit_sse41.cpp and fit_avx2.cpp.
//
// Lanes: points are the double lanes (2 for SSE4.1, 4 for AVX2); the hypothesis' parameters are
// broadcast once. Per vector of points the prediction is p0 + p1 c1 + ... evaluated in the
// scalar order with separate multiplies and adds (these files are built with -ffp-contract=off
// and x86 has no fused multiply-add below -mfma anyway), and |r| clears the sign bit, so every
// residual is bit-identical to scalar's std::abs(target - prediction) and every inlier test
// (|r| < threshold, false for NaN as in scalar) agrees. score() keeps two vectors of counts
// (compare masks subtracted as int64, i.e. +1 per inlier) and two of sums (|r| and-ed with the
// mask, so outliers add an exact 0), unrolled twice for the add latency; the driver settles the
// order-dependent sum where it matters (fit_driver.h). Tails: the last n mod lanes points go
// through the same arithmetic in scalar code.
//
// Linkage: everything here is in an unnamed namespace, so each per-target file keeps its own
// copy compiled with its own flags (see simd/x86_vec.h); nothing from the standard library.
#pragma once

#include <cstddef>
#include <cstdint>

#include "simd/fit_driver.h"
#include "simd/x86_vec.h"

namespace landsight::fit_x86 {
namespace {

using fit_driver::Points;
using fit_driver::Score;

template <class V, int K>
inline typename V::D predict(const Points& c, std::ptrdiff_t i, const typename V::D* p) {
  typename V::D predicted = p[0];
  for (int k = 1; k < K; ++k) predicted = V::addd(predicted, V::muld(p[k], V::loadd(c.column[k] + i)));
  return predicted;
}

template <int K>
inline double residual_one(const Points& c, std::ptrdiff_t i, const double* p) {
  double predicted = p[0];
  for (int k = 1; k < K; ++k) predicted += p[k] * c.column[k][i];
  return __builtin_fabs(c.target[i] - predicted);
}

template <class V, int K>
void residuals(const Points& c, const double* params, double* out) {
  constexpr int kLanes = V::kLanes64;
  typename V::D p[K];
  for (int k = 0; k < K; ++k) p[k] = V::set1d(params[k]);
  std::ptrdiff_t i = 0;
  for (; i + kLanes <= c.n; i += kLanes) {
    V::stored(out + i, V::absd(V::subd(V::loadd(c.target + i), predict<V, K>(c, i, p))));
  }
  for (; i < c.n; ++i) out[i] = residual_one<K>(c, i, params);
}

template <class V, int K>
Score score(const Points& c, const double* params, double threshold) {
  using D = typename V::D;
  using I = typename V::I;
  constexpr int kLanes = V::kLanes64;
  D p[K];
  for (int k = 0; k < K; ++k) p[k] = V::set1d(params[k]);
  const D limit = V::set1d(threshold);
  I count0 = V::zero(), count1 = V::zero();
  D sum0 = V::zerod(), sum1 = V::zerod();
  std::ptrdiff_t i = 0;
  for (; i + 2 * kLanes <= c.n; i += 2 * kLanes) {
    const D r0 = V::absd(V::subd(V::loadd(c.target + i), predict<V, K>(c, i, p)));
    const D r1 = V::absd(V::subd(V::loadd(c.target + i + kLanes), predict<V, K>(c, i + kLanes, p)));
    const D in0 = V::cmpltd(r0, limit), in1 = V::cmpltd(r1, limit);
    count0 = V::sub64(count0, V::castd(in0));
    count1 = V::sub64(count1, V::castd(in1));
    sum0 = V::addd(sum0, V::andd(in0, r0));
    sum1 = V::addd(sum1, V::andd(in1, r1));
  }
  if (i + kLanes <= c.n) {
    const D r0 = V::absd(V::subd(V::loadd(c.target + i), predict<V, K>(c, i, p)));
    const D in0 = V::cmpltd(r0, limit);
    count0 = V::sub64(count0, V::castd(in0));
    sum0 = V::addd(sum0, V::andd(in0, r0));
    i += kLanes;
  }
  Score s;
  s.inliers = static_cast<int>(V::hsum64(count0) + V::hsum64(count1));
  s.error = V::hsumd(V::addd(sum0, sum1));
  for (; i < c.n; ++i) {
    const double r = residual_one<K>(c, i, params);
    const bool inlier = r < threshold;
    s.inliers += inlier ? 1 : 0;
    s.error += inlier ? r : 0.0;
  }
  return s;
}

template <class V>
void residuals_any(const Points& c, int terms, const double* params, double* out) {
  if (terms == 5) {
    residuals<V, 5>(c, params, out);
  } else {
    residuals<V, 3>(c, params, out);
  }
}

template <class V>
Score score_any(const Points& c, int terms, const double* params, double threshold) {
  return terms == 5 ? score<V, 5>(c, params, threshold) : score<V, 3>(c, params, threshold);
}

}  // namespace
}  // namespace landsight::fit_x86
