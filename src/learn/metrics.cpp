// Evaluation metrics; see landsight/metrics.h for the contracts.
#include "landsight/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_finite(std::span<const double> values, const char* who, const char* what) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw Error(std::string(who) + ": " + what + " " + std::to_string(i) + " is not finite");
}

void check_pairs(std::size_t a, std::size_t b, const char* who, const char* what_a,
                 const char* what_b) {
  if (a != b)
    throw Error(std::string(who) + ": " + std::to_string(a) + " " + what_a + " but " +
                std::to_string(b) + " " + what_b + " (must be equal)");
}

// Validates scores/labels for the ranking metrics and returns (positives, negatives).
std::pair<long, long> check_ranking(std::span<const double> scores,
                                    const std::vector<bool>& positive, const char* who) {
  check_pairs(scores.size(), positive.size(), who, "scores", "labels");
  check_finite(scores, who, "score");
  const long p = static_cast<long>(std::count(positive.begin(), positive.end(), true));
  const long n = static_cast<long>(positive.size()) - p;
  if (p == 0 || n == 0)
    throw Error(std::string(who) + ": needs at least one positive and one negative sample; got " +
                std::to_string(p) + " positive and " + std::to_string(n) + " negative");
  return {p, n};
}

std::vector<std::size_t> order_by_score(std::span<const double> scores, bool descending) {
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Index as the second key only makes the permutation reproducible; results never depend on
  // the order within a tie group.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (scores[a] != scores[b]) return descending ? scores[a] > scores[b] : scores[a] < scores[b];
    return a < b;
  });
  return order;
}

double mean_of(std::span<const double> v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

std::vector<RocPoint> roc_curve(std::span<const double> scores, const std::vector<bool>& positive) {
  const auto [p, n] = check_ranking(scores, positive, "roc_curve");
  const std::vector<std::size_t> order = order_by_score(scores, /*descending=*/true);
  std::vector<RocPoint> curve;
  curve.push_back({0.0, 0.0, std::numeric_limits<double>::infinity()});
  long tp = 0, fp = 0;
  std::size_t i = 0;
  while (i < order.size()) {
    const double s = scores[order[i]];
    for (; i < order.size() && scores[order[i]] == s; ++i) (positive[order[i]] ? tp : fp) += 1;
    curve.push_back({static_cast<double>(fp) / static_cast<double>(n),
                     static_cast<double>(tp) / static_cast<double>(p), s});
  }
  return curve;
}

double auc(std::span<const double> scores, const std::vector<bool>& positive) {
  const std::vector<RocPoint> curve = roc_curve(scores, positive);
  double area = 0.0;
  for (std::size_t k = 1; k < curve.size(); ++k)
    area += (curve[k].fpr - curve[k - 1].fpr) * (curve[k].tpr + curve[k - 1].tpr) * 0.5;
  return std::clamp(area, 0.0, 1.0);
}

double auc_mann_whitney(std::span<const double> scores, const std::vector<bool>& positive) {
  const auto [p, n] = check_ranking(scores, positive, "auc_mann_whitney");
  const std::vector<std::size_t> order = order_by_score(scores, /*descending=*/false);
  // Sum of the positives' 1-based mid-ranks: a tie group spanning ranks a..b gives each member
  // (a + b) / 2, which is what counts a tied (positive, negative) pair as 1/2.
  double rank_sum = 0.0;
  std::size_t i = 0;
  while (i < order.size()) {
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) ++j;
    const double mid_rank = (static_cast<double>(i + 1) + static_cast<double>(j)) * 0.5;
    for (std::size_t k = i; k < j; ++k)
      if (positive[order[k]]) rank_sum += mid_rank;
    i = j;
  }
  const double u = rank_sum - static_cast<double>(p) * static_cast<double>(p + 1) * 0.5;
  return u / (static_cast<double>(p) * static_cast<double>(n));
}

double Confusion::tp_rate() const {
  return positives() == 0 ? kNaN : static_cast<double>(tp) / static_cast<double>(positives());
}
double Confusion::fp_rate() const {
  return negatives() == 0 ? kNaN : static_cast<double>(fp) / static_cast<double>(negatives());
}
double Confusion::error() const {
  return total() == 0 ? kNaN : static_cast<double>(fp + fn) / static_cast<double>(total());
}

Confusion confusion_at(std::span<const double> scores, const std::vector<bool>& positive,
                       double threshold) {
  check_pairs(scores.size(), positive.size(), "confusion_at", "scores", "labels");
  check_finite(scores, "confusion_at", "score");
  require(!std::isnan(threshold), "confusion_at: threshold is NaN");
  std::vector<bool> predicted(scores.size());
  for (std::size_t i = 0; i < scores.size(); ++i) predicted[i] = scores[i] > threshold;
  return confusion(predicted, positive);
}

double rate_matching_threshold(std::span<const double> scores, const std::vector<bool>& positive) {
  // m negatives, 1 <= m < size: check_ranking requires both classes.
  const auto m = static_cast<std::size_t>(check_ranking(scores, positive, "rate_matching_threshold").second);
  std::vector<double> sorted(scores.begin(), scores.end());
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted[m - 1], hi = sorted[m];
  return lo + (hi - lo) / 2.0;
}

Confusion confusion(const std::vector<bool>& predicted, const std::vector<bool>& positive) {
  check_pairs(predicted.size(), positive.size(), "confusion", "predictions", "labels");
  Confusion c;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    if (positive[i])
      (predicted[i] ? c.tp : c.fn) += 1;
    else
      (predicted[i] ? c.fp : c.tn) += 1;
  }
  return c;
}

double pearson(std::span<const double> x, std::span<const double> y) {
  check_pairs(x.size(), y.size(), "pearson", "x values", "y values");
  require(x.size() >= 2, "pearson: needs at least 2 pairs, got " + std::to_string(x.size()));
  check_finite(x, "pearson", "x");
  check_finite(y, "pearson", "y");
  // Centred sums (two passes): no cancellation for data far from 0.
  const double mx = mean_of(x), my = mean_of(y);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    sxy += dx * dy;
    sxx += dx * dx;
    syy += dy * dy;
  }
  if (sxx == 0.0 || syy == 0.0) return kNaN;
  return std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
}

LinearGain gain_through_origin(std::span<const double> x, std::span<const double> y) {
  check_pairs(x.size(), y.size(), "gain_through_origin", "x values", "y values");
  require(!x.empty(), "gain_through_origin: no pairs (need at least 1)");
  check_finite(x, "gain_through_origin", "x");
  check_finite(y, "gain_through_origin", "y");
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += x[i] * y[i];
    sxx += x[i] * x[i];
  }
  require(sxx > 0.0, "gain_through_origin: every x is 0 (the gain is undefined)");
  return {sxy / sxx, 0.0};
}

LinearGain gain_with_intercept(std::span<const double> x, std::span<const double> y) {
  check_pairs(x.size(), y.size(), "gain_with_intercept", "x values", "y values");
  require(x.size() >= 2,
          "gain_with_intercept: needs at least 2 pairs, got " + std::to_string(x.size()));
  check_finite(x, "gain_with_intercept", "x");
  check_finite(y, "gain_with_intercept", "y");
  const double mx = mean_of(x), my = mean_of(y);
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  require(sxx > 0.0, "gain_with_intercept: x is constant (the slope is undefined)");
  const double slope = sxy / sxx;
  return {slope, my - slope * mx};
}

}  // namespace landsight
