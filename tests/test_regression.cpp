// Regression (paper eq. 7) and NRMSE (eq. 6) against known answers: synthetic histograms with
// a known linear model, the sum-to-one collinearity, ridge shrinkage, RLS vs batch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/regression.h"

namespace landsight {
namespace {

constexpr int kBins = 30;

// Dirichlet(1, ..., 1) histogram: normalised exponentials, rounded to float as the texton stage
// delivers them (so a row sums to 1 only within float rounding, as in real data).
std::vector<float> random_histogram(Rng& rng, int bins) {
  std::vector<double> e(static_cast<std::size_t>(bins));
  double sum = 0.0;
  for (double& v : e) {
    v = -std::log(1.0 - rng.uniform());
    sum += v;
  }
  std::vector<float> q(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) q[i] = static_cast<float>(e[i] / sum);
  return q;
}

// A histogram of `patches` labels, counts / patches: the sampled texton distribution.
std::vector<float> count_histogram(Rng& rng, int bins, int patches) {
  std::vector<float> q(static_cast<std::size_t>(bins), 0.0f);
  for (int k = 0; k < patches; ++k) q[rng.below(static_cast<std::uint32_t>(bins))] += 1.0f;
  for (float& v : q) v /= static_cast<float>(patches);
  return q;
}

struct Truth {
  std::vector<double> weights;
  double intercept = 0.0;
  double operator()(const std::vector<float>& q) const {
    double s = intercept;
    for (std::size_t i = 0; i < q.size(); ++i) s += weights[i] * q[i];
    return s;
  }
};

Truth random_truth(Rng& rng, int bins, double intercept) {
  Truth t;
  t.intercept = intercept;
  for (int i = 0; i < bins; ++i) t.weights.push_back(4.0 * rng.uniform() - 1.0);
  return t;
}

struct Data {
  std::vector<std::vector<float>> q;
  std::vector<double> y;
};

Data make_data(Rng& rng, const Truth& truth, int rows, double noise, bool counts = false) {
  Data d;
  for (int r = 0; r < rows; ++r) {
    d.q.push_back(counts ? count_histogram(rng, kBins, 25) : random_histogram(rng, kBins));
    d.y.push_back(truth(d.q.back()) + noise * (2.0 * rng.uniform() - 1.0));
  }
  return d;
}

double norm(const LinearRegression& m) {
  double s = m.intercept * m.intercept;
  for (double w : m.weights) s += w * w;
  return std::sqrt(s);
}

double sum_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

bool all_finite(const LinearRegression& m) {
  for (double w : m.weights)
    if (!std::isfinite(w)) return false;
  return std::isfinite(m.intercept);
}

TEST(Regression, RecoversKnownModelPredictionsAndMinimumNorm) {
  Rng rng(11);
  const Truth truth = random_truth(rng, kBins, 0.5);
  const Data train = make_data(rng, truth, 400, 1e-6);
  const LinearRegression model = fit_regression(train.q, train.y, {});
  ASSERT_EQ(model.weights.size(), static_cast<std::size_t>(kBins));
  ASSERT_TRUE(all_finite(model));

  double worst = 0.0;
  for (int t = 0; t < 200; ++t) {
    const auto q = random_histogram(rng, kBins);
    worst = std::max(worst, std::abs(model.predict(q) - truth(q)));
  }
  std::printf("  worst prediction error on fresh histograms: %.3g\n", worst);
  EXPECT_LT(worst, 1e-4);

  // Identifiable only up to c * [1, ..., 1, -1]. The minimum-norm member is orthogonal to it,
  // i.e. intercept = sum(weights), which fixes c = (b* - sum w*) / (m + 1).
  EXPECT_NEAR(model.intercept, sum_of(model.weights), 1e-4);
  const double c = (truth.intercept - sum_of(truth.weights)) / (kBins + 1);
  double worst_w = std::abs(model.intercept - (truth.intercept - c));
  for (int i = 0; i < kBins; ++i)
    worst_w = std::max(worst_w, std::abs(model.weights[static_cast<std::size_t>(i)] -
                                         (truth.weights[static_cast<std::size_t>(i)] + c)));
  std::printf("  worst deviation from the minimum-norm weights: %.3g\n", worst_w);
  EXPECT_LT(worst_w, 1e-3);
}

TEST(Regression, CollinearityGivesNoBlowUp) {
  Rng rng(12);
  const Truth truth = random_truth(rng, kBins, 2.0);
  // Float-rounded rows: without a rank threshold at float level the sum-to-one direction is
  // "resolved" from rounding noise and the weights become huge.
  const Data train = make_data(rng, truth, 300, 0.0);
  const LinearRegression model = fit_regression(train.q, train.y, {});
  ASSERT_TRUE(all_finite(model));
  double truth_norm = std::abs(truth.intercept);
  for (double w : truth.weights) truth_norm = std::max(truth_norm, std::abs(w));
  EXPECT_LT(norm(model), 10.0 * truth_norm * std::sqrt(kBins + 1.0));

  // Sampled histograms (counts / 25) with textons that never occur, fewer rows than unknowns:
  // still finite, and it interpolates the training rows.
  Data few;
  for (int r = 0; r < 10; ++r) {
    std::vector<float> q(kBins, 0.0f);
    for (int k = 0; k < 25; ++k) q[rng.below(8)] += 1.0f / 25.0f;  // only bins 0..7 used
    few.q.push_back(q);
    few.y.push_back(truth(q));
  }
  const LinearRegression under = fit_regression(few.q, few.y, {});
  ASSERT_TRUE(all_finite(under));
  for (std::size_t r = 0; r < few.q.size(); ++r)
    EXPECT_NEAR(under.predict(few.q[r]), few.y[r], 1e-6);
  // Minimum norm: unused bins get weight 0.
  for (int i = 8; i < kBins; ++i)
    EXPECT_NEAR(under.weights[static_cast<std::size_t>(i)], 0.0, 1e-9);

  // One row, constant targets: a degenerate but legal fit.
  const std::vector<std::vector<float>> one = {few.q[0]};
  const std::vector<double> y1 = {3.0};
  const LinearRegression single = fit_regression(one, y1, {});
  ASSERT_TRUE(all_finite(single));
  EXPECT_NEAR(single.predict(one[0]), 3.0, 1e-9);
}

TEST(Regression, IsDeterministic) {
  Rng rng(13);
  const Truth truth = random_truth(rng, kBins, 0.1);
  const Data train = make_data(rng, truth, 100, 1e-2, /*counts=*/true);
  const LinearRegression a = fit_regression(train.q, train.y, {});
  const LinearRegression b = fit_regression(train.q, train.y, {});
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.intercept, b.intercept);
}

TEST(Regression, RidgeShrinksWeightsButNotIntercept) {
  Rng rng(14);
  const Truth truth = random_truth(rng, kBins, 1.5);
  const Data train = make_data(rng, truth, 200, 1e-3);
  double y_mean = 0.0;
  for (double y : train.y) y_mean += y;
  y_mean /= static_cast<double>(train.y.size());

  double previous = std::numeric_limits<double>::infinity();
  for (double ridge : {1e-6, 1e-3, 1e-1, 1.0, 10.0, 1e3, 1e7}) {
    const LinearRegression m = fit_regression(train.q, train.y, {ridge});
    ASSERT_TRUE(all_finite(m));
    double wn = 0.0;
    for (double w : m.weights) wn += w * w;
    wn = std::sqrt(wn);
    EXPECT_LE(wn, previous * (1.0 + 1e-9)) << "ridge " << ridge;
    previous = wn;
    if (ridge == 1e7) {
      EXPECT_LT(wn, 1e-4);
      // Weights ~0, intercept unpenalised: it becomes the mean target, not 0.
      EXPECT_NEAR(m.intercept, y_mean, 1e-3);
    }
  }
  // A tiny ridge predicts like plain least squares.
  const LinearRegression ls = fit_regression(train.q, train.y, {});
  const LinearRegression tiny = fit_regression(train.q, train.y, {1e-9});
  for (int t = 0; t < 50; ++t) {
    const auto q = random_histogram(rng, kBins);
    EXPECT_NEAR(tiny.predict(q), ls.predict(q), 1e-5);
  }
}

TEST(Regression, RecursiveLeastSquaresConvergesToBatch) {
  Rng rng(15);
  const Truth truth = random_truth(rng, kBins, 0.7);
  const Data train = make_data(rng, truth, 300, 1e-2);
  const LinearRegression batch = fit_regression(train.q, train.y, {});

  RecursiveLeastSquares rls(kBins, 1.0, 1e-6);
  for (std::size_t r = 0; r < train.q.size(); ++r) rls.update(train.q[r], train.y[r]);
  EXPECT_EQ(rls.samples(), 300);
  const LinearRegression online = rls.model();
  ASSERT_TRUE(all_finite(online));
  double worst = 0.0;
  for (int t = 0; t < 200; ++t) {
    const auto q = random_histogram(rng, kBins);
    worst = std::max(worst, std::abs(online.predict(q) - batch.predict(q)));
  }
  std::printf("  worst |RLS - batch| prediction: %.3g\n", worst);
  EXPECT_LT(worst, 1e-5);
  // The isotropic prior never moves theta along the null direction: minimum norm as well.
  EXPECT_NEAR(online.intercept, sum_of(online.weights), 1e-3);

  // The default delta (1e-2) is a mild ridge: close, not equal.
  RecursiveLeastSquares rls_default(kBins);
  for (std::size_t r = 0; r < train.q.size(); ++r) rls_default.update(train.q[r], train.y[r]);
  for (int t = 0; t < 20; ++t) {
    const auto q = random_histogram(rng, kBins);
    EXPECT_NEAR(rls_default.model().predict(q), batch.predict(q), 2e-2);
  }
}

TEST(Regression, RecursiveLeastSquaresForgetsAndStaysFinite) {
  Rng rng(16);
  const Truth before = random_truth(rng, kBins, 0.0);
  const Truth after = random_truth(rng, kBins, 1.0);
  // lambda = 0.8 for 4000 frames of histograms of 32 patches (counts / 32: exact in float, so
  // every row sums to exactly 1 and the sum-to-one direction gets no information at all).
  // Without the covariance clip that direction of P would grow as 0.8^-t and overflow to inf
  // after ~3200 frames, ruining the model.
  RecursiveLeastSquares rls(kBins, 0.8, 1e-2);
  for (int t = 0; t < 4000; ++t) {
    const Truth& truth = t < 2000 ? before : after;
    const auto q = count_histogram(rng, kBins, 32);
    rls.update(q, truth(q));
  }
  const LinearRegression m = rls.model();
  ASSERT_TRUE(all_finite(m));
  double worst = 0.0;
  for (int t = 0; t < 100; ++t) {
    const auto q = random_histogram(rng, kBins);
    worst = std::max(worst, std::abs(m.predict(q) - after(q)));
  }
  std::printf("  worst error after the switch (lambda 0.8): %.3g\n", worst);
  EXPECT_LT(worst, 1e-3);
}

TEST(Regression, SqrtFeaturesRecoverAModelLinearInTheRoots) {
  // Targets exactly intercept + w . sqrt(q): fitting with sqrt features recovers w and the
  // intercept (the rows [sqrt(q), 1] have full rank), predict applies the roots, and the model
  // says what it is linear in. Fitting the same data linearly in q cannot (it leaves a residual).
  Rng rng(41);
  Truth truth = random_truth(rng, kBins, 0.3);
  std::vector<std::vector<float>> q;
  std::vector<double> y;
  for (int r = 0; r < 400; ++r) {
    q.push_back(random_histogram(rng, kBins));
    double v = truth.intercept;
    for (int k = 0; k < kBins; ++k) v += truth.weights[static_cast<std::size_t>(k)] * std::sqrt(double(q.back()[static_cast<std::size_t>(k)]));
    y.push_back(v);
  }
  RegressionParams params;
  params.features = RegressionFeatures::sqrt;
  const LinearRegression m = fit_regression(q, y, params);
  EXPECT_EQ(m.features, RegressionFeatures::sqrt);
  for (int k = 0; k < kBins; ++k) EXPECT_NEAR(m.weights[static_cast<std::size_t>(k)], truth.weights[static_cast<std::size_t>(k)], 1e-6) << k;
  EXPECT_NEAR(m.intercept, truth.intercept, 1e-6);
  // predict by hand on a fresh histogram.
  const std::vector<float> h = random_histogram(rng, kBins);
  double want = truth.intercept;
  for (int k = 0; k < kBins; ++k) want += truth.weights[static_cast<std::size_t>(k)] * std::sqrt(double(h[static_cast<std::size_t>(k)]));
  EXPECT_NEAR(m.predict(h), want, 1e-6);

  const LinearRegression linear = fit_regression(q, y, {});
  EXPECT_EQ(linear.features, RegressionFeatures::histogram);
  double residual = 0.0;
  for (std::size_t r = 0; r < q.size(); ++r) residual = std::max(residual, std::abs(linear.predict(q[r]) - y[r]));
  EXPECT_GT(residual, 1e-3) << "a model in sqrt(q) is not linear in q";

  // Ridge and the online estimate take the same features.
  params.ridge = 1e-9;
  const LinearRegression ridge = fit_regression(q, y, params);
  EXPECT_EQ(ridge.features, RegressionFeatures::sqrt);
  EXPECT_NEAR(ridge.predict(h), want, 1e-4);
  RecursiveLeastSquares rls(kBins, 1.0, 1e-9, RegressionFeatures::sqrt);
  for (std::size_t r = 0; r < q.size(); ++r) rls.update(q[r], y[r]);
  EXPECT_EQ(rls.model().features, RegressionFeatures::sqrt);
  EXPECT_NEAR(rls.model().predict(h), want, 1e-4);
}

TEST(Regression, LogTargetRecoversAModelLinearInTheLogOfTheTarget) {
  // Targets t = exp(truth(q)) - c with c = M / 11, M = mean(exp(truth(q))): then c is exactly
  // kLogTargetOffsetFraction * mean(t) (c = 0.1 (M - c)), so log(t + c) = truth(q) and the fit
  // must give back the truth's predictions, the offset and the largest learnt value; predict
  // answers in target units. A linear fit of the same targets leaves a residual.
  Rng rng(43);
  const Truth truth = random_truth(rng, kBins, -1.0);
  std::vector<std::vector<float>> q;
  std::vector<double> lin;
  double m = 0.0, top = -1e300;
  for (int r = 0; r < 400; ++r) {
    q.push_back(random_histogram(rng, kBins));
    lin.push_back(truth(q.back()));
    m += std::exp(lin.back());
    top = std::max(top, lin.back());
  }
  m /= static_cast<double>(lin.size());
  ASSERT_EQ(kLogTargetOffsetFraction, 0.1);
  const double c = m / 11.0;
  std::vector<double> y;
  for (double v : lin) y.push_back(std::exp(v) - c);
  RegressionParams params;
  params.target = RegressionTarget::log;
  const LinearRegression model = fit_regression(q, y, params);
  EXPECT_EQ(model.target, RegressionTarget::log);
  EXPECT_NEAR(model.target_offset, c, 1e-12 * c);
  EXPECT_NEAR(model.learnt_max, top, 1e-12);
  for (std::size_t r = 0; r < q.size(); r += 37) {
    EXPECT_NEAR(model.linear_part(q[r]), lin[r], 1e-6) << r;
    EXPECT_NEAR(model.predict(q[r]), y[r], 1e-6 * (1.0 + std::abs(y[r]))) << r;
  }
  // Above the largest learnt value the linear part is capped: a histogram all in the texton of
  // the largest weight lies beyond every training row.
  std::size_t big = 0;
  for (std::size_t k = 1; k < truth.weights.size(); ++k)
    if (truth.weights[k] > truth.weights[big]) big = k;
  std::vector<float> extreme(static_cast<std::size_t>(kBins), 0.0f);
  extreme[big] = 1.0f;
  ASSERT_GT(truth(extreme), top + 0.1);
  EXPECT_DOUBLE_EQ(model.predict(extreme), std::exp(model.learnt_max) - model.target_offset);
  EXPECT_DOUBLE_EQ(model.response(model.learnt_max + 50.0), model.response(model.learnt_max));
  // The response is increasing below the cap, and the linear target's is the identity.
  EXPECT_LT(model.response(top - 2.0), model.response(top - 1.0));
  const LinearRegression linear = fit_regression(q, y, {});
  EXPECT_EQ(linear.target, RegressionTarget::linear);
  EXPECT_EQ(linear.response(-3.25), -3.25);
  double residual = 0.0;
  for (std::size_t r = 0; r < q.size(); ++r) residual = std::max(residual, std::abs(linear.predict(q[r]) - y[r]));
  EXPECT_GT(residual, 1e-3) << "targets exponential in q are not linear in q";

  // Ridge and the online estimate (given the same offset) learn the same log targets.
  params.ridge = 1e-9;
  const LinearRegression ridge = fit_regression(q, y, params);
  EXPECT_EQ(ridge.target, RegressionTarget::log);
  EXPECT_NEAR(ridge.predict(q[5]), y[5], 1e-4 * (1.0 + std::abs(y[5])));
  RecursiveLeastSquares rls(kBins, 1.0, 1e-9, RegressionFeatures::histogram, RegressionTarget::log, c);
  for (std::size_t r = 0; r < q.size(); ++r) rls.update(q[r], y[r]);
  const LinearRegression online = rls.model();
  EXPECT_EQ(online.target, RegressionTarget::log);
  EXPECT_EQ(online.target_offset, c);
  EXPECT_NEAR(online.learnt_max, top, 1e-12);
  EXPECT_NEAR(online.predict(q[5]), y[5], 1e-4 * (1.0 + std::abs(y[5])));
}

TEST(Regression, LogTargetRefusesWhatItCannotLearn) {
  for (RegressionTarget t : {RegressionTarget::linear, RegressionTarget::log}) {
    EXPECT_EQ(parse_regression_target(regression_target_name(t)), t);
  }
  EXPECT_THROW(parse_regression_target("sqrt"), Error);
  RegressionParams params;
  params.target = RegressionTarget::log;
  const std::vector<std::vector<float>> q = {{0.5f, 0.5f}, {1.0f, 0.0f}, {0.25f, 0.75f}};
  try {
    fit_regression(q, std::vector<double>{1.0, -0.5, 2.0}, params);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("target 1 is -0.5"), std::string::npos) << e.what();
  }
  try {
    fit_regression(q, std::vector<double>{0.0, 0.0, 0.0}, params);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("every target is 0"), std::string::npos) << e.what();
  }
  // Zero targets beside positive ones are fine: the offset keeps their log finite.
  const LinearRegression m = fit_regression(q, std::vector<double>{0.0, 1.0, 2.0}, params);
  EXPECT_DOUBLE_EQ(m.target_offset, 0.1);
  EXPECT_TRUE(std::isfinite(m.predict(q[0])));
  // The online learner needs its offset up front, and a target above -offset.
  EXPECT_THROW(RecursiveLeastSquares(2, 1.0, 1e-2, RegressionFeatures::histogram, RegressionTarget::log, 0.0), Error);
  EXPECT_THROW(RecursiveLeastSquares(2, 1.0, 1e-2, RegressionFeatures::histogram, RegressionTarget::linear, 0.5), Error);
  RecursiveLeastSquares rls(2, 1.0, 1e-2, RegressionFeatures::histogram, RegressionTarget::log, 0.5);
  EXPECT_THROW(rls.update(q[0], -0.5), Error);
  EXPECT_NO_THROW(rls.update(q[0], -0.25));
}

TEST(Regression, FeatureNamesParseAndBadOnesFail) {
  for (RegressionFeatures f : {RegressionFeatures::histogram, RegressionFeatures::sqrt}) {
    EXPECT_EQ(parse_regression_features(regression_features_name(f)), f);
  }
  EXPECT_THROW(parse_regression_features("log"), Error);
  // Square roots of a negative bin: refused, naming the histogram.
  RegressionParams params;
  params.features = RegressionFeatures::sqrt;
  std::vector<std::vector<float>> q = {{0.5f, 0.5f}, {1.0f, -0.0f}, {-0.25f, 1.25f}};
  std::vector<double> y = {1, 2, 3};
  try {
    fit_regression(q, y, params);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("histogram 2 has a negative bin"), std::string::npos) << e.what();
  }
}

TEST(Regression, BadInputThrows) {
  const std::vector<std::vector<float>> q = {{0.5f, 0.5f}, {1.0f, 0.0f}};
  const std::vector<double> y = {1.0, 2.0};
  EXPECT_THROW(fit_regression({}, {}, {}), Error);
  EXPECT_THROW(fit_regression(q, std::vector<double>{1.0}, {}), Error);
  EXPECT_THROW(fit_regression(q, y, {-1.0}), Error);
  EXPECT_THROW(fit_regression(q, std::vector<double>{1.0, std::nan("")}, {}), Error);
  const std::vector<std::vector<float>> ragged = {{0.5f, 0.5f}, {1.0f}};
  EXPECT_THROW(fit_regression(ragged, y, {}), Error);
  const LinearRegression m = fit_regression(q, y, {});
  EXPECT_THROW(m.predict(std::vector<float>{1.0f}), Error);
  EXPECT_THROW(RecursiveLeastSquares(0), Error);
  EXPECT_THROW(RecursiveLeastSquares(2, 0.0), Error);
  EXPECT_THROW(RecursiveLeastSquares(2, 1.5), Error);
  EXPECT_THROW(RecursiveLeastSquares(2, 1.0, 0.0), Error);
  RecursiveLeastSquares rls(2);
  EXPECT_THROW(rls.update(std::vector<float>{1.0f}, 1.0), Error);
}

TEST(Regression, NrmseHandComputed) {
  // errors 0, -1, -2: RMSE = sqrt(5/3); truth range 5 - 1 = 4.
  const std::vector<double> predicted = {1.0, 2.0, 3.0};
  const std::vector<double> truth = {1.0, 3.0, 5.0};
  EXPECT_NEAR(nrmse(predicted, truth), std::sqrt(5.0 / 3.0) / 4.0, 1e-15);
  EXPECT_EQ(nrmse(truth, truth), 0.0);
  // Range from the truth only: predictions far outside it do not change the denominator.
  const std::vector<double> wild = {11.0, 3.0, 5.0};
  EXPECT_NEAR(nrmse(wild, truth), std::sqrt(100.0 / 3.0) / 4.0, 1e-14);
  const std::vector<double> flat = {2.0, 2.0};
  const std::vector<double> p2 = {2.0, 3.0};
  EXPECT_EQ(nrmse(p2, flat), std::numeric_limits<double>::infinity());
  EXPECT_THROW(nrmse({}, {}), Error);
  EXPECT_THROW(nrmse(p2, truth), Error);
}

}  // namespace
}  // namespace landsight
