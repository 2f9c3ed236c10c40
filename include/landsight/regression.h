// Regression from a texton histogram q to roughness: f(q) = weights . q + intercept (paper
// eq. 7), and the metrics the paper reports.
#pragma once

#include <span>
#include <vector>

namespace landsight {

struct LinearRegression {
  std::vector<double> weights;  // one per texton
  double intercept = 0.0;
  double predict(std::span<const float> histogram) const;  // throws Error on size mismatch
};

struct RegressionParams {
  double ridge = 0.0;  // >= 0; 0 = plain least squares, minimum-norm solution
};

// Least squares on rows (histogram, target). The bins of every histogram sum to 1, so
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
  RecursiveLeastSquares(int features, double lambda = 1.0, double delta = 1e-2);
  void update(std::span<const float> histogram, double target);
  LinearRegression model() const;
  long samples() const { return samples_; }

 private:
  int n_;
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

}  // namespace landsight
