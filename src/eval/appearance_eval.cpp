// Training and testing appearance models on recorded scenes (see appearance_eval.h).
#include "eval/appearance_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "landsight/backend.h"
#include "eval/statistics.h"
#include "landsight/error.h"

namespace landsight::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool regression_sample(const FrameRecord& r) { return r.flow_valid && r.moving; }


}  // namespace

double appearance_target(const SceneRecord& record, const FrameRecord& frame, bool relative) {
  if (!relative) return frame.eps_star;
  const double du = eq8_px_per_frame(record, frame);
  require(du > 0, [&] {
    return "eval: frame " + std::to_string(frame.index) + " of '" + record.name +
           "' has no eq. 8 value (speed " + std::to_string(frame.speed) + " m/s, height " +
           std::to_string(frame.height) + " m) to learn eps* relative to";
  });
  return frame.eps_star / du;
}

AtlasHistograms::AtlasHistograms(const TextonDictionary& dictionary, int patches)
    : dictionary_(dictionary), patches_(patches), stage_(make_texton(Backend::scalar)) {
  require(patches >= 0, "eval: patches per frame must be >= 0");
}

const std::vector<float>& AtlasHistograms::histogram(const SceneRecord& record, int frame) {
  const ImageView row = atlas_row(record, frame);
  if (!(row.shape() == configured_)) {
    used_ = patches_ > 0 ? std::min(patches_, record.patches_per_frame) : record.patches_per_frame;
    stage_->configure(row.shape(), dictionary_, used_);
    configured_ = row.shape();
    positions_.resize(static_cast<std::size_t>(used_));
    for (int i = 0; i < used_; ++i) {
      positions_[static_cast<std::size_t>(i)] = PatchPosition{i * record.patch_size, 0};
    }
    labels_.resize(positions_.size());
    histogram_.resize(static_cast<std::size_t>(dictionary_.textons));
  }
  stage_->run(row, positions_, labels_, histogram_);
  return histogram_;
}

AppearanceOptions appearance_options(const SslParams& ssl) {
  AppearanceOptions o;
  o.dictionary = ssl.dictionary;
  o.regression = ssl.regression;
  o.naive_bayes = ssl.naive_bayes;
  o.train_patches = ssl.texton_patches;
  o.test_patches = ssl.texton_patches;
  o.grid_neighbour_weight = ssl.grid_neighbour_weight;
  o.judge_every_position = ssl.judge_every_position;
  o.calibrate_threshold = ssl.calibrate_threshold;
  return o;
}

std::vector<FrameRef> all_frames(const std::vector<SceneRecord>& records, int scene) {
  std::vector<FrameRef> out;
  const int n = static_cast<int>(records[static_cast<std::size_t>(scene)].frames.size());
  for (int f = 0; f < n; ++f) out.push_back({scene, f});
  return out;
}

std::vector<Fold> kfold_random(const std::vector<SceneRecord>& records,
                               const std::vector<int>& scenes, int k, std::uint64_t seed) {
  require(k >= 2, "eval: K-fold needs k >= 2");
  std::vector<Fold> folds(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) folds[static_cast<std::size_t>(i)].name = "fold " + std::to_string(i + 1);
  for (int s : scenes) {
    const int n = static_cast<int>(records[static_cast<std::size_t>(s)].frames.size());
    // fold_of[f]: frame f's rank in a random permutation, modulo k (std::mt19937_64 and an own
    // Fisher-Yates shuffle: the same folds with every standard library).
    std::vector<int> order(static_cast<std::size_t>(n));
    for (int f = 0; f < n; ++f) order[static_cast<std::size_t>(f)] = f;
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(s) + 1);
    for (int i = n - 1; i > 0; --i) {
      const int j = static_cast<int>(rng() % static_cast<std::uint64_t>(i + 1));
      std::swap(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(j)]);
    }
    std::vector<int> fold_of(static_cast<std::size_t>(n));
    for (int r = 0; r < n; ++r) fold_of[static_cast<std::size_t>(order[static_cast<std::size_t>(r)])] = r % k;
    for (int f = 0; f < n; ++f) {
      for (int i = 0; i < k; ++i) {
        auto& fold = folds[static_cast<std::size_t>(i)];
        (i == fold_of[static_cast<std::size_t>(f)] ? fold.test : fold.train).push_back({s, f});
      }
    }
  }
  return folds;
}

std::vector<Fold> kfold_blocks(const std::vector<SceneRecord>& records,
                               const std::vector<int>& scenes, int k) {
  require(k >= 2, "eval: K-fold needs k >= 2");
  std::vector<Fold> folds(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) folds[static_cast<std::size_t>(i)].name = "block " + std::to_string(i + 1);
  for (int s : scenes) {
    const long n = static_cast<long>(records[static_cast<std::size_t>(s)].frames.size());
    for (long f = 0; f < n; ++f) {
      const int block = static_cast<int>((f * k) / n);
      for (int i = 0; i < k; ++i) {
        auto& fold = folds[static_cast<std::size_t>(i)];
        (i == block ? fold.test : fold.train).push_back({s, static_cast<int>(f)});
      }
    }
  }
  return folds;
}

std::vector<Fold> leave_one_scene_out(const std::vector<SceneRecord>& records,
                                      const std::vector<int>& scenes) {
  std::vector<Fold> folds;
  for (int held : scenes) {
    Fold fold;
    fold.name = records[static_cast<std::size_t>(held)].name;
    for (int s : scenes) {
      std::vector<FrameRef> frames = all_frames(records, s);
      auto& into = s == held ? fold.test : fold.train;
      into.insert(into.end(), frames.begin(), frames.end());
    }
    folds.push_back(std::move(fold));
  }
  return folds;
}

Fold time_split(const std::vector<SceneRecord>& records, const std::vector<int>& scenes,
                double fraction, const std::string& name) {
  Fold fold;
  fold.name = name;
  for (int s : scenes) {
    const int n = static_cast<int>(records[static_cast<std::size_t>(s)].frames.size());
    const int cut = static_cast<int>(std::lround(fraction * n));
    for (int f = 0; f < n; ++f) (f < cut ? fold.train : fold.test).push_back({s, f});
  }
  return fold;
}

AppearanceModel train_appearance(const std::vector<SceneRecord>& records,
                                 const std::vector<FrameRef>& train,
                                 const AppearanceOptions& options) {
  require(!train.empty(), "eval: no training frames");
  AppearanceModel model;
  {
    DictionaryLearner learner(options.dictionary);
    // Patches of the training frames, interleaved across scenes (frame by frame, round robin)
    // so that a budget spent early does not leave the last scenes out.
    std::vector<PatchPosition> positions;
    for (const FrameRef& ref : train) {
      if (learner.done()) break;
      const SceneRecord& rec = records[static_cast<std::size_t>(ref.scene)];
      // patches_per_image stored patches from the offset on (their positions are uniformly
      // random, so any run of them is a random sample of the frame): the same patches however
      // many the recording kept, so recordings of different sizes learn the same dictionary.
      require(options.dictionary_offset >= 0 && options.dictionary_offset < rec.patches_per_frame, [&] {
        return "eval: dictionary_offset " + std::to_string(options.dictionary_offset) +
               " outside the " + std::to_string(rec.patches_per_frame) + " patches per frame recorded";
      });
      const int take = std::min(options.dictionary.patches_per_image,
                                rec.patches_per_frame - options.dictionary_offset);
      positions.resize(static_cast<std::size_t>(take));
      for (int i = 0; i < take; ++i) {
        positions[static_cast<std::size_t>(i)] =
            PatchPosition{(options.dictionary_offset + i) * rec.patch_size, 0};
      }
      learner.add_patches(atlas_row(rec, ref.frame), positions);
    }
    model.dictionary = learner.dictionary();
  }
  AtlasHistograms histograms(model.dictionary, options.train_patches);
  std::vector<std::vector<float>> q;
  std::vector<double> eps;
  std::vector<double> thresholds;
  std::vector<bool> obstacle;
  for (const FrameRef& ref : train) {
    const SceneRecord& rec = records[static_cast<std::size_t>(ref.scene)];
    const FrameRecord& r = rec.frames[static_cast<std::size_t>(ref.frame)];
    if (!regression_sample(r)) continue;
    q.push_back(histograms.histogram(rec, ref.frame));
    const double target = appearance_target(rec, r, options.relative_target);
    eps.push_back(target);
    // In the target's units: eps* > threshold is target > threshold * target / eps*.
    thresholds.push_back(options.relative_target ? r.threshold / eq8_px_per_frame(rec, r)
                                                 : r.threshold);
    obstacle.push_back(r.eps_star > r.threshold);
  }
  require(q.size() >= 2, [&] {
    return "eval: only " + std::to_string(q.size()) +
           " training frames with a valid eps* while moving (need >= 2)";
  });
  model.regression = fit_regression(q, eps, options.regression);
  model.threshold = median(thresholds);
  model.appearance_threshold = model.threshold;
  model.samples = static_cast<int>(q.size());
  model.test_patches = options.test_patches;
  model.grid_neighbour_weight = options.grid_neighbour_weight;
  model.judge_every_position = options.judge_every_position;
  model.relative_target = options.relative_target;
  const bool both = std::find(obstacle.begin(), obstacle.end(), true) != obstacle.end() &&
                    std::find(obstacle.begin(), obstacle.end(), false) != obstacle.end();
  if (both) model.naive_bayes = NaiveBayes::train(q, obstacle, options.naive_bayes);
  if (both && options.calibrate_threshold) {
    model.appearance_threshold = calibrated_appearance_threshold(model.regression, q, obstacle);
  }
  return model;
}

AppearanceResult test_appearance(const AppearanceModel& model,
                                 const std::vector<SceneRecord>& records,
                                 const std::vector<FrameRef>& test) {
  AppearanceResult out;
  AtlasHistograms histograms(model.dictionary, model.test_patches);
  std::vector<bool> truth, nb_decision, nb_moving_decision;
  std::vector<double> moving_pred, moving_eps;
  std::vector<bool> moving_label;
  double entropy_sum = 0.0;
  for (const FrameRef& ref : test) {
    const SceneRecord& rec = records[static_cast<std::size_t>(ref.scene)];
    const FrameRecord& r = rec.frames[static_cast<std::size_t>(ref.frame)];
    const std::vector<float>& q = histograms.histogram(rec, ref.frame);
    const double eps_hat = model.regression.predict(q);
    out.eps_hat.push_back(eps_hat);
    truth.push_back(r.obstacle);
    if (model.naive_bayes) {
      const double h = entropy(model.naive_bayes->posterior(q));
      out.entropy.push_back(h);
      entropy_sum += h;
      nb_decision.push_back(model.naive_bayes->is_obstacle(q));
    } else {
      out.entropy.push_back(kNaN);
    }
    if (regression_sample(r)) {
      moving_pred.push_back(eps_hat);
      moving_eps.push_back(appearance_target(rec, r, model.relative_target));
      moving_label.push_back(r.eps_star > r.threshold);
      if (model.naive_bayes) nb_moving_decision.push_back(nb_decision.back());
    }
  }
  out.frames = static_cast<int>(test.size());
  out.positives = static_cast<int>(std::count(truth.begin(), truth.end(), true));
  out.moving_frames = static_cast<int>(moving_eps.size());
  const bool both = out.positives > 0 && out.positives < out.frames;
  out.auc = both ? auc(out.eps_hat, truth) : kNaN;
  if (both) out.roc = roc_curve(out.eps_hat, truth);
  const long labelled = std::count(moving_label.begin(), moving_label.end(), true);
  out.auc_vs_eps = labelled > 0 && labelled < static_cast<long>(moving_label.size())
                       ? auc(moving_pred, moving_label)
                       : kNaN;
  out.nrmse = moving_eps.size() >= 2 ? nrmse(moving_pred, moving_eps) : kNaN;
  out.confusion = confusion_at(out.eps_hat, truth, model.appearance_threshold);
  out.confusion_eps_threshold = confusion_at(out.eps_hat, truth, model.threshold);
  out.appearance_threshold = model.appearance_threshold;
  out.threshold = model.threshold;
  if (model.naive_bayes && !test.empty()) {
    out.naive_bayes_error = confusion(nb_decision, truth).error();
    out.naive_bayes_label_error =
        moving_label.empty() ? kNaN : confusion(nb_moving_decision, moving_label).error();
    out.mean_entropy = entropy_sum / static_cast<double>(test.size());
  } else {
    out.naive_bayes_error = kNaN;
    out.naive_bayes_label_error = kNaN;
    out.mean_entropy = kNaN;
  }
  return out;
}

}  // namespace landsight::eval
