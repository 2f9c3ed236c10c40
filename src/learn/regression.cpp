// Linear regression from texton histograms to roughness (paper eq. 7), batch and online.
//
// The rank deficiency. Every histogram sums to 1, so the column of ones in [q, 1] equals the sum
// of the q columns and the direction n = [1, ..., 1, -1] (weights +1, intercept -1) is in the null
// space: adding c*n to any solution changes no prediction on sum-to-one inputs. Batch least
// squares picks the minimum-norm solution over the whole vector [weights, intercept] (so the
// solution is orthogonal to n: intercept = sum(weights) exactly when all rows sum to 1). The
// histograms arrive as float, so a row sums to 1 only within float rounding (~1e-7); the
// decomposition must therefore treat singular directions at float-rounding level as zero.
// Otherwise it "resolves" n from rounding noise: the weights move along n by an amount set by
// that noise (measured: ~9 on 400 rows with weights of size 1), so the answer is neither the
// minimum-norm one nor stable under a change of rounding. See kRankThreshold.
#include "landsight/regression.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include "landsight/error.h"

namespace landsight {
namespace {

// Relative pivot threshold of the complete orthogonal decomposition: pivots below
// kRankThreshold * |largest pivot| count as zero. Inputs are float (relative precision 6e-8),
// and the rounding of a 30-bin sum lands the sum-to-one direction near 1e-7 relative; 1e-6
// sits safely above that yet far below any direction real data can resolve from float input.
constexpr double kRankThreshold = 1e-6;

void check_rows(std::span<const std::vector<float>> histograms, std::span<const double> targets) {
  require(!histograms.empty(), "regression: no training rows (need at least 1)");
  require(histograms.size() == targets.size(),
          "regression: " + std::to_string(histograms.size()) + " histograms but " +
              std::to_string(targets.size()) + " targets (must be equal)");
  const std::size_t m = histograms.front().size();
  require(m > 0, "regression: histograms have 0 bins (need at least 1)");
  for (std::size_t i = 0; i < histograms.size(); ++i) {
    if (histograms[i].size() != m)
      throw Error("regression: histogram " + std::to_string(i) + " has " +
                  std::to_string(histograms[i].size()) + " bins, histogram 0 has " +
                  std::to_string(m) + " (must all be equal)");
    for (float v : histograms[i])
      if (!std::isfinite(v))
        throw Error("regression: histogram " + std::to_string(i) + " has a non-finite bin");
    if (!std::isfinite(targets[i]))
      throw Error("regression: target " + std::to_string(i) + " is not finite");
  }
}

}  // namespace

std::string_view regression_features_name(RegressionFeatures features) {
  return features == RegressionFeatures::sqrt ? "sqrt" : "histogram";
}

RegressionFeatures parse_regression_features(std::string_view name) {
  if (name == "histogram") return RegressionFeatures::histogram;
  if (name == "sqrt") return RegressionFeatures::sqrt;
  throw Error("regression features '" + std::string(name) + "': expected histogram or sqrt");
}

std::string_view regression_target_name(RegressionTarget target) {
  return target == RegressionTarget::log ? "log" : "linear";
}

RegressionTarget parse_regression_target(std::string_view name) {
  if (name == "linear") return RegressionTarget::linear;
  if (name == "log") return RegressionTarget::log;
  throw Error("regression target '" + std::string(name) + "': expected linear or log");
}

void check_regression_target(const LinearRegression& regression) {
  if (regression.target == RegressionTarget::log) {
    require(std::isfinite(regression.target_offset) && regression.target_offset > 0.0,
            "regression: the log target's offset " + std::to_string(regression.target_offset) +
                " must be finite and > 0");
    require(std::isfinite(regression.learnt_max),
            "regression: the log target's learnt maximum is not finite");
  } else {
    require(regression.target_offset == 0.0 && regression.learnt_max == 0.0,
            "regression: a linear target has an offset or a learnt maximum (must be 0)");
  }
}

double LinearRegression::linear_part(std::span<const float> histogram) const {
  if (histogram.size() != weights.size())
    throw Error("regression: histogram has " + std::to_string(histogram.size()) +
                " bins, the model has " + std::to_string(weights.size()) + " weights");
  double sum = intercept;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    sum += weights[i] * regression_feature(features, histogram[i]);
  }
  return sum;
}

LinearRegression fit_regression(std::span<const std::vector<float>> histograms,
                                std::span<const double> targets, const RegressionParams& params) {
  require(std::isfinite(params.ridge) && params.ridge >= 0,
          "regression.ridge: " + std::to_string(params.ridge) + " must be finite and >= 0");
  check_rows(histograms, targets);
  const auto n = static_cast<Eigen::Index>(histograms.size());
  const auto m = static_cast<Eigen::Index>(histograms.front().size());

  const RegressionFeatures f = params.features;
  if (f == RegressionFeatures::sqrt) {
    for (std::size_t i = 0; i < histograms.size(); ++i) {
      const bool negative = std::any_of(histograms[i].begin(), histograms[i].end(), [](float v) { return v < 0.0f; });
      require(!negative, [&] {
        return "regression: histogram " + std::to_string(i) + " has a negative bin (sqrt features need bins >= 0)";
      });
    }
  }
  LinearRegression model;
  model.features = f;
  model.target = params.target;
  model.weights.assign(static_cast<std::size_t>(m), 0.0);
  // The values the linear part learns: the targets, or log(target + c).
  std::vector<double> learnt(targets.begin(), targets.end());
  if (params.target == RegressionTarget::log) {
    double sum = 0.0;
    for (std::size_t i = 0; i < learnt.size(); ++i) {
      require(learnt[i] >= 0.0, [&] {
        return "regression: target " + std::to_string(i) + " is " + std::to_string(learnt[i]) +
               " (a log target needs every target >= 0)";
      });
      sum += learnt[i];
    }
    const double mean = sum / static_cast<double>(learnt.size());
    require(mean > 0.0, "regression: every target is 0 (a log target needs a positive mean)");
    model.target_offset = kLogTargetOffsetFraction * mean;
    for (double& v : learnt) v = std::log(v + model.target_offset);
    model.learnt_max = *std::max_element(learnt.begin(), learnt.end());
  }

  if (params.ridge == 0.0) {
    Eigen::MatrixXd a(n, m + 1);
    Eigen::VectorXd y(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const auto& q = histograms[static_cast<std::size_t>(r)];
      for (Eigen::Index c = 0; c < m; ++c) a(r, c) = regression_feature(f, q[static_cast<std::size_t>(c)]);
      a(r, m) = 1.0;
      y(r) = learnt[static_cast<std::size_t>(r)];
    }
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
    cod.setThreshold(kRankThreshold);
    cod.compute(a);
    const Eigen::VectorXd theta = cod.solve(y);
    for (Eigen::Index c = 0; c < m; ++c) model.weights[static_cast<std::size_t>(c)] = theta(c);
    model.intercept = theta(m);
  } else {
    // Ridge on the weights only, by centering: with the intercept free, the optimum has
    // intercept = mean(y) - mean(q) . w, and w solves (Qc' Qc + ridge I) w = Qc' yc on the
    // centred data. ridge is in units of summed squared residuals (it is not divided by n).
    // Qc' Qc + ridge I is positive definite, so the solution is unique; the sum-to-one
    // direction is simply shrunk to zero in w.
    Eigen::MatrixXd qc(n, m);
    Eigen::VectorXd y(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const auto& q = histograms[static_cast<std::size_t>(r)];
      for (Eigen::Index c = 0; c < m; ++c) qc(r, c) = regression_feature(f, q[static_cast<std::size_t>(c)]);
      y(r) = learnt[static_cast<std::size_t>(r)];
    }
    const Eigen::RowVectorXd q_mean = qc.colwise().mean();
    const double y_mean = y.mean();
    qc.rowwise() -= q_mean;
    y.array() -= y_mean;
    Eigen::MatrixXd gram = qc.transpose() * qc;
    gram.diagonal().array() += params.ridge;
    const Eigen::VectorXd w = gram.llt().solve(qc.transpose() * y);
    for (Eigen::Index c = 0; c < m; ++c) model.weights[static_cast<std::size_t>(c)] = w(c);
    model.intercept = y_mean - q_mean.dot(w);
  }

  for (double w : model.weights)
    require(std::isfinite(w), "regression: the solution is not finite (degenerate input)");
  require(std::isfinite(model.intercept), "regression: the intercept is not finite");
  return model;
}

// Standard exponentially weighted RLS on x = [q, 1]:
//   k = P x / (lambda + x' P x),  theta += k (y - theta' x),  P = (P - k x' P) / lambda.
// The initial P = I / delta is a prior theta ~ N(0, P): with lambda = 1 the estimate after t
// samples is exactly the ridge solution argmin sum (y - x' theta)^2 + delta |theta|^2 (weights
// and intercept both penalised), which tends to the minimum-norm least-squares solution as
// delta -> 0. That is how the sum-to-one collinearity is handled: the direction n = [1,..,1,-1]
// receives no information, so P keeps its prior 1/delta there, theta never moves along it, and
// the answer is the minimum-norm one, as in fit_regression.
// With lambda < 1 that unexcited direction would grow as lambda^-t (covariance wind-up) and
// overflow after a few thousand frames; so after each update the eigenvalues of P are clipped
// at the prior's 1/delta: a direction the data never excites can be no more uncertain than
// before any data arrived. The clip leaves theta untouched and excited directions (eigenvalues
// far below 1/delta) unchanged.
RecursiveLeastSquares::RecursiveLeastSquares(int features, double lambda, double delta,
                                             RegressionFeatures map, RegressionTarget target,
                                             double target_offset)
    : n_(features), map_(map), target_(target), target_offset_(target_offset), lambda_(lambda),
      delta_(delta) {
  if (target == RegressionTarget::log) {
    require(std::isfinite(target_offset) && target_offset > 0,
            "rls.target_offset: " + std::to_string(target_offset) +
                " must be finite and > 0 for a log target");
  } else {
    require(target_offset == 0.0, "rls.target_offset: " + std::to_string(target_offset) +
                                      " must be 0 for a linear target");
  }
  require(features >= 1, "rls.features: " + std::to_string(features) + " must be >= 1");
  require(std::isfinite(lambda) && lambda > 0 && lambda <= 1,
          "rls.lambda: " + std::to_string(lambda) + " must be in (0, 1]");
  require(std::isfinite(delta) && delta > 0,
          "rls.delta: " + std::to_string(delta) + " must be finite and > 0");
  const std::size_t d = static_cast<std::size_t>(n_) + 1;
  theta_.assign(d, 0.0);
  p_.assign(d * d, 0.0);
  for (std::size_t i = 0; i < d; ++i) p_[i * d + i] = 1.0 / delta;
  scratch_.assign(2 * d, 0.0);  // x, then P x
}

void RecursiveLeastSquares::update(std::span<const float> histogram, double target) {
  if (histogram.size() != static_cast<std::size_t>(n_))
    throw Error("rls: histogram has " + std::to_string(histogram.size()) + " bins, expected " +
                std::to_string(n_));
  for (float v : histogram) {
    if (!std::isfinite(v)) throw Error("rls: histogram has a non-finite bin");
    if (map_ == RegressionFeatures::sqrt && v < 0.0f)
      throw Error("rls: histogram has a negative bin (sqrt features need bins >= 0)");
  }
  if (!std::isfinite(target)) throw Error("rls: target is not finite");
  if (target_ == RegressionTarget::log) {
    if (!(target + target_offset_ > 0.0))
      throw Error("rls: target " + std::to_string(target) + " + offset " +
                  std::to_string(target_offset_) + " is not > 0 (a log target needs it)");
    target = std::log(target + target_offset_);
    learnt_max_ = samples_ == 0 ? target : std::max(learnt_max_, target);
  }

  const Eigen::Index d = n_ + 1;
  Eigen::Map<Eigen::MatrixXd> p(p_.data(), d, d);  // symmetric, so the storage order is moot
  Eigen::Map<Eigen::VectorXd> theta(theta_.data(), d);
  Eigen::Map<Eigen::VectorXd> x(scratch_.data(), d);
  Eigen::Map<Eigen::VectorXd> px(scratch_.data() + d, d);
  for (Eigen::Index i = 0; i < n_; ++i) x(i) = regression_feature(map_, histogram[static_cast<std::size_t>(i)]);
  x(n_) = 1.0;

  px.noalias() = p * x;
  const double denom = lambda_ + x.dot(px);
  const double error = target - theta.dot(x);
  theta += px * (error / denom);
  // P - (P x)(P x)' / denom, the symmetric form of P - k x' P.
  p.noalias() -= px * (px.transpose() / denom);
  if (lambda_ < 1.0) p /= lambda_;
  // Rounding makes P drift from symmetric over many updates; keep it exactly symmetric.
  p = (0.5 * (p + p.transpose())).eval();

  if (lambda_ < 1.0) {
    const double cap = 1.0 / delta_;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p);
    const Eigen::VectorXd& values = eig.eigenvalues();
    if (values.maxCoeff() > cap || values.minCoeff() < 0.0) {
      const Eigen::VectorXd clipped = values.cwiseMax(0.0).cwiseMin(cap);
      p = eig.eigenvectors() * clipped.asDiagonal() * eig.eigenvectors().transpose();
    }
  }
  ++samples_;
}

LinearRegression RecursiveLeastSquares::model() const {
  LinearRegression m;
  m.weights.assign(theta_.begin(), theta_.begin() + n_);
  m.intercept = theta_[static_cast<std::size_t>(n_)];
  m.features = map_;
  m.target = target_;
  m.target_offset = target_offset_;
  m.learnt_max = learnt_max_;
  return m;
}

double nrmse(std::span<const double> predicted, std::span<const double> truth) {
  require(!truth.empty(), "nrmse: no values (need at least 1)");
  require(predicted.size() == truth.size(), "nrmse: " + std::to_string(predicted.size()) +
                                                " predictions but " + std::to_string(truth.size()) +
                                                " truth values (must be equal)");
  double sum_sq = 0.0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!std::isfinite(predicted[i]) || !std::isfinite(truth[i]))
      throw Error("nrmse: value " + std::to_string(i) + " is not finite");
    const double e = predicted[i] - truth[i];
    sum_sq += e * e;
    lo = std::min(lo, truth[i]);
    hi = std::max(hi, truth[i]);
  }
  const double rmse = std::sqrt(sum_sq / static_cast<double>(truth.size()));
  if (hi == lo) return std::numeric_limits<double>::infinity();
  return rmse / (hi - lo);
}

}  // namespace landsight
