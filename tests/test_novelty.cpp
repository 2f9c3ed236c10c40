// The novelty score (landsight/novelty.h) against analytic answers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "landsight/error.h"
#include "landsight/naive_bayes.h"
#include "landsight/novelty.h"

namespace landsight {
namespace {

// Histograms mu + s * (+-e_i), i = 0..m-1, the 2m points repeated `copies` times (4 per
// calibration block: one full star in every stretch the calibration holds out). Their mean is mu and their covariance (s^2 / m) I exactly, so with any
// shrinkage (the diagonal is already uniform) the precision is (m / s^2) I: the squared distance
// of q = mu + t e_j is m t^2 / s^2, every held-out training point lies at sqrt(m), and the
// score of mu + t e_j is |t| / s.
std::vector<std::vector<float>> star_histograms(const std::vector<double>& mu, double s, int copies) {
  std::vector<std::vector<float>> out;
  const std::size_t m = mu.size();
  for (int b = 0; b < copies; ++b) {
    for (std::size_t i = 0; i < m; ++i) {
      for (double sign : {-1.0, 1.0}) {
        std::vector<float> q(m);
        for (std::size_t k = 0; k < m; ++k) {
          q[k] = static_cast<float>(mu[k] + (k == i ? sign * s : 0.0));
        }
        out.push_back(q);
      }
    }
  }
  return out;
}

std::vector<float> as_float(const std::vector<double>& z) {
  std::vector<float> q;
  for (double v : z) q.push_back(static_cast<float>(v));
  return q;
}

TEST(Novelty, StarOfPointsHasTheAnalyticDistance) {
  const std::vector<double> mu = {0.5, 0.4, 0.3, 0.6};
  const double s = 0.05;
  for (double shrinkage : {0.0, 0.1, 0.7}) {
    NoveltyParams p;
    p.shrinkage = shrinkage;
    const NoveltyModel nm = NoveltyModel::fit(star_histograms(mu, s, 4 * p.calibration_blocks), p);
    ASSERT_EQ(nm.features(), 4);
    EXPECT_EQ(nm.samples(), 8 * 4 * p.calibration_blocks);
    // float storage of q limits the agreement to ~1e-6 relative.
    EXPECT_NEAR(nm.reference_distance(), 2.0, 1e-4);  // sqrt(m)
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(nm.mean()[i], mu[i], 1e-6);
    for (double t : {0.0, 0.02, 0.05, 0.15}) {
      std::vector<double> z = mu;
      z[2] += t;
      EXPECT_NEAR(nm.distance2(as_float(z)), 4.0 * t * t / (s * s), 1e-3 + 1e-4 * t * t / (s * s))
          << "shrinkage " << shrinkage << " t " << t;
      EXPECT_NEAR(nm.score(as_float(z)), t / s, 1e-3) << "shrinkage " << shrinkage << " t " << t;
    }
    // A direction off every axis: mu + (a, a, 0, 0): distance^2 = m (2 a^2) / s^2.
    std::vector<double> z = mu;
    z[0] += 0.03;
    z[1] -= 0.03;
    EXPECT_NEAR(nm.distance2(as_float(z)), 4.0 * 2 * 0.03 * 0.03 / (s * s), 2e-3);
  }
}

TEST(Novelty, ScaleOfTheTrainingSpreadCancels) {
  // The same star at 10x the spread, probed 10x further: the same score.
  const std::vector<double> mu = {0.5, 0.5, 0.5};
  const NoveltyModel a = NoveltyModel::fit(star_histograms(mu, 0.01, 20));
  const NoveltyModel b = NoveltyModel::fit(star_histograms(mu, 0.1, 20));
  EXPECT_NEAR(a.score(as_float({0.53, 0.5, 0.5})), 3.0, 1e-3);
  EXPECT_NEAR(b.score(as_float({0.8, 0.5, 0.5})), 3.0, 1e-3);
}

TEST(Novelty, GaussianReferenceIsTheChiQuantile) {
  // q ~ N(mu, sigma^2 I) in m = 4 dimensions, no shrinkage: the squared Mahalanobis
  // distance of a held-out sample is chi^2 with 4 degrees of freedom (up to the estimation of
  // the mean and covariance from 8000 samples per fit), whose 0.95 quantile is 9.4877: the
  // reference distance is sqrt(9.4877) = 3.0802.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  std::vector<std::vector<float>> h;
  for (int i = 0; i < 10000; ++i) {
    std::vector<double> z = {0.5 + 0.02 * n01(rng), 0.4 + 0.02 * n01(rng), 0.3 + 0.02 * n01(rng),
                             0.6 + 0.02 * n01(rng)};
    h.push_back(as_float(z));
  }
  NoveltyParams p;
  p.shrinkage = 0.0;
  const NoveltyModel nm = NoveltyModel::fit(h, p);
  EXPECT_NEAR(nm.reference_distance(), 3.0802, 0.05);
  p.reference_quantile = 0.5;  // chi^2_4 median 3.3567: sqrt 1.8321
  EXPECT_NEAR(NoveltyModel::fit(h, p).reference_distance(), 1.8321, 0.04);
}

TEST(Novelty, UnfamiliarHistogramsScoreHighWhereTheEntropyFalls) {
  // Two classes of 4-bin histograms (bins 0-1 vs bins 2-3 slightly heavier) and a histogram of
  // another "environment" concentrated in bin 0: far from both classes, so the Naive Bayes
  // posterior saturates (entropy ~0) while the novelty is many times the reference.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  std::vector<std::vector<float>> h;
  std::vector<bool> obstacle;
  for (int i = 0; i < 400; ++i) {
    const bool c = i % 2 == 0;
    std::vector<float> q(4);
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      const double base = (k < 2) == c ? 0.3 : 0.2;
      q[k] = static_cast<float>(std::max(0.01, base + 0.02 * n01(rng)));
      sum += q[k];
    }
    for (float& v : q) v = static_cast<float>(v / sum);
    h.push_back(q);
    obstacle.push_back(c);
  }
  const NaiveBayes nb = NaiveBayes::train(h, obstacle);
  const NoveltyModel nm = NoveltyModel::fit(h);
  const std::vector<float> other = {0.85f, 0.05f, 0.05f, 0.05f};
  EXPECT_LT(entropy(nb.posterior(other)), 0.01);
  EXPECT_GT(nm.score(other), 5.0);
  // A training-like histogram: score near or under 1.
  EXPECT_LT(nm.score(h[5]), 1.5);
}

TEST(Novelty, RefusesBadInput) {
  const std::vector<double> mu = {0.5, 0.5};
  EXPECT_THROW(NoveltyModel::fit(std::vector<std::vector<float>>(9, std::vector<float>{0.5f, 0.5f})), Error);
  auto h = star_histograms(mu, 0.1, 5);
  h[3].push_back(0.1f);
  EXPECT_THROW(NoveltyModel::fit(h), Error);
  h = star_histograms(mu, 0.1, 5);
  h[2][1] = NAN;
  EXPECT_THROW(NoveltyModel::fit(h), Error);
  NoveltyParams p;
  p.calibration_blocks = 1;
  EXPECT_THROW(NoveltyModel::fit(star_histograms(mu, 0.1, 5), p), Error);
  p = NoveltyParams{};
  p.reference_quantile = 1.0;
  EXPECT_THROW(p.validate(), Error);
  p = NoveltyParams{};
  p.shrinkage = -0.1;
  EXPECT_THROW(p.validate(), Error);

  const NoveltyModel nm = NoveltyModel::fit(star_histograms(mu, 0.1, 5));
  EXPECT_THROW(nm.score(std::vector<float>{0.5f}), Error);
  EXPECT_THROW(nm.score(std::vector<float>{0.5f, INFINITY}), Error);
  // Identical training histograms: finite scores, tiny on the training point (rounding of the
  // mean), huge anywhere else.
  const NoveltyModel flat = NoveltyModel::fit(std::vector<std::vector<float>>(10, std::vector<float>{0.5f, 0.5f}));
  EXPECT_LT(flat.score(std::vector<float>{0.5f, 0.5f}), 10.0);
  const double away = flat.score(std::vector<float>{0.9f, 0.1f});
  EXPECT_TRUE(std::isfinite(away));
  EXPECT_GT(away, 1e6);

  // from_parameters checks what a file could get wrong.
  EXPECT_THROW(NoveltyModel::from_parameters({}, {}, 1, 0.95, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5}, {1, 2}, 1, 0.95, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5, 0.5}, {1, 0.2, 0.3, 1}, 1, 0.95, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5, 0.5}, {1, 0, 0, -1}, 1, 0.95, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5}, {1}, 0, 0.95, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5}, {1}, 1, 1.0, 10), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({0.5}, {1}, 1, 0.95, 0), Error);
  EXPECT_THROW(NoveltyModel::from_parameters({NAN}, {1}, 1, 0.95, 1), Error);
  const NoveltyModel ok = NoveltyModel::from_parameters({0.5}, {4}, 2, 0.9, 3);
  // d^2 = 4 * 0.2^2 = 0.16, d = 0.4, score 0.2.
  EXPECT_NEAR(ok.distance2(std::vector<float>{0.7f}), 0.16, 1e-6);
  EXPECT_NEAR(ok.score(std::vector<float>{0.7f}), 0.2, 1e-6);
}

}  // namespace
}  // namespace landsight
