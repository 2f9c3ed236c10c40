// "Does this look like what the model learned from?": a novelty score of a texton histogram
// against the histograms the model was trained on (the job the paper gives the Naive Bayes
// entropy, METHOD.md stages 10 and 12).
//
// Why not the entropy: the entropy of a two-class posterior measures how close a histogram lies
// to the boundary between the classes, not how far it lies from the training data. A histogram
// unlike every training histogram is far from both class means; the two Gaussian log
// likelihoods then differ by a large amount, the posterior saturates at 0 or 1 and the entropy
// falls to 0 -- "certain" exactly where the model knows least. Measured on the rendered scenes
// (landsight eval, section "Novelty"): trained indoors, mean entropy 0.30 on held-out indoor
// frames and 0.07 on outdoor frames.
//
// The score: the Mahalanobis distance d(q) of the histogram to a Gaussian fitted to the training
// histograms (mean, full covariance shrunk towards its mean diagonal, so that the 30
// correlated, sum-constrained bins -- a singular covariance -- give an invertible matrix; the
// correlations are what a per-bin model misses). Measured on the rendered scenes (eval, 1000
// and 25 patches per frame, both environments): shrinkage 0.5 separated the other environment
// best (AUC 0.94-0.97 against 0.84-0.97 at 0.01 and 0.1); sqrt(q) (the Hellinger embedding) did
// no better with 1000 patches and worse with 25 (0.89 against 0.94), so the bins are used as
// they are. The distance is normalised
// by the `reference_quantile` of the distances of *held-out* training histograms (the samples
// cut into 4 * `calibration_blocks` contiguous stretches in time, stretch k in fold
// k % calibration_blocks; each fold scored by the Gaussian of the others, so that a frame is
// never scored by a model of its own, nearly identical, neighbours):
//   novelty(q) = d(q) / d_ref,
// 1 at the reference quantile of the training environment's own unseen frames, whatever the
// environment or the number of textons: one threshold works everywhere.
#pragma once

#include <span>
#include <vector>

namespace landsight {

struct NoveltyParams {
  // Covariance shrinkage lambda in [0, 1]: S = (1 - lambda) C + lambda * mean(diag C) * I.
  double shrinkage = 0.5;
  // Quantile in (0, 1) of the held-out training distances that scores 1.
  double reference_quantile = 0.95;
  // Folds of the held-out distances (each of 4 contiguous stretches of the samples, in the
  // order given: time order); >= 2.
  int calibration_blocks = 5;
  void validate() const;  // throws Error naming the field
};

class NoveltyModel {
 public:
  // From the training histograms, in time order: all of one size >= 1, finite, at least
  // 2 * calibration_blocks of them. Throws Error naming the problem.
  static NoveltyModel fit(std::span<const std::vector<float>> histograms,
                          const NoveltyParams& params = {});
  // Rebuilds a model from stored parameters (as a model file holds them): mean (m >= 1 values),
  // precision (m * m, row-major, symmetric, positive diagonal), reference distance > 0, the
  // sample count >= 1, the quantile in (0, 1); all finite. Throws Error naming what is wrong.
  static NoveltyModel from_parameters(std::vector<double> mean, std::vector<double> precision,
                                      double reference_distance, double reference_quantile,
                                      long samples);

  // The squared Mahalanobis distance of q; throws Error for a size mismatch or a non-finite bin.
  double distance2(std::span<const float> histogram) const;
  // d / d_ref (see above): >= 0; 1 = the reference quantile of held-out training frames.
  double score(std::span<const float> histogram) const;

  int features() const { return static_cast<int>(mean_.size()); }
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& precision() const { return precision_; }  // m x m, row-major
  double reference_distance() const { return reference_distance_; }    // d_ref (not squared)
  double reference_quantile() const { return reference_quantile_; }
  long samples() const { return samples_; }

 private:
  std::vector<double> mean_;
  std::vector<double> precision_;
  double reference_distance_ = 1.0;
  double reference_quantile_ = 0.95;
  long samples_ = 0;
};

}  // namespace landsight
