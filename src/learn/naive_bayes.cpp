// Two-class Naive Bayes (histogram or Gaussian densities); see landsight/naive_bayes.h for the contract.
//
// Why log space: with 30 bins and variances near the 1e-6 floor, one class's likelihood can be
// exp(-1e5) or smaller, far below the smallest double; products of densities underflow to 0/0.
// The posterior only needs the difference d = log joint(C1) - log joint(C2), from which
// p(C1|q) = 1 / (1 + exp(-d)) is evaluated in the form that never overflows (log-sum-exp of two
// terms written out).
#include "landsight/naive_bayes.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {

// Bins are clamped to this magnitude so that (q - mu)^2 / var stays finite (1e200 / 1e-6 per bin,
// times any realistic bin count, is < 1e308). Real histogram bins are in [0, 1].
constexpr double kMaxBin = 1e100;

void check_histogram(std::span<const float> q, std::size_t bins, const char* who) {
  if (q.size() != bins)
    throw Error(std::string(who) + ": histogram has " + std::to_string(q.size()) +
                " bins, the model has " + std::to_string(bins));
  for (float v : q)
    if (!std::isfinite(v)) throw Error(std::string(who) + ": histogram has a non-finite bin");
}

}  // namespace

const char* to_string(NaiveBayesDensity d) {
  return d == NaiveBayesDensity::histogram ? "histogram" : "gaussian";
}

NaiveBayesDensity parse_naive_bayes_density(const std::string& name) {
  if (name == "histogram") return NaiveBayesDensity::histogram;
  if (name == "gaussian") return NaiveBayesDensity::gaussian;
  throw Error("naive_bayes.density: '" + name + "' (must be histogram or gaussian)");
}

namespace {

// The bin of value q in a feature's range [low, low + width]: PRTools' rule, ceil(bins * (q -
// low) / width) clamped to 1..bins (the range's low end is in bin 1), 0-based here. A feature
// constant in training (width 0) has its samples in bin 1, so that its probabilities sum to 1
// like every other feature's; log_odds() leaves it out.
int histogram_bin(double q, double low, double width, int bins) {
  if (!(width > 0)) return 0;  // a constant feature: every value in bin 1 (and no evidence)
  const double t = std::ceil(bins * ((q - low) / width));
  if (!(t >= 1.0)) return 0;
  if (t >= bins) return bins - 1;
  return static_cast<int>(t) - 1;
}

// A stored class's prior and sample count (from_parameters, from_histogram_parameters).
void check_class(const std::string& cls, double prior, long count) {
  require(std::isfinite(prior) && prior > 0 && prior < 1,
          "naive_bayes: prior of " + cls + " = " + std::to_string(prior) + " is not in (0, 1)");
  require(count >= 1, "naive_bayes: count of " + cls + " = " + std::to_string(count) + " must be >= 1");
}

}  // namespace

void NaiveBayesParams::validate() const {
  require(histogram_bins >= 2 && histogram_bins <= kMaxNaiveBayesBins,
          "naive_bayes.histogram_bins: " + std::to_string(histogram_bins) + " must be in 2.." +
              std::to_string(kMaxNaiveBayesBins));
  require(std::isfinite(variance_floor_fraction) && variance_floor_fraction >= 0,
          "naive_bayes.variance_floor_fraction: " + std::to_string(variance_floor_fraction) +
              " must be finite and >= 0");
  require(std::isfinite(min_variance) && min_variance >= 0,
          "naive_bayes.min_variance: " + std::to_string(min_variance) + " must be finite and >= 0");
  require(variance_floor_fraction > 0 || min_variance > 0,
          "naive_bayes: variance_floor_fraction and min_variance are both 0 (one must be > 0)");
}

int NaiveBayes::at(int class_index) {
  if (class_index != 0 && class_index != 1)
    throw Error("naive_bayes: class index " + std::to_string(class_index) +
                " (must be 0 = obstacle or 1 = not obstacle)");
  return class_index;
}

NaiveBayes NaiveBayes::train(std::span<const std::vector<float>> histograms,
                             const std::vector<bool>& obstacle, const NaiveBayesParams& params) {
  params.validate();
  require(!histograms.empty(), "naive_bayes: no training rows (need samples of both classes)");
  require(histograms.size() == obstacle.size(),
          "naive_bayes: " + std::to_string(histograms.size()) + " histograms but " +
              std::to_string(obstacle.size()) + " labels (must be equal)");
  const std::size_t m = histograms.front().size();
  require(m > 0, "naive_bayes: histograms have 0 bins (need at least 1)");
  for (std::size_t r = 0; r < histograms.size(); ++r) {
    if (histograms[r].size() != m)
      throw Error("naive_bayes: histogram " + std::to_string(r) + " has " +
                  std::to_string(histograms[r].size()) + " bins, histogram 0 has " +
                  std::to_string(m) + " (must all be equal)");
    for (float v : histograms[r])
      if (!std::isfinite(v))
        throw Error("naive_bayes: histogram " + std::to_string(r) + " has a non-finite bin");
  }

  NaiveBayes nb;
  for (bool label : obstacle) ++nb.count_[label ? 0 : 1];
  if (nb.count_[0] == 0 || nb.count_[1] == 0)
    throw Error("naive_bayes: training needs samples of both classes; got " +
                std::to_string(nb.count_[0]) + " obstacle (C1) and " +
                std::to_string(nb.count_[1]) + " not-obstacle (C2)");

  const auto n = static_cast<double>(histograms.size());
  for (int c = 0; c < 2; ++c) nb.prior_[c] = static_cast<double>(nb.count_[c]) / n;
  nb.features_ = static_cast<int>(m);
  nb.density_ = params.density;
  if (params.density == NaiveBayesDensity::histogram) {
    const int bins = params.histogram_bins;
    nb.bins_ = bins;
    nb.low_.assign(m, 0.0);
    nb.width_.assign(m, 0.0);
    for (std::size_t i = 0; i < m; ++i) {
      double lo = histograms[0][i], hi = lo;
      for (const auto& h : histograms) {
        lo = std::min(lo, static_cast<double>(h[i]));
        hi = std::max(hi, static_cast<double>(h[i]));
      }
      nb.low_[i] = lo;
      nb.width_[i] = hi - lo;
    }
    std::vector<long> counts[2];
    for (int c = 0; c < 2; ++c) counts[c].assign(m * static_cast<std::size_t>(bins), 0);
    for (std::size_t r = 0; r < histograms.size(); ++r) {
      const int c = obstacle[r] ? 0 : 1;
      for (std::size_t i = 0; i < m; ++i) {
        ++counts[c][i * static_cast<std::size_t>(bins) + static_cast<std::size_t>(histogram_bin(histograms[r][i], nb.low_[i], nb.width_[i], bins))];
      }
    }
    for (int c = 0; c < 2; ++c) {
      nb.prob_[c].resize(counts[c].size());
      for (std::size_t j = 0; j < counts[c].size(); ++j) {
        nb.prob_[c][j] = (static_cast<double>(counts[c][j]) + 1.0) / (static_cast<double>(nb.count_[c]) + bins);
      }
    }
    nb.finish();
    return nb;
  }

  // Two passes (mean, then squared deviations) rather than sum of squares: the bins are small
  // fractions with tiny variances, where E[x^2] - E[x]^2 cancels catastrophically.
  std::vector<double> mean_all(m, 0.0);
  for (int c = 0; c < 2; ++c) {
    nb.mean_[c].assign(m, 0.0);
    nb.var_[c].assign(m, 0.0);
  }
  for (std::size_t r = 0; r < histograms.size(); ++r) {
    const int c = obstacle[r] ? 0 : 1;
    for (std::size_t i = 0; i < m; ++i) {
      nb.mean_[c][i] += histograms[r][i];
      mean_all[i] += histograms[r][i];
    }
  }
  for (std::size_t i = 0; i < m; ++i) {
    mean_all[i] /= n;
    for (int c = 0; c < 2; ++c) nb.mean_[c][i] /= static_cast<double>(nb.count_[c]);
  }
  std::vector<double> var_all(m, 0.0);
  for (std::size_t r = 0; r < histograms.size(); ++r) {
    const int c = obstacle[r] ? 0 : 1;
    for (std::size_t i = 0; i < m; ++i) {
      const double dc = histograms[r][i] - nb.mean_[c][i];
      const double da = histograms[r][i] - mean_all[i];
      nb.var_[c][i] += dc * dc;
      var_all[i] += da * da;
    }
  }
  for (int c = 0; c < 2; ++c) {
    for (std::size_t i = 0; i < m; ++i) {
      double v = nb.var_[c][i] / static_cast<double>(nb.count_[c]) +
                 params.variance_floor_fraction * (var_all[i] / n) + params.min_variance;
      // Only reachable with min_variance = 0 and a bin constant over all the data: that bin
      // carries no information, so give it a harmless unit variance instead of 0.
      if (!(v > 0)) v = 1.0;
      nb.var_[c][i] = v;
    }
  }
  nb.finish();
  return nb;
}

void NaiveBayes::finish() {
  if (density_ == NaiveBayesDensity::histogram) {
    log_ratio_.resize(prob_[0].size());
    for (std::size_t j = 0; j < log_ratio_.size(); ++j) log_ratio_[j] = std::log(prob_[0][j]) - std::log(prob_[1][j]);
    log_norm_[0] = std::log(prior_[0]);
    log_norm_[1] = std::log(prior_[1]);
    return;
  }
  for (int c = 0; c < 2; ++c) {
    inv_var_[c].assign(var_[c].size(), 0.0);
    double log_norm = std::log(prior_[c]);
    for (std::size_t i = 0; i < var_[c].size(); ++i) {
      inv_var_[c][i] = 1.0 / var_[c][i];
      log_norm -= 0.5 * std::log(2.0 * std::numbers::pi * var_[c][i]);
    }
    log_norm_[c] = log_norm;
  }
}

NaiveBayes NaiveBayes::from_parameters(const std::array<double, 2>& prior,
                                       const std::array<long, 2>& count,
                                       const std::array<std::vector<double>, 2>& mean,
                                       const std::array<std::vector<double>, 2>& variance) {
  const std::size_t m = mean[0].size();
  require(m >= 1, "naive_bayes: parameters have no features");
  NaiveBayes nb;
  for (int c = 0; c < 2; ++c) {
    const std::string cls = c == 0 ? "C1" : "C2";
    check_class(cls, prior[c], count[c]);
    require(mean[c].size() == m && variance[c].size() == m,
            "naive_bayes: " + cls + " has " + std::to_string(mean[c].size()) + " means and " +
                std::to_string(variance[c].size()) + " variances, expected " + std::to_string(m));
    for (std::size_t i = 0; i < m; ++i) {
      require(std::isfinite(mean[c][i]), "naive_bayes: a mean of " + cls + " is not finite");
      require(std::isfinite(variance[c][i]) && variance[c][i] > 0,
              "naive_bayes: a variance of " + cls + " is not a finite value > 0");
    }
    nb.prior_[c] = prior[c];
    nb.count_[c] = count[c];
    nb.mean_[c] = mean[c];
    nb.var_[c] = variance[c];
  }
  nb.features_ = static_cast<int>(m);
  nb.density_ = NaiveBayesDensity::gaussian;
  nb.finish();
  return nb;
}

NaiveBayes NaiveBayes::from_histogram_parameters(const std::array<double, 2>& prior,
                                                 const std::array<long, 2>& count, int bins,
                                                 const std::vector<double>& low,
                                                 const std::vector<double>& width,
                                                 const std::array<std::vector<double>, 2>& probability) {
  const std::size_t m = low.size();
  require(m >= 1, "naive_bayes: parameters have no features");
  require(bins >= 2 && bins <= kMaxNaiveBayesBins, "naive_bayes: " + std::to_string(bins) +
                                                       " bins per feature (must be 2.." +
                                                       std::to_string(kMaxNaiveBayesBins) + ")");
  require(width.size() == m, "naive_bayes: " + std::to_string(m) + " range starts but " +
                                 std::to_string(width.size()) + " range widths");
  for (std::size_t i = 0; i < m; ++i) {
    require(std::isfinite(low[i]) && std::isfinite(width[i]) && width[i] >= 0,
            "naive_bayes: the range of feature " + std::to_string(i) + " is not finite with width >= 0");
  }
  NaiveBayes nb;
  for (int c = 0; c < 2; ++c) {
    const std::string cls = c == 0 ? "C1" : "C2";
    check_class(cls, prior[c], count[c]);
    require(probability[c].size() == m * static_cast<std::size_t>(bins),
            "naive_bayes: " + cls + " has " + std::to_string(probability[c].size()) +
                " bin probabilities, expected " + std::to_string(m * static_cast<std::size_t>(bins)));
    for (std::size_t i = 0; i < m; ++i) {
      double sum = 0.0;
      for (int b = 0; b < bins; ++b) {
        const double v = probability[c][i * static_cast<std::size_t>(bins) + static_cast<std::size_t>(b)];
        require(std::isfinite(v) && v > 0 && v < 1,
                "naive_bayes: a bin probability of " + cls + " is not in (0, 1)");
        sum += v;
      }
      require(std::abs(sum - 1.0) < 1e-6, "naive_bayes: the bin probabilities of " + cls + ", feature " +
                                              std::to_string(i) + " sum to " + std::to_string(sum) + ", not 1");
    }
    nb.prior_[c] = prior[c];
    nb.count_[c] = count[c];
    nb.prob_[c] = probability[c];
  }
  nb.features_ = static_cast<int>(m);
  nb.density_ = NaiveBayesDensity::histogram;
  nb.bins_ = bins;
  nb.low_ = low;
  nb.width_ = width;
  nb.finish();
  return nb;
}

NaiveBayes NaiveBayes::train_thresholded(std::span<const std::vector<float>> histograms,
                                         std::span<const double> roughness, double threshold,
                                         const NaiveBayesParams& params) {
  require(std::isfinite(threshold),
          "naive_bayes: threshold " + std::to_string(threshold) + " must be finite");
  require(histograms.size() == roughness.size(),
          "naive_bayes: " + std::to_string(histograms.size()) + " histograms but " +
              std::to_string(roughness.size()) + " roughness values (must be equal)");
  std::vector<bool> obstacle(roughness.size());
  for (std::size_t i = 0; i < roughness.size(); ++i) {
    if (!std::isfinite(roughness[i]))
      throw Error("naive_bayes: roughness " + std::to_string(i) + " is not finite");
    obstacle[i] = roughness[i] > threshold;
  }
  return train(histograms, obstacle, params);
}


double NaiveBayes::log_odds(std::span<const float> histogram) const {
  check_histogram(histogram, static_cast<std::size_t>(features_), "naive_bayes");
  if (density_ == NaiveBayesDensity::histogram) {
    double d = log_norm_[0] - log_norm_[1];
    for (std::size_t i = 0; i < histogram.size(); ++i) {
      if (!(width_[i] > 0)) continue;  // constant in training: no evidence
      const double q = std::clamp(static_cast<double>(histogram[i]), -kMaxBin, kMaxBin);
      d += log_ratio_[i * static_cast<std::size_t>(bins_) + static_cast<std::size_t>(histogram_bin(q, low_[i], width_[i], bins_))];
    }
    return d;
  }
  double joint[2];
  for (int c = 0; c < 2; ++c) {
    double quad = 0.0;
    for (std::size_t i = 0; i < histogram.size(); ++i) {
      const double q = std::clamp(static_cast<double>(histogram[i]), -kMaxBin, kMaxBin);
      const double d = q - mean_[c][i];
      quad += d * d * inv_var_[c][i];
    }
    joint[c] = log_norm_[c] - 0.5 * quad;
  }
  return joint[0] - joint[1];
}

double NaiveBayes::posterior(std::span<const float> histogram) const {
  const double d = log_odds(histogram);
  // p = e^{l1} / (e^{l1} + e^{l2}) = 1 / (1 + e^{-d}); exp of a non-positive number only.
  if (d >= 0) return 1.0 / (1.0 + std::exp(-d));
  const double e = std::exp(d);
  return e / (1.0 + e);
}

bool NaiveBayes::is_obstacle(std::span<const float> histogram) const {
  return posterior(histogram) > 0.5;
}

double entropy(double p) {
  if (std::isnan(p)) throw Error("entropy: p is NaN (must be a probability in [0, 1])");
  p = std::clamp(p, 0.0, 1.0);
  double h = 0.0;
  // 0 log 0 = 0 (the limit), so the endpoints give exactly 0.
  if (p > 0.0) h -= p * std::log2(p);
  if (p < 1.0) h -= (1.0 - p) * std::log2(1.0 - p);
  return std::clamp(h, 0.0, 1.0);
}

}  // namespace landsight
