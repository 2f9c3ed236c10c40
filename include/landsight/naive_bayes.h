// Two-class Naive Bayes on texton histograms, and the Shannon entropy of its posterior
// (paper section "Naive Bayes Classifier" / "Shannon Entropy", METHOD.md stage 10).
//
// Classes: C1 = obstacle (roughness above the threshold, paper eq. 9), C2 = not obstacle.
// A new histogram's posterior is p(C1|q) = p(C1) prod_i p(q_i|C1) / (same summed over both
// classes), computed in log space so it never overflows or underflows, for any finite input.
// The per-feature densities p(q_i|C) are one of:
//  - histogram (the paper's: it trained with PRTools' naivebc, whose default this is): each
//    feature's training range [min, max] cut into `histogram_bins` equal bins, the density of a
//    bin (count + 1) / (n_C + bins) per class (add-one counts), a value outside the range
//    counted in the end bin; a feature constant over the training data carries no evidence;
//  - gaussian: per class and feature a mean and a variance (floored, below).
// Per-image and per-cell use (3x3 grid, sliding windows) is the same call on each histogram.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

namespace landsight {

enum class NaiveBayesDensity { histogram, gaussian };
inline constexpr int kMaxNaiveBayesBins = 10000;  // histogram bins per feature: 2 .. this
// "histogram" / "gaussian"; parse throws Error naming the accepted names.
const char* to_string(NaiveBayesDensity d);
NaiveBayesDensity parse_naive_bayes_density(const std::string& name);

struct NaiveBayesParams {
  // The per-feature class densities (see above). Measured on the rendered scenes
  // (results/paper-experiments.md, section 4; presets/landsight.toml has the figures): the
  // histogram's error on held-out frames of the indoor training environment is 9.7 % against
  // the Gaussian's 33.5 %, outdoors 34.5 % against 21.0 %, and its entropy no longer falls on
  // unfamiliar ground.
  NaiveBayesDensity density = NaiveBayesDensity::histogram;
  int histogram_bins = 10;  // 2 .. kMaxNaiveBayesBins; PRTools' naivebc default
  // Gaussian only.
  // Variance floor, added to every class variance (both are >= 0, not both 0):
  //   var_used(c, i) = var(c, i) + variance_floor_fraction * var_all(i) + min_variance
  // var(c, i): the maximum-likelihood variance (divide by n_c) of bin i in class c;
  // var_all(i): that of bin i over all training histograms. The floor keeps a bin that is
  // constant in one class (very common: a texton never seen in obstacle frames) from giving a
  // zero variance and an infinitely confident class.
  double variance_floor_fraction = 1e-2;  // dimensionless
  double min_variance = 1e-6;             // in squared bin units (a bin is a fraction in [0, 1])
  void validate() const;                  // throws Error naming the field
};

class NaiveBayes {
 public:
  // Trains from pairs (histograms[i], obstacle[i]); obstacle[i] = true: class C1.
  // Every histogram must have the same number (>= 1) of bins, all finite. Throws Error for no
  // rows, mismatched sizes, non-finite values, or a class with no samples (the classifier would
  // be certain of the other class everywhere, and its entropy -- the "unfamiliar appearance"
  // signal -- would read 0, the opposite of the truth: so this is an error, never a silent
  // degenerate model; collect samples of both classes first).
  static NaiveBayes train(std::span<const std::vector<float>> histograms,
                          const std::vector<bool>& obstacle, const NaiveBayesParams& params = {});
  // The same with the paper's labelling (eq. 9): obstacle[i] = roughness[i] > threshold.
  static NaiveBayes train_thresholded(std::span<const std::vector<float>> histograms,
                                      std::span<const double> roughness, double threshold,
                                      const NaiveBayesParams& params = {});

  // Rebuilds a classifier from its stored parameters (as a model file holds them): per class
  // (0 = C1, 1 = C2) the prior in (0, 1), the sample count >= 1, the means and the variances
  // actually used (floor included, > 0), all of one length >= 1 and finite. Throws Error naming
  // what is inconsistent. The result classifies exactly as the trained original.
  static NaiveBayes from_parameters(const std::array<double, 2>& prior,
                                    const std::array<long, 2>& count,
                                    const std::array<std::vector<double>, 2>& mean,
                                    const std::array<std::vector<double>, 2>& variance);
  // The same for histogram densities: per feature the training range's low end and width
  // (width 0: the feature is ignored) and per class the bin probabilities, bins per feature
  // (>= 2) consecutive, features x bins values in (0, 1) summing to 1 per feature.
  static NaiveBayes from_histogram_parameters(const std::array<double, 2>& prior,
                                              const std::array<long, 2>& count, int bins,
                                              const std::vector<double>& low,
                                              const std::vector<double>& width,
                                              const std::array<std::vector<double>, 2>& probability);
  // log p(C1|q) - log p(C2|q) (natural log): finite for any finite histogram (bins are clamped
  // to +-1e100 first, so squares cannot overflow; real bins lie in [0, 1]). Throws Error for a
  // size mismatch or a non-finite bin.
  double log_odds(std::span<const float> histogram) const;
  // p(C1|q) in [0, 1]: the probability that the histogram shows an obstacle. May be exactly 0
  // or 1 when the evidence exceeds double precision. Throws as log_odds.
  double posterior(std::span<const float> histogram) const;
  // posterior(q) > 0.5 (ties, p = 0.5 exactly, go to C2: not obstacle).
  bool is_obstacle(std::span<const float> histogram) const;

  NaiveBayesDensity density() const { return density_; }
  int features() const { return features_; }
  // class_index 0 = C1 (obstacle), 1 = C2.
  double prior(int class_index) const { return prior_[at(class_index)]; }
  long count(int class_index) const { return count_[at(class_index)]; }
  const std::vector<double>& mean(int class_index) const { return mean_[at(class_index)]; }
  // The variances actually used (floor included).
  const std::vector<double>& variance(int class_index) const { return var_[at(class_index)]; }
  // Histogram densities: bins per feature, each feature's range, per class the bin
  // probabilities (features x bins, feature-major). Empty for gaussian.
  int bins() const { return bins_; }
  const std::vector<double>& low() const { return low_; }
  const std::vector<double>& width() const { return width_; }
  const std::vector<double>& probability(int class_index) const { return prob_[at(class_index)]; }

 private:
  static int at(int class_index);  // throws Error unless 0 or 1
  // From prior_ and var_: 1 / var and the q-independent part of the log joint.
  void finish();
  NaiveBayesDensity density_ = NaiveBayesDensity::gaussian;
  int features_ = 0;
  double prior_[2] = {0, 0};
  long count_[2] = {0, 0};
  int bins_ = 0;
  std::vector<double> low_, width_;
  std::vector<double> prob_[2];
  // Histogram: per feature and bin, log p(bin|C1) - log p(bin|C2).
  std::vector<double> log_ratio_;
  std::vector<double> mean_[2];
  std::vector<double> var_[2];
  // Per class: log prior - 0.5 * sum_i log(2 pi var_i), the part of the log joint that does
  // not depend on q; and 1 / var_i.
  double log_norm_[2] = {0, 0};
  std::vector<double> inv_var_[2];
};

// Shannon entropy of a two-class posterior, in bits: H = -p log2 p - (1-p) log2 (1-p), in
// [0, 1]; 0 for p = 0 or 1, 1 for p = 0.5 (the paper's eq. 10 lacks the minus sign). p is
// clamped to [0, 1]; throws Error for NaN.
double entropy(double p);

}  // namespace landsight
