// fit/scalar — the reference RANSAC flow-field fit (contract in landsight/fit.h). This file is
// also the shared CPU driver (simd/fit_driver.h): the SIMD backends are this class with their
// own residual and scoring kernels.
//
// How it maps to the machine: plain loops over points, one hypothesis at a time.
//  - configure() sizes everything run() touches: the per-point term columns (x, y, x^2, y^2,
//    xy; structure of arrays, so the residual loop over points is a plain element-wise loop the
//    compiler can vectorise), the flow targets, a residual buffer and the sample indices.
//  - run() converts the flow to normalised coordinates once, draws the samples
//    (core/ransac_samples.h, shared by every backend), and per component solves each K x K
//    sample (fixed-size Eigen matrix) by Gaussian elimination with partial pivoting (rank
//    check, then an exact solve), scores it on all N points (residuals into a buffer in a
//    vectorisable loop, then a sequential, branch-free count and sum, so the sum order does
//    not depend on the vector width; a backend's score kernel adds in its own order and the
//    driver settles close ties in point order, simd/fit_driver.h), keeps the best, and refits
//    on its inliers.
//  - The refit is a least squares over a variable number of rows. A dynamic Eigen QR would
//    allocate in run(), so the rows are folded one at a time into a K x K upper triangle with
//    Givens rotations (orthogonal, so as well conditioned as a Householder QR of the full
//    matrix and not squaring the condition number as normal equations would); the triangle has
//    the singular values of the full design matrix, and a fixed-size column-pivoting QR of it
//    gives the rank check and the solution.
// No tails or borders: every point is visited by the same scalar loop.
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/backend_factories.h"
#include "core/ransac_samples.h"
#include "landsight/error.h"
#include "simd/fit_driver.h"

namespace landsight::fit_driver {
namespace {

// A pivot below kRankTolerance times the matrix's scale (largest |entry| for a sample, largest
// pivot for the refit) counts as zero. Exactly collinear or repeated points leave pivots at
// rounding level (~1e-16 relative); a sample of well-spread points in normalised coordinates
// has its smallest pivot around 1e-3..1e-1 of the scale, so 1e-9 separates the two with a
// wide margin either side.
constexpr double kRankTolerance = 1e-9;

template <int K>
using Matrix = Eigen::Matrix<double, K, K>;
template <int K>
using Vector = Eigen::Matrix<double, K, 1>;

static_assert(kMaxTerms == kMaxFitTerms);

// The model's prediction for point i, in one fixed order (used for scoring, for recomputing the
// inlier set, and for the final residuals, so all three agree bit for bit).
template <int K>
inline double predict(const Points& c, std::ptrdiff_t i, const double* p) {
  double predicted = p[0];
  for (int k = 1; k < K; ++k) predicted += p[k] * c.column[k][i];
  return predicted;
}

template <int K>
void abs_residuals(const Points& c, const double* p, double* out) {
  for (std::ptrdiff_t i = 0; i < c.n; ++i) out[i] = std::abs(c.target[i] - predict<K>(c, i, p));
}

// The scalar residuals kernel (fit_driver.h).
void residuals_scalar(const Points& points, int terms, const double* params, double* residual) {
  if (terms == 5) {
    abs_residuals<5>(points, params, residual);
  } else {
    abs_residuals<3>(points, params, residual);
  }
}

constexpr FitKernels kScalarKernels = {"scalar", nullptr, &residuals_scalar};

// Inlier count and the sum of the inliers' |r| in point order: the scalar rule's sum.
Score sequential_score(const double* residual, int n, double threshold) {
  Score s;
  for (int i = 0; i < n; ++i) {
    // Branch-free: whether a point is an inlier is data-dependent and mispredicts often.
    const bool inlier = residual[i] < threshold;
    s.inliers += inlier ? 1 : 0;
    s.error += inlier ? residual[i] : 0.0;
  }
  return s;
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

// One component (u or v): RANSAC over the shared samples, then the refit on the winner's inliers.
// `residual` is scratch of n doubles.
template <int K>
ComponentFit<K> fit_component(const FitKernels& kernels, const Points& cols,
                              const std::int32_t* samples, int hypotheses, double threshold,
                              double* residual) {
  const int n = cols.n;
  const double* target = cols.target;
  ComponentFit<K> out;
  bool found = false;
  int best_inliers = 0;
  double best_error = 0.0;    // the best's sum as the score kernel added it
  double best_ordered = 0.0;  // ... and in point order (when best_ordered_known)
  bool best_ordered_known = false;
  Vector<K> best = Vector<K>::Zero();
  // The sum of the inliers' |r| in point order, from the residuals kernel.
  const auto ordered_error = [&](const Vector<K>& params) {
    kernels.residuals(cols, K, params.data(), residual);
    return sequential_score(residual, n, threshold).error;
  };
  // Two sums of n non-negative terms, each added in some order, that differ by more than this
  // are in the same order as their point-order sums (simd/fit_driver.h).
  const double order_margin = static_cast<double>(n) * 0x1p-50;

  for (int h = 0; h < hypotheses; ++h) {
    const std::int32_t* sample = samples + static_cast<std::ptrdiff_t>(h) * K;
    Matrix<K> a;
    Vector<K> b;
    for (int j = 0; j < K; ++j) {
      const std::ptrdiff_t idx = sample[j];
      a(j, 0) = 1.0;
      for (int k = 1; k < K; ++k) a(j, k) = cols.column[k][idx];
      b[j] = target[idx];
    }
    Vector<K> p;
    if (!solve_sample<K>(a, b, p)) continue;  // degenerate sample: skipped, as fit.h says

    Score score;
    if (kernels.score == nullptr) {
      kernels.residuals(cols, K, p.data(), residual);
      score = sequential_score(residual, n, threshold);
    } else {
      score = kernels.score(cols, K, p.data(), threshold);
    }
    // Strict comparisons: on a full tie the earlier hypothesis stays.
    bool better = !found || score.inliers > best_inliers;
    double ordered = 0.0;
    bool ordered_known = kernels.score == nullptr;
    if (found && score.inliers == best_inliers) {
      const double margin = (score.error + best_error) * order_margin;
      if (kernels.score == nullptr) {
        better = score.error < best_error;
      } else if (score.error < best_error - margin) {
        better = true;
      } else if (!(score.error > best_error + margin)) {
        // Too close to call from the kernel's sums: compare them in point order.
        if (!best_ordered_known) {
          best_ordered = ordered_error(best);
          best_ordered_known = true;
        }
        ordered = ordered_error(p);
        ordered_known = true;
        better = ordered < best_ordered;
      }
    }
    if (better) {
      found = true;
      best_inliers = score.inliers;
      best_error = score.error;
      best_ordered = ordered_known ? (kernels.score == nullptr ? score.error : ordered) : 0.0;
      best_ordered_known = ordered_known;
      best = p;
    }
  }
  if (!found) return out;

  // Refit: the inlier set is recomputed from `best` with the very same residual code, so it is
  // exactly the set that was counted.
  kernels.residuals(cols, K, best.data(), residual);
  Matrix<K> r = Matrix<K>::Zero();
  Vector<K> qtb = Vector<K>::Zero();
  int used = 0;
  for (int i = 0; i < n; ++i) {
    if (!(residual[i] < threshold)) continue;
    ++used;
    std::array<double, K> row{};
    row[0] = 1.0;
    for (int k = 1; k < K; ++k)
      row[static_cast<std::size_t>(k)] = cols.column[k][i];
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

  kernels.residuals(cols, K, out.params.data(), residual);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += residual[i];
  out.valid = true;
  out.inliers = used;
  out.abs_residual_sum = sum;
  return out;
}

class FitCpu final : public FitStage {
 public:
  explicit FitCpu(const FitKernels* kernels)
      : kernels_(kernels), name_(std::string("fit/") + kernels->name) {}

  std::string name() const override { return name_; }

  void configure(const Intrinsics& camera, const FitParams& params) override {
    params.validate();
    camera.validate();
    require(camera.cx >= 0 && camera.cy >= 0,
            name_ + ": camera must be resolved (cx, cy >= 0; use Intrinsics::resolved)");
    camera_ = camera;
    params_ = params;
    const auto points = static_cast<std::size_t>(params.max_points);
    x_.assign(points, 0.0);
    y_.assign(points, 0.0);
    xx_.assign(points, 0.0);
    yy_.assign(points, 0.0);
    xy_.assign(points, 0.0);
    residual_.assign(points, 0.0);
    target_u_.assign(points, 0.0);
    target_v_.assign(points, 0.0);
    samples_.assign(static_cast<std::size_t>(params.hypotheses) * kMaxFitTerms, 0);
    configured_ = true;
  }

  FitResult run(std::span<const FlowVector> flow, std::uint64_t seed) override {
    // Plain ifs, not require(): its message argument would be built (and allocated) on every
    // call, and run() must not allocate.
    if (!configured_) throw Error(name_ + ": run() before configure()");
    if (flow.size() > static_cast<std::size_t>(params_.max_points)) {
      throw Error(name_ + ": " + std::to_string(flow.size()) +
                  " flow vectors exceed fit.max_points = " + std::to_string(params_.max_points));
    }
    for (std::size_t i = 0; i < flow.size(); ++i) {
      const FlowVector& f = flow[i];
      if (!(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.u) &&
            std::isfinite(f.v))) {
        throw Error(name_ + ": flow vector " + std::to_string(i) +
                    " is not finite (lost tracks must be left out)");
      }
    }
    return params_.model == FlowModel::quadratic ? run_model<5>(flow, seed)
                                                 : run_model<3>(flow, seed);
  }

 private:
  template <int K>
  FitResult run_model(std::span<const FlowVector> flow, std::uint64_t seed) {
    const int n = static_cast<int>(flow.size());
    if (n < K) return {};
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const FlowVector& f = flow[ui];
      const double x = (f.x - camera_.cx) / camera_.fx;
      const double y = (f.y - camera_.cy) / camera_.fy;
      x_[ui] = x;
      y_[ui] = y;
      xx_[ui] = x * x;
      yy_[ui] = y * y;
      xy_[ui] = x * y;
      target_u_[ui] = f.u;
      target_v_[ui] = f.v;
    }
    draw_ransac_samples(seed, n, K, params_.hypotheses, samples_);

    // Term order of fit.h: u = [1, x, y, x^2, xy], v = [1, x, y, y^2, xy].
    const Points cols_u{{nullptr, x_.data(), y_.data(), xx_.data(), xy_.data()}, target_u_.data(), n};
    const Points cols_v{{nullptr, x_.data(), y_.data(), yy_.data(), xy_.data()}, target_v_.data(), n};
    const ComponentFit<K> u =
        fit_component<K>(*kernels_, cols_u, samples_.data(), params_.hypotheses,
                         params_.inlier_threshold, residual_.data());
    const ComponentFit<K> v =
        fit_component<K>(*kernels_, cols_v, samples_.data(), params_.hypotheses,
                         params_.inlier_threshold, residual_.data());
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
    result.divergence_per_frame = (result.pu[1] / camera_.fx + result.pv[2] / camera_.fy) / 2.0;
    return result;
  }

  const FitKernels* kernels_;
  std::string name_;
  bool configured_ = false;
  Intrinsics camera_;
  FitParams params_;
  std::vector<double> x_;  // normalised coordinates and their products, per point
  std::vector<double> y_;
  std::vector<double> xx_;
  std::vector<double> yy_;
  std::vector<double> xy_;
  std::vector<double> residual_;
  std::vector<double> target_u_;
  std::vector<double> target_v_;
  std::vector<std::int32_t> samples_;
};

}  // namespace

const FitKernels* scalar_kernels() { return &kScalarKernels; }

std::unique_ptr<FitStage> make_cpu_fit_stage(const FitKernels* kernels) {
  return std::make_unique<FitCpu>(kernels);
}

}  // namespace landsight::fit_driver

namespace landsight::scalar {
std::unique_ptr<FitStage> make_fit_stage() {
  return fit_driver::make_cpu_fit_stage(fit_driver::scalar_kernels());
}
}  // namespace landsight::scalar
