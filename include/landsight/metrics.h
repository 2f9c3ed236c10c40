// The evaluation metrics the paper reports (METHOD.md "Evaluation"): ROC curve and AUC,
// TP / FP rates at a threshold, the Naive Bayes classification error (FP + FN) / n, Pearson
// correlation and least-squares gain. NRMSE (paper eq. 6) is in landsight/regression.h.
//
// Conventions: a score is "higher = more likely positive" (roughness eps*, eps-hat, or a
// posterior p(C1|q)); positive[i] = true means sample i is truly positive (obstacle, C1).
// Every function throws Error for mismatched sizes and for NaN / infinite inputs, naming which.
#pragma once

#include <span>
#include <vector>

namespace landsight {

struct RocPoint {
  double fpr = 0.0;        // false positive rate FP / N in [0, 1]
  double tpr = 0.0;        // true positive rate TP / P in [0, 1]
  double threshold = 0.0;  // samples with score >= threshold are called positive (+inf: none)
};

// The ROC curve: one point per distinct score, from (0, 0) (threshold +inf) to (1, 1)
// (threshold = the lowest score), thresholds strictly decreasing. Samples with equal scores are
// grouped: they cross the threshold together, so a tie makes one diagonal step, never a
// staircase whose shape would depend on the input order. Needs >= 1 positive and >= 1 negative
// (otherwise a rate is 0/0): throws Error.
std::vector<RocPoint> roc_curve(std::span<const double> scores, const std::vector<bool>& positive);

// Area under roc_curve by the trapezoidal rule, in [0, 1]: 1 = perfect ranking, 0 = inverted,
// 0.5 = chance (or all scores tied). Equals auc_mann_whitney up to rounding.
double auc(std::span<const double> scores, const std::vector<bool>& positive);

// U / (n1 * n0): the fraction of (positive, negative) pairs in which the positive scores higher,
// ties counted as 1/2 (computed from mid-ranks in O(n log n)). Same preconditions as roc_curve.
double auc_mann_whitney(std::span<const double> scores, const std::vector<bool>& positive);

struct Confusion {
  long tp = 0, fp = 0, tn = 0, fn = 0;
  long positives() const { return tp + fn; }
  long negatives() const { return fp + tn; }
  long total() const { return tp + fp + tn + fn; }
  double tp_rate() const;  // TP / (TP + FN); NaN when there are no positives
  double fp_rate() const;  // FP / (FP + TN); NaN when there are no negatives
  double error() const;    // (FP + FN) / n, the paper's Naive Bayes error; NaN when n = 0
  void add(const Confusion& other) {  // pools the counts
    tp += other.tp;
    fp += other.fp;
    tn += other.tn;
    fn += other.fn;
  }
};

// Called positive when score > threshold (strict, as the paper's "obstacle if eps* > threshold",
// eq. 9). Note roc_curve's points use score >= threshold; the two agree except for scores equal
// to the threshold.
Confusion confusion_at(std::span<const double> scores, const std::vector<bool>& positive,
                       double threshold);
// From decisions already made (e.g. NaiveBayes::is_obstacle per sample).
Confusion confusion(const std::vector<bool>& predicted, const std::vector<bool>& positive);

// The threshold t on `scores` for which "score > t" calls as many of these samples positive as
// are positive: with m negatives, the midpoint of the m-th and (m+1)-th lowest scores. A score
// that ranks well but spreads less than the quantity that labelled the samples (a regression's
// prediction, pulled towards the mean) then flags its share of samples, where the labelling
// threshold itself would flag almost all or almost none. Scores tied across the cut stay together
// below it (fewer are called positive). Same preconditions as roc_curve.
double rate_matching_threshold(std::span<const double> scores, const std::vector<bool>& positive);

// Pearson correlation of x and y, in [-1, 1]. Needs >= 2 pairs (throws Error otherwise);
// NaN when x or y is constant (no variance: correlation undefined).
double pearson(std::span<const double> x, std::span<const double> y);

struct LinearGain {
  double slope = 0.0;
  double intercept = 0.0;  // 0 for the fit through the origin
};
// Least-squares gain g minimising sum (y - g x)^2: g = sum(x y) / sum(x^2), intercept 0.
// Throws Error for no pairs or when every x is 0.
LinearGain gain_through_origin(std::span<const double> x, std::span<const double> y);
// Ordinary least-squares line y ~ slope * x + intercept. Throws Error for fewer than 2 pairs or
// when x is constant (slope undefined).
LinearGain gain_with_intercept(std::span<const double> x, std::span<const double> y);

}  // namespace landsight
