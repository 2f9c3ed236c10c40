// Regression from a texton histogram q to roughness: f(q) = weights . phi(q) + intercept, with
// phi(q) = q (paper eq. 7) or sqrt(q) (below), learnt on eps* itself (paper) or on log(eps* + c)
// (below), and the metrics the paper reports.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace landsight {

// What the regression is linear in: the histogram's bins q_k themselves (paper eq. 7), or their
// square roots (the Hellinger embedding of a histogram: sqrt(q) . sqrt(q') is the Bhattacharyya
// coefficient). With square roots a texton that is rare in the image still moves eps-hat: the few
// textons of an obstacle count for more against the many of plain ground. That ranks whole
// frames better and places obstacles inside a frame worse (landsight eval, unseen scenes, indoor
// / outdoor, q -> sqrt(q): still-frame AUC 0.89 / 0.79 -> 0.92 / 0.87; segmentation window AUC
// 0.91 / 0.78 -> 0.88 / 0.67; grid landing free 91 / 88 % -> 84 / 84 %), so the presets keep q
// (ssl.features). sqrt(q) of a sampled histogram also depends on the sample size (E[sqrt(c / n)]
// < sqrt(p) for a rare texton, the more so the fewer patches): a model in sqrt(q) judges best
// with as many patches as it learnt from, and a segmentation window's exact histogram has others.
enum class RegressionFeatures : std::uint8_t { histogram = 0, sqrt = 1 };
std::string_view regression_features_name(RegressionFeatures features);  // "histogram" | "sqrt"
RegressionFeatures parse_regression_features(std::string_view name);     // throws Error otherwise
// The feature of one bin (q >= 0): q or sqrt(q).
inline double regression_feature(RegressionFeatures features, double q);

// What the linear part learns: eps* itself (paper eq. 7), or log(eps* + c). Roughness is
// positive and heavy-tailed (a frame with a tall obstacle has an eps* many times the threshold):
// least squares on eps* spends its weights on the few largest values, while the decisions made
// of eps-hat (an obstacle or not, the lowest cell, the smoothest window) depend only on its
// order. On log(eps* + c) every frame counts alike. eps-hat stays in eps* units,
// exp(f(q)) - c, so thresholds, maps and reports keep their meaning. c (target_offset) keeps a
// frame of eps* ~ 0 from dominating: kLogTargetOffsetFraction times the training targets' mean
// (0.03 to 0.3 times the eq. 8 threshold instead gave the same AUCs to 0.002). Measured
// (landsight eval, indoor / outdoor, eps* -> log): still-frame AUC in K-fold 1 0.86 / 0.84 ->
// 0.92 / 0.86, on unseen scenes (K-fold 2) 0.89 / 0.79 -> 0.89 / 0.84; segmentation window AUC
// in K-fold 1 0.92 / 0.89 -> 0.97 / 0.90; grid landing free (K-fold 1) 90 / 90 % -> 96 / 91 %.
// It costs NRMSE against eps* (exp magnifies the error of the largest predictions): Table III
// 8.8-33.2 % -> 12.2-111.7 %. The landsight preset learns log; paper and ardrone2 eps*.
enum class RegressionTarget : std::uint8_t { linear = 0, log = 1 };
std::string_view regression_target_name(RegressionTarget target);  // "linear" | "log"
RegressionTarget parse_regression_target(std::string_view name);   // throws Error otherwise
inline constexpr double kLogTargetOffsetFraction = 0.1;

struct LinearRegression {
  std::vector<double> weights;  // one per texton
  double intercept = 0.0;
  RegressionFeatures features = RegressionFeatures::histogram;
  RegressionTarget target = RegressionTarget::linear;
  double target_offset = 0.0;  // c of the log target (finite, > 0); 0 for the linear target
  // A log target's linear part is capped at learnt_max, the largest log(eps* + c) it learnt
  // from, before exp: above the training range the exponential of an extrapolated linear part
  // runs away (measured: a handful of frames with eps-hat 100 times the largest eps* seen took
  // the NRMSE of whole scenes to 150-490 %). Below, exp(v) - c only approaches -c, so the low
  // end is left as it is (a cap there would tie the clearest cells of a landing grid). 0 for the
  // linear target, which is not capped (the paper's).
  double learnt_max = 0.0;
  // intercept + sum_k weights[k] * feature(histogram[k]); throws Error on size mismatch.
  double linear_part(std::span<const float> histogram) const;
  // eps-hat of a linear part: itself (linear target) or exp(min(v, learnt_max)) - c (log).
  // Monotone (non-decreasing) in v.
  double response(double linear_value) const;
  // eps-hat: response(linear_part(histogram)).
  double predict(std::span<const float> histogram) const {
    return response(linear_part(histogram));
  }
};

struct RegressionParams {
  double ridge = 0.0;  // >= 0; 0 = plain least squares, minimum-norm solution
  RegressionFeatures features = RegressionFeatures::histogram;
  RegressionTarget target = RegressionTarget::linear;
};

// Throws Error (naming the field) unless the target fields agree with the target: a log target
// needs a finite offset > 0 and a finite learnt maximum, a linear one both 0. Model files and
// the segment stage check a regression with it.
void check_regression_target(const LinearRegression& regression);

// Least squares on rows (feature(histogram), target), feature = params.features, target
// transformed as params.target (the model records both; a log target needs every target >= 0
// and a positive mean, its offset c is kLogTargetOffsetFraction * the mean). The bins of every histogram sum to 1, so
// [q, 1] is rank-deficient: solved with a complete orthogonal decomposition (minimum-norm,
// deterministic), or ridge on the weights (not the intercept) when ridge > 0. Throws Error
// for no rows, inconsistent sizes or non-finite values.
// ridge = 0: the norm minimised is that of [weights, intercept] together, so on sum-to-one data
//   intercept = sum(weights); directions below 1e-6 of the largest pivot (float-rounding level)
//   count as null. ridge > 0: solved on centred data, minimising
//   sum (y - w.q - b)^2 + ridge * |w|^2 (ridge in units of summed squared error, not per row).
// Predictions on sum-to-one histograms are the same for every member of the solution family.
LinearRegression fit_regression(std::span<const std::vector<float>> histograms,
                                std::span<const double> targets, const RegressionParams& params);

// Online recursive least squares with forgetting factor, for learning in flight.
class RecursiveLeastSquares {
 public:
  // features: number of textons; lambda in (0, 1]: forgetting factor; delta: initial P = I/delta.
  // With lambda = 1 the model equals ridge regression with penalty delta on [weights, intercept]
  // (-> the minimum-norm batch solution as delta -> 0). With lambda < 1 the eigenvalues of P are
  // clipped to <= 1/delta after each update, so directions the data never excite (the sum-to-one
  // direction) cannot wind up to infinity. That costs an eigen-decomposition of P per update
  // (~0.1 ms for 30 textons on a desktop core; it allocates); lambda = 1 skips it.
  // Throws Error for features < 1, lambda outside (0, 1], delta <= 0; update() throws for a size
  // mismatch or non-finite input.
  // target / target_offset: as LinearRegression (a log target needs a finite offset > 0, which
  // an online learner cannot take from data it has not seen yet; each update learns
  // log(target + offset) and needs target + offset > 0; the model's learnt_max is the largest
  // of the updates so far).
  RecursiveLeastSquares(int features, double lambda = 1.0, double delta = 1e-2,
                        RegressionFeatures map = RegressionFeatures::histogram,
                        RegressionTarget target = RegressionTarget::linear,
                        double target_offset = 0.0);
  void update(std::span<const float> histogram, double target);
  LinearRegression model() const;
  long samples() const { return samples_; }

 private:
  int n_;
  RegressionFeatures map_;
  RegressionTarget target_;
  double target_offset_;
  double learnt_max_ = 0.0;  // log target: the largest learnt value of the updates so far
  double lambda_;
  double delta_;               // prior: P starts as I / delta_; its eigenvalues stay <= 1/delta_
  std::vector<double> theta_;  // weights then intercept
  std::vector<double> p_;      // (n+1) x (n+1), row-major
  std::vector<double> scratch_;
  long samples_ = 0;
};

// Normalised RMSE (paper eq. 6): RMSE / (max(truth) - min(truth)). Throws Error for empty or
// mismatched input; returns +inf when the truth has no range.
double nrmse(std::span<const double> predicted, std::span<const double> truth);

inline double regression_feature(RegressionFeatures features, double q) {
  return features == RegressionFeatures::sqrt ? std::sqrt(q) : q;
}

inline double LinearRegression::response(double linear_value) const {
  if (target == RegressionTarget::linear) return linear_value;
  return std::exp(linear_value < learnt_max ? linear_value : learnt_max) - target_offset;
}

}  // namespace landsight
