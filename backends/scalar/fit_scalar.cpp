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
#include "scalar/fit_common.h"
#include "simd/fit_driver.h"

namespace landsight::fit_driver {
namespace {

// The sample solve, the rank rule and the refit are fit_common.h's, shared with fit/opencl, so
// every backend solves and refits with the very same code.
using fit_common::ComponentFit;
using fit_common::Matrix;
using fit_common::solve_sample;
using fit_common::Vector;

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

  // The kernels' residuals are bit-identical to the scalar ones (fit_driver.h), so the refit's
  // inlier set, recomputed from `best` by fit_common, is exactly the set that was counted.
  const fit_common::Columns columns{{cols.column[0], cols.column[1], cols.column[2], cols.column[3], cols.column[4]}};
  return fit_common::refit_component<K>(columns, cols.target, n, best, threshold, residual);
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
    return fit_common::make_result<K>(u, v, n, camera_);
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
