// Regression from a texton histogram q to roughness: f(q) = weights . phi(q) + intercept, with
// phi(q) = q (paper eq. 7) or sqrt(q) (below), and the metrics the paper reports.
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

struct LinearRegression {
  std::vector<double> weights;  // one per texton
  double intercept = 0.0;
  RegressionFeatures features = RegressionFeatures::histogram;
  // intercept + sum_k weights[k] * feature(histogram[k]); throws Error on size mismatch.
  double predict(std::span<const float> histogram) const;
};

struct RegressionParams {
  double ridge = 0.0;  // >= 0; 0 = plain least squares, minimum-norm solution
  RegressionFeatures features = RegressionFeatures::histogram;
};

// Least squares on rows (feature(histogram), target), feature = params.features (the model
// records it). The bins of every histogram sum to 1, so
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
  RecursiveLeastSquares(int features, double lambda = 1.0, double delta = 1e-2,
                        RegressionFeatures map = RegressionFeatures::histogram);
  void update(std::span<const float> histogram, double target);
  LinearRegression model() const;
  long samples() const { return samples_; }

 private:
  int n_;
  RegressionFeatures map_;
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

}  // namespace landsight
