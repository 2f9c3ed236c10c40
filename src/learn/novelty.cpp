// Novelty of a texton histogram against the training histograms; see landsight/novelty.h.
#include "landsight/novelty.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "landsight/error.h"

namespace landsight {
namespace {

struct Gaussian {
  Eigen::VectorXd mean;
  Eigen::MatrixXd precision;
};

// Fit on the rows of z whose fold is not `skip` (fold[r] < 0: every row is used).
Gaussian fit_gaussian(const Eigen::MatrixXd& z, const std::vector<int>& fold, int skip,
                      double shrinkage) {
  const Eigen::Index n = z.rows(), m = z.cols();
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(m);
  Eigen::Index used = 0;
  for (Eigen::Index r = 0; r < n; ++r) {
    if (fold[static_cast<std::size_t>(r)] == skip) continue;
    mean += z.row(r).transpose();
    ++used;
  }
  mean /= static_cast<double>(used);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index r = 0; r < n; ++r) {
    if (fold[static_cast<std::size_t>(r)] == skip) continue;
    const Eigen::VectorXd d = z.row(r).transpose() - mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(used);
  double diag = cov.diagonal().mean();
  // Every training histogram identical: any spread is news; a tiny isotropic scale keeps the
  // matrix invertible and the distances finite.
  if (!(diag > 1e-12)) diag = 1e-12;
  const Eigen::MatrixXd shrunk =
      (1.0 - shrinkage) * cov + shrinkage * diag * Eigen::MatrixXd::Identity(m, m);
  // LDLT: robust for the covariance of bins that sum to 1 (singular without the shrinkage).
  Eigen::MatrixXd precision = shrunk.ldlt().solve(Eigen::MatrixXd::Identity(m, m));
  const Eigen::MatrixXd symmetric = 0.5 * (precision + precision.transpose()).eval();
  precision = symmetric;
  return {std::move(mean), std::move(precision)};
}

double mahalanobis2(const Eigen::VectorXd& mean, const Eigen::MatrixXd& precision,
                    const Eigen::VectorXd& z) {
  const Eigen::VectorXd d = z - mean;
  return std::max(0.0, d.dot(precision * d));
}

Eigen::VectorXd embed(std::span<const float> q) {
  Eigen::VectorXd z(static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) {
    z[static_cast<Eigen::Index>(i)] = static_cast<double>(q[i]);
  }
  return z;
}

double quantile_of(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  // Linear interpolation between order statistics (type 7, as numpy's default).
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

void NoveltyParams::validate() const {
  require(std::isfinite(shrinkage) && shrinkage >= 0 && shrinkage <= 1,
          "novelty.shrinkage: " + std::to_string(shrinkage) + " must be in [0, 1]");
  require(std::isfinite(reference_quantile) && reference_quantile > 0 && reference_quantile < 1,
          "novelty.reference_quantile: " + std::to_string(reference_quantile) +
              " must be in (0, 1)");
  require(calibration_blocks >= 2,
          "novelty.calibration_blocks: " + std::to_string(calibration_blocks) + " must be >= 2");
}

NoveltyModel NoveltyModel::fit(std::span<const std::vector<float>> histograms,
                               const NoveltyParams& params) {
  params.validate();
  const std::size_t n = histograms.size();
  require(n >= 2 * static_cast<std::size_t>(params.calibration_blocks),
          "novelty: " + std::to_string(n) + " training histograms, need at least " +
              std::to_string(2 * params.calibration_blocks) + " (2 per calibration block)");
  const std::size_t m = histograms.front().size();
  require(m >= 1, "novelty: histograms have 0 bins");
  Eigen::MatrixXd z(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(m));
  for (std::size_t r = 0; r < n; ++r) {
    if (histograms[r].size() != m)
      throw Error("novelty: histogram " + std::to_string(r) + " has " +
                  std::to_string(histograms[r].size()) + " bins, histogram 0 has " +
                  std::to_string(m));
    for (float v : histograms[r])
      if (!std::isfinite(v))
        throw Error("novelty: histogram " + std::to_string(r) + " has a non-finite bin");
    z.row(static_cast<Eigen::Index>(r)) = embed(histograms[r]).transpose();
  }
  // Held-out distances: the samples cut into blocks * kSegmentsPerBlock contiguous segments,
  // segment k in fold k % blocks; each fold scored by the Gaussian of the others. Interleaved
  // short segments, not a few long blocks: samples from several flights or scenes back to back
  // would otherwise hold out whole scenes, and "unfamiliar" would be calibrated on unseen
  // scenes rather than on unseen frames of the familiar ones.
  constexpr std::size_t kSegmentsPerBlock = 4;
  const auto blocks = static_cast<std::size_t>(params.calibration_blocks);
  const std::size_t segments = std::min(n, blocks * kSegmentsPerBlock);
  std::vector<int> fold(n);
  for (std::size_t r = 0; r < n; ++r) fold[r] = static_cast<int>(((r * segments) / n) % blocks);
  std::vector<double> held_out;
  held_out.reserve(n);
  for (int b = 0; b < params.calibration_blocks; ++b) {
    const Gaussian g = fit_gaussian(z, fold, b, params.shrinkage);
    for (std::size_t r = 0; r < n; ++r) {
      if (fold[r] != b) continue;
      const Eigen::VectorXd x = z.row(static_cast<Eigen::Index>(r)).transpose();
      held_out.push_back(std::sqrt(mahalanobis2(g.mean, g.precision, x)));
    }
  }
  const Gaussian all = fit_gaussian(z, fold, -1, params.shrinkage);
  double ref = quantile_of(std::move(held_out), params.reference_quantile);
  // All held-out frames exactly on the mean (identical training histograms): any distance is
  // news; keep the score finite.
  if (!(ref > 1e-9)) ref = 1e-9;
  std::vector<double> mean(all.mean.data(), all.mean.data() + all.mean.size());
  std::vector<double> precision(m * m);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < m; ++j)
      precision[i * m + j] = all.precision(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  return from_parameters(std::move(mean), std::move(precision), ref, params.reference_quantile,
                         static_cast<long>(n));
}

NoveltyModel NoveltyModel::from_parameters(std::vector<double> mean, std::vector<double> precision,
                                           double reference_distance, double reference_quantile,
                                           long samples) {
  const std::size_t m = mean.size();
  require(m >= 1, "novelty: parameters have no features");
  require(precision.size() == m * m, "novelty: precision has " + std::to_string(precision.size()) +
                                         " values, expected " + std::to_string(m * m));
  for (double v : mean) require(std::isfinite(v), "novelty: a mean is not finite");
  for (std::size_t i = 0; i < m; ++i) {
    require(std::isfinite(precision[i * m + i]) && precision[i * m + i] > 0,
            "novelty: precision diagonal " + std::to_string(i) + " is not a finite value > 0");
    for (std::size_t j = 0; j < i; ++j) {
      const double a = precision[i * m + j], b = precision[j * m + i];
      require(std::isfinite(a) && a == b,
              "novelty: precision is not finite and symmetric at (" + std::to_string(i) + ", " +
                  std::to_string(j) + ")");
    }
  }
  require(std::isfinite(reference_distance) && reference_distance > 0,
          "novelty: reference distance " + std::to_string(reference_distance) +
              " must be finite and > 0");
  require(std::isfinite(reference_quantile) && reference_quantile > 0 && reference_quantile < 1,
          "novelty: reference quantile " + std::to_string(reference_quantile) +
              " must be in (0, 1)");
  require(samples >= 1, "novelty: sample count " + std::to_string(samples) + " must be >= 1");
  NoveltyModel nm;
  nm.mean_ = std::move(mean);
  nm.precision_ = std::move(precision);
  nm.reference_distance_ = reference_distance;
  nm.reference_quantile_ = reference_quantile;
  nm.samples_ = samples;
  return nm;
}

double NoveltyModel::distance2(std::span<const float> histogram) const {
  const std::size_t m = mean_.size();
  if (histogram.size() != m)
    throw Error("novelty: histogram has " + std::to_string(histogram.size()) +
                " bins, the model has " + std::to_string(m));
  // Small (m = 30): a plain double loop, no allocation, the same result on every platform
  // (no FMA contraction: the library is built with -ffp-contract=off).
  double d2 = 0.0;
  // Per-frame path: no allocation for any realistic dictionary (<= 256 textons).
  std::array<double, 256> small{};
  std::vector<double> large;
  double* d = small.data();
  if (m > small.size()) {
    large.resize(m);
    d = large.data();
  }
  for (std::size_t i = 0; i < m; ++i) {
    const float v = histogram[i];
    if (!std::isfinite(v)) throw Error("novelty: histogram has a non-finite bin");
    d[i] = static_cast<double>(v) - mean_[i];
  }
  for (std::size_t i = 0; i < m; ++i) {
    double row = 0.0;
    for (std::size_t j = 0; j < m; ++j) row += precision_[i * m + j] * d[j];
    d2 += d[i] * row;
  }
  return std::max(0.0, d2);
}

double NoveltyModel::score(std::span<const float> histogram) const {
  return std::sqrt(distance2(histogram)) / reference_distance_;
}

}  // namespace landsight
