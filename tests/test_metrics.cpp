// ROC / AUC, rates, correlation and gains on hand-built inputs with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/metrics.h"

namespace landsight {
namespace {

TEST(Metrics, AucPerfectInvertedTied) {
  const std::vector<double> scores = {0.1, 0.2, 0.3, 0.7, 0.8, 0.9};
  const std::vector<bool> perfect = {false, false, false, true, true, true};
  const std::vector<bool> inverted = {true, true, true, false, false, false};
  EXPECT_DOUBLE_EQ(auc(scores, perfect), 1.0);
  EXPECT_DOUBLE_EQ(auc(scores, inverted), 0.0);
  EXPECT_DOUBLE_EQ(auc_mann_whitney(scores, perfect), 1.0);
  EXPECT_DOUBLE_EQ(auc_mann_whitney(scores, inverted), 0.0);
  const std::vector<double> tied(6, 4.2);
  EXPECT_DOUBLE_EQ(auc(tied, perfect), 0.5);
  EXPECT_DOUBLE_EQ(auc_mann_whitney(tied, perfect), 0.5);
  // All tied: the curve is one diagonal step, not a staircase.
  const auto curve = roc_curve(tied, perfect);
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_EQ(curve[1].fpr, 1.0);
  EXPECT_EQ(curve[1].tpr, 1.0);
  EXPECT_EQ(curve[1].threshold, 4.2);
}

TEST(Metrics, RocHandComputed) {
  // Positives 0.9, 0.8, 0.3; negatives 0.8, 0.5. Pairs won: 0.9 beats both (2), 0.8 ties one and
  // beats one (1.5), 0.3 none: U = 3.5 of 6.
  const std::vector<double> scores = {0.9, 0.8, 0.8, 0.5, 0.3};
  const std::vector<bool> positive = {true, true, false, false, true};
  const auto curve = roc_curve(scores, positive);
  ASSERT_EQ(curve.size(), 5u);
  const double expected[5][3] = {{0.0, 0.0, std::numeric_limits<double>::infinity()},
                                 {0.0, 1.0 / 3, 0.9},
                                 {0.5, 2.0 / 3, 0.8},
                                 {1.0, 2.0 / 3, 0.5},
                                 {1.0, 1.0, 0.3}};
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_NEAR(curve[k].fpr, expected[k][0], 1e-15) << k;
    EXPECT_NEAR(curve[k].tpr, expected[k][1], 1e-15) << k;
    EXPECT_EQ(curve[k].threshold, expected[k][2]) << k;
  }
  EXPECT_NEAR(auc(scores, positive), 3.5 / 6, 1e-15);
  EXPECT_NEAR(auc_mann_whitney(scores, positive), 3.5 / 6, 1e-15);

  // Input order does not matter, ties included.
  const std::vector<double> shuffled = {0.8, 0.3, 0.9, 0.5, 0.8};
  const std::vector<bool> shuffled_positive = {false, true, true, false, true};
  const auto curve2 = roc_curve(shuffled, shuffled_positive);
  ASSERT_EQ(curve2.size(), curve.size());
  for (std::size_t k = 0; k < curve.size(); ++k) {
    EXPECT_EQ(curve2[k].fpr, curve[k].fpr);
    EXPECT_EQ(curve2[k].tpr, curve[k].tpr);
  }
}

TEST(Metrics, AucEqualsMannWhitneyOnRandomTiedData) {
  Rng rng(31);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 5 + static_cast<int>(rng.below(300));
    std::vector<double> scores;
    std::vector<bool> positive;
    for (int i = 0; i < n; ++i) {
      const bool p = rng.uniform() < 0.3;
      // Few distinct values: lots of ties; positives shifted up a little.
      scores.push_back(std::floor(8.0 * rng.uniform() + (p ? 2.0 : 0.0)));
      positive.push_back(p);
    }
    if (std::count(positive.begin(), positive.end(), true) == 0) positive[0] = true;
    if (std::count(positive.begin(), positive.end(), false) == 0) positive[0] = false;
    // Brute-force pair count as the third opinion.
    double u = 0.0, pairs = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!positive[static_cast<std::size_t>(i)]) continue;
      for (int j = 0; j < n; ++j) {
        if (positive[static_cast<std::size_t>(j)]) continue;
        pairs += 1.0;
        const double si = scores[static_cast<std::size_t>(i)],
                     sj = scores[static_cast<std::size_t>(j)];
        u += si > sj ? 1.0 : (si == sj ? 0.5 : 0.0);
      }
    }
    const double a = auc(scores, positive);
    const double mw = auc_mann_whitney(scores, positive);
    worst = std::max({worst, std::abs(a - mw), std::abs(mw - u / pairs)});
    EXPECT_NEAR(a, u / pairs, 1e-12);
    EXPECT_NEAR(mw, u / pairs, 1e-12);
  }
  std::printf("  worst |trapezoid - Mann-Whitney - brute force|: %.3g\n", worst);
}

TEST(Metrics, RocNeedsBothClassesAndFiniteScores) {
  const std::vector<double> s = {1.0, 2.0};
  EXPECT_THROW(roc_curve(s, {true, true}), Error);
  EXPECT_THROW(auc(s, {false, false}), Error);
  EXPECT_THROW(auc_mann_whitney(s, {true}), Error);
  EXPECT_THROW(auc(std::vector<double>{1.0, std::nan("")}, {true, false}), Error);
}

TEST(Metrics, RatesAndNaiveBayesErrorAtThreshold) {
  const std::vector<double> scores = {1.0, 2.0, 3.0, 4.0, 5.0};
  const std::vector<bool> positive = {false, true, false, true, true};
  // Strictly above 2: {3, 4, 5} called positive.
  const Confusion c = confusion_at(scores, positive, 2.0);
  EXPECT_EQ(c.tp, 2);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.tn, 1);
  EXPECT_EQ(c.fn, 1);
  EXPECT_DOUBLE_EQ(c.tp_rate(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(c.fp_rate(), 0.5);
  EXPECT_DOUBLE_EQ(c.error(), 2.0 / 5);
  // The same from decisions.
  const Confusion d = confusion({false, false, true, true, true}, positive);
  EXPECT_EQ(d.tp, c.tp);
  EXPECT_EQ(d.fp, c.fp);
  EXPECT_EQ(d.tn, c.tn);
  EXPECT_EQ(d.fn, c.fn);
  // No positives: TP rate undefined, FP rate still meaningful.
  const Confusion none = confusion_at(scores, std::vector<bool>(5, false), 2.5);
  EXPECT_TRUE(std::isnan(none.tp_rate()));
  EXPECT_DOUBLE_EQ(none.fp_rate(), 3.0 / 5);
  EXPECT_DOUBLE_EQ(none.error(), 3.0 / 5);
  EXPECT_TRUE(std::isnan(Confusion{}.error()));
  EXPECT_THROW(confusion_at(scores, {true}, 1.0), Error);
  EXPECT_THROW(confusion({true}, {true, false}), Error);
}

TEST(Metrics, RateMatchingThresholdHandComputed) {
  // 2 negatives of 4: halfway between the 2nd and 3rd lowest scores, whatever the labels' order.
  EXPECT_DOUBLE_EQ(rate_matching_threshold(std::vector<double>{1, 4, 2, 5}, {false, true, false, true}), 3.0);
  EXPECT_DOUBLE_EQ(rate_matching_threshold(std::vector<double>{1, 4, 2, 5}, {true, false, false, true}), 3.0);
  // A compressed score: labels eps* > 1 on eps* = 0.2 0.5 0.9 1.2 2.0 3.0 (3 positive); its
  // estimate 0.8 + 0.05 eps* is never above 1, so "estimate > 1" would call none positive.
  const std::vector<double> eps = {0.2, 0.5, 0.9, 1.2, 2.0, 3.0};
  std::vector<double> hat;
  std::vector<bool> label;
  for (double e : eps) hat.push_back(0.8 + 0.05 * e), label.push_back(e > 1.0);
  const double t = rate_matching_threshold(hat, label);
  EXPECT_NEAR(t, (0.845 + 0.86) / 2, 1e-12);  // between the 3rd and 4th lowest
  const Confusion c = confusion_at(hat, label, t);
  EXPECT_EQ(c.tp, 3);  // as many called positive as are positive: here exactly those
  EXPECT_EQ(c.fp, 0);
  EXPECT_EQ(confusion_at(hat, label, 1.0).tp + confusion_at(hat, label, 1.0).fp, 0);
  // Ties across the cut stay below it: 1 negative, scores {2, 2, 3}: t = 2, and only 3 is above.
  EXPECT_DOUBLE_EQ(rate_matching_threshold(std::vector<double>{2, 2, 3}, {false, true, true}), 2.0);
  EXPECT_THROW(rate_matching_threshold(std::vector<double>{1, 2}, {true, true}), Error);
  EXPECT_THROW(rate_matching_threshold(std::vector<double>{1, std::nan("")}, {true, false}), Error);
}

TEST(Metrics, PearsonHandComputed) {
  const std::vector<double> x = {1.0, 2.0, 3.0, 4.0};
  const std::vector<double> y = {2.0, 4.0, 6.0, 8.0};
  const std::vector<double> r = {8.0, 6.0, 4.0, 2.0};
  EXPECT_NEAR(pearson(x, y), 1.0, 1e-15);
  EXPECT_NEAR(pearson(x, r), -1.0, 1e-15);
  // dx = (-1, 0, 1), dy = (-1, 1, 0): sxy = 1, sxx = syy = 2.
  EXPECT_NEAR(pearson(std::vector<double>{1, 2, 3}, std::vector<double>{1, 3, 2}), 0.5, 1e-15);
  // Far from zero: centred sums, no cancellation.
  EXPECT_NEAR(pearson(std::vector<double>{1e9 + 1, 1e9 + 2, 1e9 + 3}, std::vector<double>{1, 3, 2}),
              0.5, 1e-9);
  EXPECT_TRUE(std::isnan(pearson(x, std::vector<double>(4, 3.0))));
  EXPECT_THROW(pearson(std::vector<double>{1.0}, std::vector<double>{1.0}), Error);
  EXPECT_THROW(pearson(x, std::span<const double>(y).subspan(0, 3)), Error);
}

TEST(Metrics, GainsHandComputed) {
  const std::vector<double> x = {1.0, 2.0, 3.0};
  const std::vector<double> y = {2.0, 4.0, 7.0};
  // Through the origin: sum xy / sum xx = 31 / 14.
  const LinearGain g0 = gain_through_origin(x, y);
  EXPECT_NEAR(g0.slope, 31.0 / 14, 1e-15);
  EXPECT_EQ(g0.intercept, 0.0);
  // With intercept: slope = 5 / 2, intercept = 13/3 - 2 * 5/2 = -2/3.
  const LinearGain g1 = gain_with_intercept(x, y);
  EXPECT_NEAR(g1.slope, 2.5, 1e-14);
  EXPECT_NEAR(g1.intercept, -2.0 / 3, 1e-14);
  EXPECT_THROW(gain_through_origin(std::vector<double>{0.0, 0.0}, std::vector<double>{1.0, 2.0}),
               Error);
  EXPECT_THROW(gain_with_intercept(std::vector<double>{2.0, 2.0}, std::vector<double>{1.0, 2.0}),
               Error);
  EXPECT_THROW(gain_with_intercept(std::vector<double>{2.0}, std::vector<double>{1.0}), Error);
  EXPECT_THROW(gain_through_origin({}, {}), Error);
}

}  // namespace
}  // namespace landsight
