// fit/opencl: the RANSAC flow-field fit with its hypotheses scored on the device in float
// (kernels/fit.cl); same winner, same inlier sets and the same eps as fit/scalar.
//
// What runs where, and why:
//  - Host, in double, with the scalar reference's own code (scalar/fit_common.h): the
//    normalised coordinates, the samples (core/ransac_samples.h), and the exact solve of every
//    K x K sample. Solving on the host costs ~30 tiny eliminations (microseconds) and keeps the
//    hypotheses, and the rank test that skips degenerate samples, exactly the scalar ones; a
//    float solve on the device would score slightly different models and could disagree about
//    rank on near-degenerate samples.
//  - Device, in float: the residuals of every hypothesis at every point, the inlier count and
//    the sum of |residual| over the inliers: the O(hypotheses x points) part. One work-item per
//    (component, hypothesis), each looping over the points in the same order, so all
//    work-items of a group run the same loop (vectorisable across work-items by PoCL) and the
//    output order is fixed.
//  - Host, in double: the choice of the winner and the refit on its inliers (fit_common).
//
// Float scoring, exact decisions. The device computes each residual r_f in float together with a
// bound b on |r_f - r_d| (r_d: the scalar reference's double residual; b covers the float
// rounding of the inputs and of every operation, with a factor 8 to spare, see fit.cl). A point
// is a sure inlier when r_f + b < threshold, a sure outlier when r_f - b >= threshold, and
// otherwise borderline. Per hypothesis the device returns the sure-inlier count, the number of
// borderline points, the float sum S_f of the sure inliers' residuals and the sum of their
// bounds. Then, per component:
//  1. A hypothesis with a borderline point (or a non-finite value) is rescored on the host in
//     double with the scalar code: its count and sum become the scalar ones exactly. For every
//     other hypothesis the count is exact (no point could fall either way), and the scalar sum
//     S_d lies within E = (sum of bounds) + (float summation error, count * 2^-24 * S_f, doubled)
//     of S_f.
//  2. Candidates: the hypotheses with the largest (exact) count. Among them, every one whose
//     interval [S_f - E, S_f + E] reaches below the smallest upper end could be the scalar
//     minimum; if that is more than one hypothesis, those are rescored in double and the first
//     with the smallest exact sum wins (the scalar rule: strict comparisons in order).
// So the winner is the scalar winner in every case; the refit then repeats the scalar refit on
// the same double data and gives the same inliers, parameters and eps bit for bit. Rescoring
// is rare on real flow (a residual within ~1e-5 px of the threshold, or two equally good
// hypotheses whose sums agree to ~1e-6), and each one costs one pass over the points.
//
// Device traffic per run(): one write of the float points (2K rows of n floats: target and
// terms per component), one of the float parameters, one kernel, one blocking read of the
// 4-word scores: one wait. Nothing is enqueued when a component has no full-rank sample (the
// result is invalid anyway).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/ransac_samples.h"
#include "landsight/error.h"
#include "opencl/opencl_runtime.h"
#include "scalar/fit_common.h"

namespace landsight::opencl {
namespace {

using fit_common::Columns;
using fit_common::ComponentFit;
using fit_common::Matrix;
using fit_common::Vector;

constexpr int kLocal = 8;  // work-items per group: (component, hypothesis) pairs
constexpr double kUnit = 1.0 / 16777216.0;  // 2^-24, float's unit roundoff

int round_up(int value, int multiple) { return (value + multiple - 1) / multiple * multiple; }

// What the device says about one hypothesis, and what the host makes of it.
struct HypothesisScore {
  bool valid = false;   // full-rank sample
  bool exact = false;   // count and sum are the double ones
  int inliers = 0;
  double sum = 0.0;     // exact, or the float sum with...
  double bound = 0.0;   // ... this bound on its distance from the exact one
};

class FitOpenCl final : public FitStage {
 public:
  std::string name() const override { return "fit/opencl"; }

  void configure(const Intrinsics& camera, const FitParams& params) override {
    configured_ = false;
    params.validate();
    camera.validate();
    require(camera.cx >= 0 && camera.cy >= 0,
            "fit/opencl: camera must be resolved (cx, cy >= 0; use Intrinsics::resolved)");
    camera_ = camera;
    params_ = params;
    k_ = fit_terms(params.model);
    const auto points = static_cast<std::size_t>(params.max_points);
    const auto hyps = static_cast<std::size_t>(params.hypotheses);
    for (auto* v : {&x_, &y_, &xx_, &yy_, &xy_, &target_u_, &target_v_, &residual_})
      v->assign(points, 0.0);
    samples_.assign(hyps * kMaxFitTerms, 0);
    params_d_.assign(2 * hyps * kMaxFitTerms, 0.0);
    scores_.assign(2 * hyps, HypothesisScore{});
    points_f_.assign(2 * static_cast<std::size_t>(k_) * points, 0.0f);
    params_f_.assign(2 * hyps * static_cast<std::size_t>(k_), 0.0f);
    out_host_.assign(2 * hyps * 4, 0u);
    global_ = static_cast<std::size_t>(round_up(2 * params.hypotheses, kLocal));

    Runtime& rt = Runtime::get();
    queue_ = &rt.queue();
    checked("fit/opencl configure", [&] {
      const cl::Context& ctx = rt.context();
      program_ = rt.program("kernels/fit.cl", kernel_source("fit.cl"),
                            "-cl-std=CL1.2 -DFIT_K=" + std::to_string(k_));
      points_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, points_f_.size() * sizeof(float));
      params_buf_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, params_f_.size() * sizeof(float));
      out_ = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, out_host_.size() * sizeof(cl_uint));
      kernel_ = cl::Kernel(program_, "fit_score");
      kernel_.setArg(0, points_);
      kernel_.setArg(1, params_buf_);
      kernel_.setArg(2, out_);
      kernel_.setArg(4, static_cast<cl_int>(params.hypotheses));
      kernel_.setArg(5, static_cast<cl_float>(params.inlier_threshold));
      // Warm-up on zeroed buffers: PoCL compiles a kernel for its work-group size at the first
      // launch, which belongs to configure(), not to the first timed run().
      queue_->enqueueWriteBuffer(points_, CL_FALSE, 0, points_f_.size() * sizeof(float),
                                 points_f_.data());
      queue_->enqueueWriteBuffer(params_buf_, CL_FALSE, 0, params_f_.size() * sizeof(float),
                                 params_f_.data());
      kernel_.setArg(3, static_cast<cl_int>(1));
      queue_->enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(global_),
                                   cl::NDRange(kLocal));
      queue_->enqueueReadBuffer(out_, CL_TRUE, 0, out_host_.size() * sizeof(cl_uint),
                                out_host_.data());
    });
    configured_ = true;
  }

  FitResult run(std::span<const FlowVector> flow, std::uint64_t seed) override {
    // Plain ifs: messages are built only on failure, run() must not allocate.
    if (!configured_) throw Error("fit/opencl: run() before configure()");
    if (flow.size() > static_cast<std::size_t>(params_.max_points)) {
      throw Error("fit/opencl: " + std::to_string(flow.size()) +
                  " flow vectors exceed fit.max_points = " + std::to_string(params_.max_points));
    }
    for (std::size_t i = 0; i < flow.size(); ++i) {
      const FlowVector& f = flow[i];
      if (!(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.u) &&
            std::isfinite(f.v))) {
        throw Error("fit/opencl: flow vector " + std::to_string(i) +
                    " is not finite (lost tracks must be left out)");
      }
    }
    return k_ == 5 ? run_model<5>(flow, seed) : run_model<3>(flow, seed);
  }

 private:
  fit_common::PointColumns columns() {
    return {x_.data(),  y_.data(),        xx_.data(),       yy_.data(),
            xy_.data(), target_u_.data(), target_v_.data()};
  }

  template <int K>
  FitResult run_model(std::span<const FlowVector> flow, std::uint64_t seed) {
    const int n = static_cast<int>(flow.size());
    if (n < K) return {};
    const int hyps = params_.hypotheses;
    const fit_common::PointColumns pc = columns();
    fit_common::fill_columns(flow, camera_, pc);
    draw_ransac_samples(seed, n, K, hyps, samples_);
    const Columns cols[2] = {fit_common::columns_u(pc), fit_common::columns_v(pc)};
    const double* targets[2] = {target_u_.data(), target_v_.data()};

    // The samples, solved as the scalar reference solves them.
    bool any[2] = {false, false};
    for (int c = 0; c < 2; ++c)
      for (int h = 0; h < hyps; ++h) {
        Matrix<K> a;
        Vector<K> b;
        fit_common::sample_system<K>(cols[c], targets[c],
                                     samples_.data() + static_cast<std::ptrdiff_t>(h) * K, a, b);
        Vector<K> p;
        const std::size_t g = static_cast<std::size_t>(c) * hyps + h;
        const bool ok = fit_common::solve_sample<K>(a, b, p);
        scores_[g] = HypothesisScore{};
        scores_[g].valid = ok;
        any[c] = any[c] || ok;
        for (int k = 0; k < K; ++k) {
          params_d_[g * K + k] = ok ? p[k] : 0.0;
          params_f_[g * K + k] = ok ? static_cast<float>(p[k]) : 0.0f;
        }
      }
    if (!any[0] || !any[1]) return {};  // a component without a full-rank sample: invalid

    // The float points: per component its target row, then its term rows.
    for (int c = 0; c < 2; ++c) {
      float* rows = points_f_.data() + static_cast<std::size_t>(c) * K * n;
      for (int i = 0; i < n; ++i) rows[i] = static_cast<float>(targets[c][i]);
      for (int k = 1; k < K; ++k) {
        const double* col = cols[c].column[static_cast<std::size_t>(k)];
        float* row = rows + static_cast<std::size_t>(k) * n;
        for (int i = 0; i < n; ++i) row[i] = static_cast<float>(col[i]);
      }
    }
    checked("fit/opencl run", [&] {
      queue_->enqueueWriteBuffer(points_, CL_FALSE, 0, 2 * static_cast<std::size_t>(K) * n * sizeof(float),
                                 points_f_.data());
      queue_->enqueueWriteBuffer(params_buf_, CL_FALSE, 0,
                                 2 * static_cast<std::size_t>(hyps) * K * sizeof(float),
                                 params_f_.data());
      kernel_.setArg(3, static_cast<cl_int>(n));
      queue_->enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(global_),
                                   cl::NDRange(kLocal));
      // The one wait.
      queue_->enqueueReadBuffer(out_, CL_TRUE, 0, 2 * static_cast<std::size_t>(hyps) * 4 * sizeof(cl_uint),
                                out_host_.data());
    });

    ComponentFit<K> fits[2];
    for (int c = 0; c < 2; ++c) {
      const int winner = choose<K>(c, cols[c], targets[c], n);
      Vector<K> best;
      const std::size_t g = static_cast<std::size_t>(c) * hyps + winner;
      for (int k = 0; k < K; ++k) best[k] = params_d_[g * K + k];
      fits[c] = fit_common::refit_component<K>(cols[c], targets[c], n, best,
                                               params_.inlier_threshold, residual_.data());
    }
    return fit_common::make_result<K>(fits[0], fits[1], n, camera_);
  }

  // The scalar reference's count and sum for hypothesis g, in double.
  template <int K>
  void rescore(std::size_t g, const Columns& cols, const double* target, int n) {
    Vector<K> p;
    for (int k = 0; k < K; ++k) p[k] = params_d_[g * K + k];
    fit_common::abs_residuals<K>(cols, target, n, p, residual_.data());
    const fit_common::Score s = fit_common::score_residuals(residual_.data(), n, params_.inlier_threshold);
    HypothesisScore& h = scores_[g];
    h.exact = true;
    h.inliers = s.inliers;
    h.sum = s.error;
    h.bound = 0.0;
  }

  // The winning hypothesis of component c by the scalar rule (see the file header). At least
  // one hypothesis of the component is valid.
  template <int K>
  int choose(int c, const Columns& cols, const double* target, int n) {
    const int hyps = params_.hypotheses;
    const std::size_t base = static_cast<std::size_t>(c) * hyps;
    int most = -1;
    for (int h = 0; h < hyps; ++h) {
      const std::size_t g = base + h;
      HypothesisScore& s = scores_[g];
      if (!s.valid) continue;
      const cl_uint* o = out_host_.data() + 4 * g;
      float sum_f = 0.0f, err_f = 0.0f;
      std::memcpy(&sum_f, &o[2], sizeof(float));
      std::memcpy(&err_f, &o[3], sizeof(float));
      if (o[1] != 0 || !std::isfinite(sum_f) || !std::isfinite(err_f)) {
        rescore<K>(g, cols, target, n);
      } else {
        s.inliers = static_cast<int>(o[0]);
        s.sum = sum_f;
        // Sum of the per-point bounds, plus the float summation's own rounding (at most
        // count * 2^-24 * S_f), both doubled, plus the double sum's rounding.
        s.bound = 2.0 * (static_cast<double>(err_f) + s.inliers * kUnit * sum_f) +
                  1e-12 * (1.0 + sum_f);
      }
      most = std::max(most, s.inliers);
    }
    // The smallest upper end among the candidates, then every candidate that could lie below it.
    double lowest_upper = std::numeric_limits<double>::infinity();
    for (int h = 0; h < hyps; ++h) {
      const HypothesisScore& s = scores_[base + h];
      if (s.valid && s.inliers == most) lowest_upper = std::min(lowest_upper, s.sum + s.bound);
    }
    int first = -1, contenders = 0;
    for (int h = 0; h < hyps; ++h) {
      const HypothesisScore& s = scores_[base + h];
      if (!s.valid || s.inliers != most || s.sum - s.bound > lowest_upper) continue;
      if (first < 0) first = h;
      ++contenders;
    }
    if (contenders == 1) return first;
    int winner = -1;
    double best = 0.0;
    for (int h = 0; h < hyps; ++h) {
      const std::size_t g = base + h;
      HypothesisScore& s = scores_[g];
      if (!s.valid || s.inliers != most || s.sum - s.bound > lowest_upper) continue;
      if (!s.exact) rescore<K>(g, cols, target, n);
      // Strict: on a full tie the earlier hypothesis stays, as in the scalar loop.
      if (winner < 0 || s.sum < best) {
        winner = h;
        best = s.sum;
      }
    }
    return winner;
  }

  bool configured_ = false;
  Intrinsics camera_;
  FitParams params_;
  int k_ = 5;
  std::size_t global_ = 0;
  std::vector<double> x_, y_, xx_, yy_, xy_, target_u_, target_v_, residual_;
  std::vector<std::int32_t> samples_;
  std::vector<double> params_d_;  // K per (component, hypothesis), the scalar solve
  std::vector<HypothesisScore> scores_;
  std::vector<float> points_f_;
  std::vector<float> params_f_;
  std::vector<cl_uint> out_host_;
  const cl::CommandQueue* queue_ = nullptr;  // the runtime's, which lives for the process
  cl::Program program_;
  cl::Kernel kernel_;
  cl::Buffer points_, params_buf_, out_;
};

}  // namespace

std::unique_ptr<FitStage> make_fit_stage() { return std::make_unique<FitOpenCl>(); }

}  // namespace landsight::opencl
