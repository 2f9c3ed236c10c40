// Naive Bayes (both densities: the paper's per-feature histograms and Gaussians) and the posterior
// entropy (METHOD.md stage 10) against known answers.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/naive_bayes.h"

namespace landsight {
namespace {

constexpr int kBins = 30;

NaiveBayesParams gaussian() {
  NaiveBayesParams p;
  p.density = NaiveBayesDensity::gaussian;
  return p;
}
NaiveBayesParams gaussian_floor(double fraction, double min_variance) {
  NaiveBayesParams p = gaussian();
  p.variance_floor_fraction = fraction;
  p.min_variance = min_variance;
  return p;
}

// Dirichlet(1) over the bins in [lo, hi), plus `leak` spread uniformly over all bins.
std::vector<float> concentrated_histogram(Rng& rng, int lo, int hi, double leak) {
  std::vector<double> e(kBins, 0.0);
  double sum = 0.0;
  for (int i = lo; i < hi; ++i) {
    e[static_cast<std::size_t>(i)] = -std::log(1.0 - rng.uniform());
    sum += e[static_cast<std::size_t>(i)];
  }
  std::vector<float> q(kBins);
  for (int i = 0; i < kBins; ++i)
    q[static_cast<std::size_t>(i)] =
        static_cast<float>((1.0 - leak) * e[static_cast<std::size_t>(i)] / sum + leak / kBins);
  return q;
}

// rows histograms: every `every`-th one C1 (concentrated on bins [lo1, hi1)), the rest C2 (on
// [lo2, hi2)), drawn in row order from rng.
struct TwoClasses {
  std::vector<std::vector<float>> q;
  std::vector<bool> obstacle;
};
TwoClasses two_classes(Rng& rng, int rows, int every, int lo1, int hi1, int lo2, int hi2, double leak) {
  TwoClasses t;
  for (int r = 0; r < rows; ++r) {
    const bool c1 = r % every == 0;
    t.q.push_back(c1 ? concentrated_histogram(rng, lo1, hi1, leak) : concentrated_histogram(rng, lo2, hi2, leak));
    t.obstacle.push_back(c1);
  }
  return t;
}

void expect_separable_classes_confident(const NaiveBayesParams& params) {
  Rng rng(21);
  const TwoClasses d = two_classes(rng, 200, 3, 0, 15, 15, 30, 0.05);  // unequal priors: 1/3 obstacle
  const NaiveBayes nb = NaiveBayes::train(d.q, d.obstacle, params);
  EXPECT_EQ(nb.features(), kBins);
  EXPECT_EQ(nb.density(), params.density);
  EXPECT_EQ(nb.count(0), 67);
  EXPECT_EQ(nb.count(1), 133);
  EXPECT_NEAR(nb.prior(0), 67.0 / 200.0, 1e-15);
  EXPECT_NEAR(nb.prior(1), 133.0 / 200.0, 1e-15);

  double worst_p = 1.0, worst_h = 0.0;
  for (int t = 0; t < 200; ++t) {
    const bool c1 = t % 2 == 0;
    const auto h =
        c1 ? concentrated_histogram(rng, 0, 15, 0.05) : concentrated_histogram(rng, 15, 30, 0.05);
    const double p = nb.posterior(h);
    const double p_right = c1 ? p : 1.0 - p;
    worst_p = std::min(worst_p, p_right);
    worst_h = std::max(worst_h, entropy(p));
    EXPECT_EQ(nb.is_obstacle(h), c1);
  }
  std::printf("  worst posterior of the right class %.6f, worst entropy %.3g\n", worst_p, worst_h);
  EXPECT_GT(worst_p, 0.99);
  EXPECT_LT(worst_h, 0.1);
}

TEST(NaiveBayes, SeparableClassesAreConfident) {
  expect_separable_classes_confident(NaiveBayesParams{});  // histogram densities
  expect_separable_classes_confident(gaussian());
}

TEST(NaiveBayes, GaussianEntropyNearOneAtTheDecisionBoundary) {
  // Two bins, q = [a, 1 - a]; class C1 has a around 0.3, C2 the same offsets around 0.5, equal
  // counts: same variances, so the boundary is a = 0.4 exactly.
  std::vector<std::vector<float>> q;
  std::vector<bool> obstacle;
  const double offsets[] = {-0.1, -0.05, 0.0, 0.05, 0.1, -0.02, 0.02};
  for (double o : offsets) {
    for (int c = 0; c < 2; ++c) {
      const double a = (c == 0 ? 0.3 : 0.5) + o;
      q.push_back({static_cast<float>(a), static_cast<float>(1.0 - a)});
      obstacle.push_back(c == 0);
    }
  }
  const NaiveBayes nb = NaiveBayes::train(q, obstacle, gaussian());
  const double p_mid = nb.posterior(std::vector<float>{0.4f, 0.6f});
  std::printf("  posterior at the boundary %.6f, entropy %.6f\n", p_mid, entropy(p_mid));
  EXPECT_NEAR(p_mid, 0.5, 1e-3);
  EXPECT_GT(entropy(p_mid), 0.999);
  // Moving off the boundary lowers the entropy, monotonically on each side.
  double previous = entropy(p_mid);
  for (double a = 0.41; a < 0.6; a += 0.02) {
    const double h =
        entropy(nb.posterior(std::vector<float>{static_cast<float>(a), static_cast<float>(1 - a)}));
    EXPECT_LT(h, previous);
    previous = h;
  }
  EXPECT_LT(nb.posterior(std::vector<float>{0.45f, 0.55f}), 0.5);  // nearer C2's mean 0.5
  EXPECT_GT(nb.posterior(std::vector<float>{0.35f, 0.65f}), 0.5);

  // Fully overlapping classes (the same distribution, arbitrary labels): the posterior stays
  // near the prior, 0.5, on typical histograms: entropy near 1.
  Rng rng(22);
  std::vector<std::vector<float>> oq;
  std::vector<bool> ol;
  for (int r = 0; r < 4000; ++r) {
    oq.push_back(concentrated_histogram(rng, 0, kBins, 0.0));
    ol.push_back(r % 2 == 0);
  }
  const NaiveBayes onb = NaiveBayes::train(oq, ol, gaussian());
  double mean_h = 0.0;
  const int tests = 500;
  for (int t = 0; t < tests; ++t)
    mean_h += entropy(onb.posterior(concentrated_histogram(rng, 0, kBins, 0.0)));
  mean_h /= tests;
  std::printf("  overlapping classes: mean entropy %.4f\n", mean_h);
  EXPECT_GT(mean_h, 0.9);
}

TEST(NaiveBayes, GaussianPosteriorMatchesDirectFormulaWhereThatIsRepresentable) {
  std::vector<std::vector<float>> q = {
      {0.1f, 0.9f}, {0.3f, 0.7f}, {0.6f, 0.4f}, {0.8f, 0.2f}, {0.7f, 0.3f}};
  std::vector<bool> obstacle = {false, false, true, true, true};
  const NaiveBayesParams params = gaussian_floor(0.0, 1e-3);
  const NaiveBayes nb = NaiveBayes::train(q, obstacle, params);
  // Hand-computed statistics: C1 bin 0 {0.6, 0.8, 0.7}: mean 0.7, MLE var 0.02/3.
  EXPECT_NEAR(nb.mean(0)[0], 0.7, 1e-7);
  EXPECT_NEAR(nb.variance(0)[0], 0.02 / 3.0 + 1e-3, 1e-7);
  EXPECT_NEAR(nb.mean(1)[0], 0.2, 1e-7);
  EXPECT_NEAR(nb.variance(1)[0], 0.01 + 1e-3, 1e-7);
  EXPECT_NEAR(nb.prior(0), 0.6, 1e-15);

  auto density = [](double x, double mu, double var) {
    return std::exp(-(x - mu) * (x - mu) / (2 * var)) / std::sqrt(2 * std::numbers::pi * var);
  };
  const std::vector<float> x = {0.45f, 0.55f};
  double joint[2];
  for (int c = 0; c < 2; ++c) {
    joint[c] = nb.prior(c);
    for (int i = 0; i < 2; ++i)
      joint[c] *= density(x[static_cast<std::size_t>(i)], nb.mean(c)[static_cast<std::size_t>(i)],
                          nb.variance(c)[static_cast<std::size_t>(i)]);
  }
  EXPECT_NEAR(nb.posterior(x), joint[0] / (joint[0] + joint[1]), 1e-12);
  EXPECT_NEAR(nb.log_odds(x), std::log(joint[0] / joint[1]), 1e-9);
}

TEST(NaiveBayes, GaussianVarianceFloor) {
  // Bin 1 is constant (0) in C1 and varies in C2; bin 2 is 0 everywhere.
  std::vector<std::vector<float>> q = {
      {1.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, {0.5f, 0.5f, 0.0f}, {0.7f, 0.3f, 0.0f}};
  std::vector<bool> obstacle = {true, true, false, false};
  const NaiveBayesParams params = gaussian();  // defaults: 1e-2 of the overall variance + 1e-6
  const NaiveBayes nb = NaiveBayes::train(q, obstacle, params);
  // Bin 1 over all four rows: mean 0.2, var (0.04 + 0.04 + 0.09 + 0.01) / 4 = 0.045.
  EXPECT_NEAR(nb.variance(0)[1], 1e-2 * 0.045 + 1e-6, 1e-9);
  EXPECT_NEAR(nb.variance(1)[1], 0.01 + 1e-2 * 0.045 + 1e-6, 1e-8);
  EXPECT_NEAR(nb.variance(0)[2], 1e-6, 1e-12);
  EXPECT_NEAR(nb.variance(1)[2], 1e-6, 1e-12);
  EXPECT_THROW(NaiveBayes::train(q, obstacle, gaussian_floor(0.0, 0.0)), Error);
  EXPECT_THROW(NaiveBayes::train(q, obstacle, gaussian_floor(-1.0, 1e-6)), Error);
}

TEST(NaiveBayes, GaussianExtremeInputsGiveNoNaN) {
  Rng rng(23);
  // Bins 0..9 only: bins 10..29 have zero variance in both classes (floor only).
  const TwoClasses d = two_classes(rng, 60, 2, 0, 5, 5, 10, 0.0);
  const NaiveBayes nb = NaiveBayes::train(d.q, d.obstacle, gaussian());
  const float big = std::numeric_limits<float>::max();
  const float tiny = std::numeric_limits<float>::denorm_min();
  std::vector<std::vector<float>> inputs;
  inputs.push_back(std::vector<float>(kBins, 0.0f));
  inputs.push_back(std::vector<float>(kBins, 1.0f));
  inputs.push_back(std::vector<float>(kBins, big));
  inputs.push_back(std::vector<float>(kBins, -big));
  inputs.push_back(std::vector<float>(kBins, tiny));
  for (int b = 0; b < kBins; ++b) {
    std::vector<float> one_hot(kBins, 0.0f);
    one_hot[static_cast<std::size_t>(b)] = 1.0f;  // all mass in one bin: e.g. an unseen texton
    inputs.push_back(one_hot);
  }
  std::vector<float> mixed(kBins, 0.0f);
  mixed[0] = big;
  mixed[7] = -big;
  mixed[20] = 1e30f;
  inputs.push_back(mixed);
  for (const auto& in : inputs) {
    const double d = nb.log_odds(in);
    const double p = nb.posterior(in);
    EXPECT_FALSE(std::isnan(d));
    ASSERT_TRUE(std::isfinite(p));
    EXPECT_GE(p, 0.0);
    EXPECT_LE(p, 1.0);
    const double h = entropy(p);
    EXPECT_TRUE(std::isfinite(h));
    EXPECT_GE(h, 0.0);
    EXPECT_LE(h, 1.0);
  }
  // Certain far from the data, in the direction of the nearer class.
  std::vector<float> c1_like(kBins, 0.0f);
  c1_like[0] = 1.0f;
  EXPECT_GT(nb.posterior(c1_like), 0.999);
  std::vector<float> bad(kBins, 0.0f);
  bad[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(nb.posterior(bad), Error);
  EXPECT_THROW(nb.posterior(std::vector<float>(kBins - 1, 0.0f)), Error);
}

// The paper's classifier (PRTools naivebc): per feature, the training range cut into bins, add-one
// counts per class. Every number below is worked out by hand.
TEST(NaiveBayes, HistogramDensitiesByHand) {
  // Feature 0 spans [0, 1] (4 bins of 0.25, the low end in bin 1); feature 1 is constant.
  const std::vector<std::vector<float>> q = {
      {0.0f, 0.5f}, {0.4f, 0.5f}, {1.0f, 0.5f},  // C1: bins 0, 1, 3
      {0.2f, 0.5f}, {0.6f, 0.5f}};               // C2: bins 0, 2
  const std::vector<bool> obstacle = {true, true, true, false, false};
  NaiveBayesParams params;
  params.histogram_bins = 4;
  const NaiveBayes nb = NaiveBayes::train(q, obstacle, params);
  ASSERT_EQ(nb.density(), NaiveBayesDensity::histogram);
  EXPECT_EQ(nb.bins(), 4);
  EXPECT_EQ(nb.low()[0], 0.0);
  EXPECT_EQ(nb.width()[0], 1.0);
  EXPECT_EQ(nb.width()[1], 0.0);
  EXPECT_NEAR(nb.prior(0), 0.6, 1e-15);
  // (count + 1) / (n_c + bins): C1 (1, 1, 0, 1) + 1 over 7, C2 (1, 0, 1, 0) + 1 over 6.
  const double c1[] = {2.0 / 7, 2.0 / 7, 1.0 / 7, 2.0 / 7};
  const double c2[] = {2.0 / 6, 1.0 / 6, 2.0 / 6, 1.0 / 6};
  for (int b = 0; b < 4; ++b) {
    EXPECT_NEAR(nb.probability(0)[static_cast<std::size_t>(b)], c1[b], 1e-15) << "bin " << b;
    EXPECT_NEAR(nb.probability(1)[static_cast<std::size_t>(b)], c2[b], 1e-15) << "bin " << b;
  }
  // log odds = log(0.6 / 0.4) + log(p1(bin) / p2(bin)); feature 1 (constant) adds nothing.
  auto expected = [&](int bin) { return std::log(1.5 * c1[bin] / c2[bin]); };
  EXPECT_NEAR(nb.log_odds(std::vector<float>{0.3f, 0.9f}), expected(1), 1e-12);
  EXPECT_NEAR(nb.log_odds(std::vector<float>{0.25f, 0.0f}), expected(0), 1e-12);   // bin edge: lower bin
  EXPECT_NEAR(nb.log_odds(std::vector<float>{0.2501f, 0.5f}), expected(1), 1e-12);
  EXPECT_NEAR(nb.log_odds(std::vector<float>{0.0f, 0.5f}), expected(0), 1e-12);    // the range's low end
  EXPECT_NEAR(nb.log_odds(std::vector<float>{-5.0f, 0.5f}), expected(0), 1e-12);   // below: first bin
  EXPECT_NEAR(nb.log_odds(std::vector<float>{7.0f, 0.5f}), expected(3), 1e-12);    // above: last bin
  EXPECT_NEAR(nb.log_odds(std::vector<float>{0.55f, 0.5f}), expected(2), 1e-12);
  const double d = expected(2);
  EXPECT_NEAR(nb.posterior(std::vector<float>{0.55f, 0.5f}), 1.0 / (1.0 + std::exp(-d)), 1e-12);
  EXPECT_EQ(nb.is_obstacle(std::vector<float>{0.55f, 0.5f}), d > 0);
  EXPECT_TRUE(nb.mean(0).empty());
  // The constant feature's samples all count in its first bin: (3 + 1) / 7 and (2 + 1) / 6.
  EXPECT_NEAR(nb.probability(0)[4], 4.0 / 7, 1e-15);
  EXPECT_NEAR(nb.probability(1)[4], 3.0 / 6, 1e-15);
  // Rebuilt from its parameters (as a model file holds them), it gives the same log odds.
  const NaiveBayes again = NaiveBayes::from_histogram_parameters(
      {nb.prior(0), nb.prior(1)}, {nb.count(0), nb.count(1)}, nb.bins(), nb.low(), nb.width(),
      {nb.probability(0), nb.probability(1)});
  EXPECT_EQ(again.log_odds(std::vector<float>{0.55f, 0.3f}), nb.log_odds(std::vector<float>{0.55f, 0.3f}));
}

TEST(NaiveBayes, HistogramRebuildsFromItsParametersAndRefusesBadOnes) {
  Rng rng(24);
  const TwoClasses d = two_classes(rng, 120, 4, 0, 20, 10, 30, 0.1);
  const NaiveBayes nb = NaiveBayes::train(d.q, d.obstacle);
  const std::array<double, 2> prior = {nb.prior(0), nb.prior(1)};
  const std::array<long, 2> count = {nb.count(0), nb.count(1)};
  const std::array<std::vector<double>, 2> prob = {nb.probability(0), nb.probability(1)};
  const NaiveBayes again = NaiveBayes::from_histogram_parameters(prior, count, nb.bins(), nb.low(), nb.width(), prob);
  for (int t = 0; t < 50; ++t) {
    const auto h = concentrated_histogram(rng, 0, 30, 0.0);
    EXPECT_EQ(again.log_odds(h), nb.log_odds(h));
  }
  auto bad_prob = prob;
  bad_prob[0][3] += 0.01;  // a feature's bins no longer sum to 1
  EXPECT_THROW(NaiveBayes::from_histogram_parameters(prior, count, nb.bins(), nb.low(), nb.width(), bad_prob), Error);
  EXPECT_THROW(NaiveBayes::from_histogram_parameters(prior, count, 1, nb.low(), nb.width(), prob), Error);
  EXPECT_THROW(NaiveBayes::from_histogram_parameters({0.0, 1.0}, count, nb.bins(), nb.low(), nb.width(), prob), Error);
  std::vector<double> negative = nb.width();
  negative[2] = -1.0;
  EXPECT_THROW(NaiveBayes::from_histogram_parameters(prior, count, nb.bins(), nb.low(), negative, prob), Error);
  EXPECT_THROW(NaiveBayes::from_histogram_parameters(prior, count, nb.bins(), std::vector<double>(29, 0.0), nb.width(), prob), Error);
  NaiveBayesParams one_bin;
  one_bin.histogram_bins = 1;
  EXPECT_THROW(NaiveBayes::train(d.q, d.obstacle, one_bin), Error);
  EXPECT_EQ(parse_naive_bayes_density("gaussian"), NaiveBayesDensity::gaussian);
  EXPECT_EQ(parse_naive_bayes_density(to_string(NaiveBayesDensity::histogram)), NaiveBayesDensity::histogram);
  EXPECT_THROW(parse_naive_bayes_density("kernel"), Error);
}

TEST(NaiveBayes, HistogramExtremeInputsGiveNoNaN) {
  Rng rng(25);
  const TwoClasses d = two_classes(rng, 60, 2, 0, 5, 5, 10, 0.0);
  const NaiveBayes nb = NaiveBayes::train(d.q, d.obstacle);
  const float big = std::numeric_limits<float>::max();
  for (const auto& in : {std::vector<float>(kBins, 0.0f), std::vector<float>(kBins, big),
                         std::vector<float>(kBins, -big), std::vector<float>(kBins, 1.0f)}) {
    const double p = nb.posterior(in);
    ASSERT_TRUE(std::isfinite(p));
    EXPECT_GE(p, 0.0);
    EXPECT_LE(p, 1.0);
    EXPECT_TRUE(std::isfinite(entropy(p)));
  }
  std::vector<float> bad(kBins, 0.0f);
  bad[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(nb.posterior(bad), Error);
  EXPECT_THROW(nb.posterior(std::vector<float>(kBins - 1, 0.0f)), Error);
}

TEST(NaiveBayes, EntropyBoundsAndValues) {
  EXPECT_EQ(entropy(0.0), 0.0);
  EXPECT_EQ(entropy(1.0), 0.0);
  EXPECT_EQ(entropy(0.5), 1.0);
  EXPECT_NEAR(entropy(0.25), -(0.25 * std::log2(0.25) + 0.75 * std::log2(0.75)), 1e-15);
  EXPECT_NEAR(entropy(0.25), 0.8112781244591328, 1e-15);
  EXPECT_EQ(entropy(-0.5), 0.0);  // clamped
  EXPECT_EQ(entropy(1.5), 0.0);
  EXPECT_THROW(entropy(std::nan("")), Error);
  Rng rng(24);
  for (int t = 0; t < 10000; ++t) {
    // Uniform, and log-uniform towards both ends.
    const double u = rng.uniform();
    const double e = std::pow(10.0, -300.0 * rng.uniform());
    for (double p : {u, e, 1.0 - e}) {
      const double h = entropy(p);
      ASSERT_TRUE(std::isfinite(h)) << p;
      ASSERT_GE(h, 0.0) << p;
      ASSERT_LE(h, 1.0) << p;
    }
    EXPECT_NEAR(entropy(u), entropy(1.0 - u), 1e-9);
  }
  EXPECT_GT(entropy(1e-300), 0.0);
  EXPECT_LT(entropy(1e-300), 1e-296);
}

TEST(NaiveBayes, TrainingNeedsBothClasses) {
  const std::vector<std::vector<float>> q = {{0.5f, 0.5f}, {0.2f, 0.8f}};
  EXPECT_THROW(NaiveBayes::train(q, {true, true}), Error);
  EXPECT_THROW(NaiveBayes::train(q, {false, false}), Error);
  EXPECT_THROW(NaiveBayes::train(q, {true}), Error);
  EXPECT_THROW(NaiveBayes::train({}, {}), Error);
  try {
    NaiveBayes::train(q, {false, false});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("both classes"), std::string::npos) << e.what();
  }
  // Paper eq. 9 labelling: strictly above the threshold is an obstacle.
  const std::vector<double> roughness = {1.0, 2.0};
  EXPECT_THROW(NaiveBayes::train_thresholded(q, roughness, 2.0), Error);  // none above 2
  const NaiveBayes nb = NaiveBayes::train_thresholded(q, roughness, 1.5);
  EXPECT_EQ(nb.count(0), 1);
  // The row with roughness 2 is C1: its feature 0, 0.2, is the range's low end (bin 1 of 10),
  // (1 + 1) / (1 + 10).
  EXPECT_NEAR(nb.probability(0)[0], 2.0 / 11.0, 1e-15);
  EXPECT_THROW(nb.prior(2), Error);
}

}  // namespace
}  // namespace landsight
