// The double-precision parts of the `fit` stage that every fit backend shares with the scalar
// reference (backends/scalar/fit_scalar.cpp): the per-point prediction and residuals, the exact
// solve of a minimal sample, and the least-squares refit on an inlier set. A backend that scores
// hypotheses elsewhere (fit/opencl scores them on the device in float) still solves, rescores
// and refits with these very functions, so its winner, inlier sets and eps are the scalar ones
// bit for bit. Everything here is inline and allocation-free; it relies on the core library's
// -ffp-contract=off, like the rest of the scalar reference.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "core/ransac_samples.h"
#include "landsight/camera.h"
#include "landsight/fit.h"

namespace landsight::fit_common {

// A pivot below kRankTolerance times the matrix's scale (largest |entry| for a sample, largest
// pivot for the refit) counts as zero. Exactly collinear or repeated points leave pivots at
// rounding level (~1e-16 relative); a sample of well-spread points in normalised coordinates
// has its smallest pivot around 1e-3..1e-1 of the scale, so 1e-9 separates the two with a
// wide margin either side.
inline constexpr double kRankTolerance = 1e-9;

template <int K>
using Matrix = Eigen::Matrix<double, K, K>;
template <int K>
using Vector = Eigen::Matrix<double, K, 1>;

// The columns of one component's design matrix: term 0 is the constant 1 (not stored), term k
// (k >= 1) is column[k][i] for point i. u and v share x, y, xy and differ in x^2 / y^2.
struct Columns {
  std::array<const double*, kMaxFitTerms> column{};
};

// The model's prediction for point i, in one fixed order (used for scoring, for recomputing the
// inlier set, and for the final residuals, so all three agree bit for bit).
template <int K>
inline double predict(const Columns& c, std::ptrdiff_t i, const Vector<K>& p) {
  double predicted = p[0];
  for (int k = 1; k < K; ++k) predicted += p[k] * c.column[static_cast<std::size_t>(k)][i];
  return predicted;
}

template <int K>
void abs_residuals(const Columns& c, const double* target, int n, const Vector<K>& p,
                   double* out) {
  for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = std::abs(target[i] - predict<K>(c, i, p));
}

// The score of one hypothesis from its residuals: inliers (|r| < threshold) and the sum of
// their |r|, summed sequentially in point order (branch-free: whether a point is an inlier is
// data-dependent and mispredicts often). The sum order is part of the contract: the tie-break
// between hypotheses compares these sums exactly.
struct Score {
  int inliers = 0;
  double error = 0.0;
};

inline Score score_residuals(const double* residual, int n, double threshold) {
  Score s;
  for (int i = 0; i < n; ++i) {
    const bool inlier = residual[i] < threshold;
    s.inliers += inlier ? 1 : 0;
    s.error += inlier ? residual[i] : 0.0;
  }
  return s;
}

// The K x K system of hypothesis `sample` (K point indices): rows [1, terms...] and targets.
template <int K>
void sample_system(const Columns& cols, const double* target, const std::int32_t* sample,
                   Matrix<K>& a, Vector<K>& b) {
  for (int j = 0; j < K; ++j) {
    const std::ptrdiff_t idx = sample[j];
    a(j, 0) = 1.0;
    for (int k = 1; k < K; ++k) a(j, k) = cols.column[static_cast<std::size_t>(k)][idx];
    b[j] = target[idx];
  }
}

// Solves the K x K sample system by Gaussian elimination with partial (row) pivoting on a
// fixed-size Eigen matrix. Rank rule: the sample is rank-deficient when a pivot is not larger
// than kRankTolerance times the largest |entry| of the matrix (>= 1: the constant column). A
// singular matrix always yields a zero pivot in exact arithmetic, so exact degeneracies
// (repeated or collinear points) give pivots at rounding level and are caught; full pivoting
// or a generic Eigen decomposition would cost several times more per sample (measured: the
// sample solves would dominate the fit) for no difference on such cases. Returns false for a
// rank-deficient (or non-finite) sample.
template <int K>
bool solve_sample(Matrix<K>& a, Vector<K>& b, Vector<K>& x) {
  double scale = 0.0;
  for (int j = 0; j < K; ++j)
    for (int i = 0; i < K; ++i) scale = std::max(scale, std::abs(a(i, j)));
  const double tiny = kRankTolerance * scale;
  for (int k = 0; k < K; ++k) {
    int pi = k;
    double best = std::abs(a(k, k));
    for (int i = k + 1; i < K; ++i) {
      const double m = std::abs(a(i, k));
      pi = m > best ? i : pi;
      best = m > best ? m : best;
    }
    // Written so that a NaN pivot fails too.
    if (!(best > tiny)) return false;
    if (pi != k) {
      for (int j = k; j < K; ++j) std::swap(a(k, j), a(pi, j));
      std::swap(b[k], b[pi]);
    }
    const double inv = 1.0 / a(k, k);
    for (int i = k + 1; i < K; ++i) {
      const double f = a(i, k) * inv;
      for (int j = k + 1; j < K; ++j) a(i, j) -= f * a(k, j);
      b[i] -= f * b[k];
    }
  }
  for (int k = K - 1; k >= 0; --k) {
    double sum = b[k];
    for (int j = k + 1; j < K; ++j) sum -= a(k, j) * x[j];
    x[k] = sum / a(k, k);
  }
  return true;
}

template <int K>
struct ComponentFit {
  bool valid = false;
  int inliers = 0;
  double abs_residual_sum = 0.0;  // over all N points, after the refit
  Vector<K> params = Vector<K>::Zero();
};

// The refit of one component on the inliers of the winning hypothesis `best`. The inlier set is
// recomputed from `best` with the very same residual code as the scoring, so it is exactly the
// set that was counted. `residual` is scratch of n doubles.
//
// The refit is a least squares over a variable number of rows. A dynamic Eigen QR would
// allocate in run(), so the rows are folded one at a time into a K x K upper triangle with
// Givens rotations (orthogonal, so as well conditioned as a Householder QR of the full matrix
// and not squaring the condition number as normal equations would); the triangle has the
// singular values of the full design matrix, and a fixed-size column-pivoting QR of it gives
// the rank check and the solution.
template <int K>
ComponentFit<K> refit_component(const Columns& cols, const double* target, int n,
                                const Vector<K>& best, double threshold, double* residual) {
  ComponentFit<K> out;
  abs_residuals<K>(cols, target, n, best, residual);
  Matrix<K> r = Matrix<K>::Zero();
  Vector<K> qtb = Vector<K>::Zero();
  int used = 0;
  for (int i = 0; i < n; ++i) {
    if (!(residual[i] < threshold)) continue;
    ++used;
    std::array<double, K> row{};
    row[0] = 1.0;
    for (int k = 1; k < K; ++k)
      row[static_cast<std::size_t>(k)] = cols.column[static_cast<std::size_t>(k)][i];
    double t = target[i];
    for (int k = 0; k < K; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      if (row[uk] == 0.0) continue;
      const double diag = r(k, k);
      // Entries are O(1) in normalised coordinates, so the plain sqrt cannot overflow and is
      // much cheaper than std::hypot.
      const double len = std::sqrt(diag * diag + row[uk] * row[uk]);
      const double c = diag / len;
      const double s = row[uk] / len;
      r(k, k) = len;
      for (int j = k + 1; j < K; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        const double rj = r(k, j);
        r(k, j) = c * rj + s * row[uj];
        row[uj] = c * row[uj] - s * rj;
      }
      const double qb = qtb[k];
      qtb[k] = c * qb + s * t;
      t = c * t - s * qb;
    }
  }
  if (used < K) return out;

  Eigen::ColPivHouseholderQR<Matrix<K>> qr;
  qr.setThreshold(kRankTolerance);
  qr.compute(r);
  if (qr.rank() < K) return out;  // rank-deficient refit: invalid
  out.params = qr.solve(qtb);

  abs_residuals<K>(cols, target, n, out.params, residual);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += residual[i];
  out.valid = true;
  out.inliers = used;
  out.abs_residual_sum = sum;
  return out;
}

// Per-point normalised coordinates and their products, and the flow targets, in double: the
// inputs of every fit computation above. Each pointer has room for n values.
struct PointColumns {
  double* x;
  double* y;
  double* xx;
  double* yy;
  double* xy;
  double* target_u;
  double* target_v;
};

inline void fill_columns(std::span<const FlowVector> flow, const Intrinsics& camera,
                         const PointColumns& c) {
  for (std::size_t i = 0; i < flow.size(); ++i) {
    const FlowVector& f = flow[i];
    const double x = (f.x - camera.cx) / camera.fx;
    const double y = (f.y - camera.cy) / camera.fy;
    c.x[i] = x;
    c.y[i] = y;
    c.xx[i] = x * x;
    c.yy[i] = y * y;
    c.xy[i] = x * y;
    c.target_u[i] = f.u;
    c.target_v[i] = f.v;
  }
}

// Term order of fit.h: u = [1, x, y, x^2, xy], v = [1, x, y, y^2, xy].
inline Columns columns_u(const PointColumns& c) { return {{nullptr, c.x, c.y, c.xx, c.xy}}; }
inline Columns columns_v(const PointColumns& c) { return {{nullptr, c.x, c.y, c.yy, c.xy}}; }

// The stage's result from the two refitted components of n points.
template <int K>
FitResult make_result(const ComponentFit<K>& u, const ComponentFit<K>& v, int n,
                      const Intrinsics& camera) {
  FitResult result;
  if (!u.valid || !v.valid) return result;
  result.valid = true;
  result.points = n;
  result.inliers_u = u.inliers;
  result.inliers_v = v.inliers;
  result.eps_u = u.abs_residual_sum / n;
  result.eps_v = v.abs_residual_sum / n;
  result.eps = result.eps_u + result.eps_v;
  for (int k = 0; k < K; ++k) {
    result.pu[static_cast<std::size_t>(k)] = u.params[k];
    result.pv[static_cast<std::size_t>(k)] = v.params[k];
  }
  // The x-term of u and the y-term of v are fx and fy times V_z dt / h: average the two.
  result.divergence_per_frame = (result.pu[1] / camera.fx + result.pv[2] / camera.fy) / 2.0;
  return result;
}

}  // namespace landsight::fit_common
