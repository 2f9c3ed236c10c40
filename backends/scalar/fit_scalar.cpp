// fit/scalar — the reference RANSAC flow-field fit (contract in landsight/fit.h).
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
//    not depend on the vector width), keeps the best, and refits on its inliers.
//  - The refit folds the inlier rows into a K x K triangle with Givens rotations (no dynamic
//    matrix, so run() allocates nothing) and solves it with a fixed-size column-pivoting QR.
//  - The sample solve, the residuals, the score and the refit live in scalar/fit_common.h, so
//    that a backend scoring hypotheses elsewhere (fit/opencl) solves and refits with the very
//    same code and gets the same results bit for bit.
// No tails or borders: every point is visited by the same scalar loop.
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

namespace landsight::scalar {
namespace {

using fit_common::Columns;
using fit_common::ComponentFit;
using fit_common::Matrix;
using fit_common::Vector;

template <int K>
ComponentFit<K> fit_component(const Columns& cols, const double* target, int n,
                              const std::int32_t* samples, int hypotheses, double threshold,
                              double* residual) {
  ComponentFit<K> out;
  bool found = false;
  int best_inliers = 0;
  double best_error = 0.0;
  Vector<K> best = Vector<K>::Zero();

  for (int h = 0; h < hypotheses; ++h) {
    Matrix<K> a;
    Vector<K> b;
    fit_common::sample_system<K>(cols, target, samples + static_cast<std::ptrdiff_t>(h) * K, a, b);
    Vector<K> p;
    if (!fit_common::solve_sample<K>(a, b, p)) continue;  // degenerate sample: skipped (fit.h)

    fit_common::abs_residuals<K>(cols, target, n, p, residual);
    const fit_common::Score s = fit_common::score_residuals(residual, n, threshold);
    // Strict comparisons: on a full tie the earlier hypothesis stays.
    if (!found || s.inliers > best_inliers || (s.inliers == best_inliers && s.error < best_error)) {
      found = true;
      best_inliers = s.inliers;
      best_error = s.error;
      best = p;
    }
  }
  if (!found) return out;
  return fit_common::refit_component<K>(cols, target, n, best, threshold, residual);
}

class FitScalar final : public FitStage {
 public:
  std::string name() const override { return "fit/scalar"; }

  void configure(const Intrinsics& camera, const FitParams& params) override {
    params.validate();
    camera.validate();
    require(camera.cx >= 0 && camera.cy >= 0,
            "fit/scalar: camera must be resolved (cx, cy >= 0; use Intrinsics::resolved)");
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
    if (!configured_) throw Error("fit/scalar: run() before configure()");
    if (flow.size() > static_cast<std::size_t>(params_.max_points)) {
      throw Error("fit/scalar: " + std::to_string(flow.size()) +
                  " flow vectors exceed fit.max_points = " + std::to_string(params_.max_points));
    }
    for (std::size_t i = 0; i < flow.size(); ++i) {
      const FlowVector& f = flow[i];
      if (!(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.u) &&
            std::isfinite(f.v))) {
        throw Error("fit/scalar: flow vector " + std::to_string(i) +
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
    const fit_common::PointColumns pc{x_.data(),  y_.data(),        xx_.data(),       yy_.data(),
                                      xy_.data(), target_u_.data(), target_v_.data()};
    fit_common::fill_columns(flow, camera_, pc);
    draw_ransac_samples(seed, n, K, params_.hypotheses, samples_);

    const ComponentFit<K> u =
        fit_component<K>(fit_common::columns_u(pc), target_u_.data(), n, samples_.data(),
                         params_.hypotheses, params_.inlier_threshold, residual_.data());
    const ComponentFit<K> v =
        fit_component<K>(fit_common::columns_v(pc), target_v_.data(), n, samples_.data(),
                         params_.hypotheses, params_.inlier_threshold, residual_.data());
    return fit_common::make_result<K>(u, v, n, camera_);
  }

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

std::unique_ptr<FitStage> make_fit_stage() { return std::make_unique<FitScalar>(); }

}  // namespace landsight::scalar
