// The appearance experiments' building blocks: train a model (dictionary, regression, Naive
// Bayes) on some frames of some scenes, test it on others, and the splits the paper uses.
//
// Training follows the self-supervised loop's rules (ssl_loop.h): the dictionary learns from the
// training frames' appearance patches (patches_per_image of each, moving or not, in the folds'
// frame order, until its budget is spent); the regression and the Naive Bayes learn from the training
// frames with a valid eps* while moving (eps* says nothing about the ground when hovering); the
// Naive Bayes classes are eps* above the frame's threshold (self-supervised, eq. 9), never the
// ground truth.
// Testing: eps-hat and the entropy on every test frame; against the ground truth label
// (obstacle in view): ROC/AUC of eps-hat, TP/FP of eps-hat > the model's appearance threshold
// (chosen on the training samples, as the loop does) and of eps-hat > the median of the training
// frames' eps* thresholds (the paper's rule), the Naive Bayes error (FP + FN) / n; against
// eps* on the moving test frames: NRMSE (paper eq. 6) and the AUC of eps-hat against the
// self-supervised label eps* > threshold (the paper's K-fold tests use eps* as their ground
// truth).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "eval/scene_record.h"
#include "landsight/dictionary_learning.h"
#include "landsight/metrics.h"
#include "landsight/naive_bayes.h"
#include "landsight/regression.h"
#include "landsight/ssl_loop.h"
#include "landsight/texton.h"

namespace landsight::eval {

struct FrameRef {
  int scene = 0;  // index into the records
  int frame = 0;
};

struct Fold {
  std::string name;
  std::vector<FrameRef> train;
  std::vector<FrameRef> test;
};

struct AppearanceOptions {
  DictionaryLearningParams dictionary;  // format must match the records' atlas channels
  RegressionParams regression;
  NaiveBayesParams naive_bayes;
  // Patches per frame for the histograms of the training and of the test frames: the first n of
  // the atlas's (random positions, so any prefix is a random sample); 0 = every atlas patch.
  int train_patches = 0;
  int test_patches = 0;
  double grid_neighbour_weight = 0.0;  // the hovering landing's rule (SslParams)
  // Judging the keyframes (the hovering landing, scoring.h) from every patch position rather
  // than test_patches random ones (SslParams::judge_every_position). The still-frame tables
  // count test_patches atlas patches either way: the recording keeps no whole frames but the
  // keyframes.
  bool judge_every_position = false;
  // Learn eps* relative to eq. 8 (eps* / du, du = V f dh / (h (h - dh)) per frame, unfloored,
  // the scene's dh) instead of eps* itself: for an obstacle of height H much lower than the
  // camera, eps* / du is about H / dh whatever the height and speed (height_eval.h measures
  // whether that carries a model to another height). eps-hat, the threshold and the NRMSE are
  // then in units of du.
  bool relative_target = false;
  // The model's obstacle threshold on eps-hat chosen on the training samples, as the loop's
  // SslParams::calibrate_threshold (else the eps* threshold: the paper's rule).
  bool calibrate_threshold = true;
  // The dictionary learns from dictionary.patches_per_image atlas patches per frame starting at
  // this index (0: the first). Another offset is another random sample of the same frames: the
  // defaults experiment measures with it how much the results move with the patches the
  // dictionary happened to see.
  int dictionary_offset = 0;
};

struct AppearanceModel {
  TextonDictionary dictionary;
  LinearRegression regression;
  std::optional<NaiveBayes> naive_bayes;  // none when the training samples hold one class
  double threshold = 0.0;                 // px/frame, median of the training thresholds
  // The obstacle threshold on eps-hat, as the loop chooses it (ssl_loop.h): with
  // calibrate_threshold, the one at which the training samples' fitted eps-hat flags as many of
  // them as their labels eps* > threshold do (rate_matching_threshold); `threshold` without it
  // or when the samples hold one class.
  double appearance_threshold = 0.0;
  int samples = 0;                        // regression samples
  int test_patches = 0;                   // AppearanceOptions::test_patches, for testing
  double grid_neighbour_weight = 0.0;     // AppearanceOptions::grid_neighbour_weight
  bool judge_every_position = false;      // AppearanceOptions::judge_every_position
  bool relative_target = false;           // AppearanceOptions::relative_target
};

// The regression's target for a frame: eps*, or with `relative` eps* / eq. 8 (see
// AppearanceOptions::relative_target); the frame must be moving (speed > 0, height > dh).
double appearance_target(const SceneRecord& record, const FrameRecord& frame, bool relative);

struct AppearanceResult {
  int frames = 0;          // test frames
  int positives = 0;       // of them, with an obstacle in view (ground truth)
  int moving_frames = 0;   // test frames with a valid eps* while moving (NRMSE)
  double auc = 0.0;        // NaN when the test frames hold one class only
  double auc_vs_eps = 0.0; // against eps* > threshold on the moving frames (NaN with one class)
  double nrmse = 0.0;      // NaN with fewer than 2 moving frames
  Confusion confusion;     // eps-hat > appearance_threshold against the ground truth
  Confusion confusion_eps_threshold;  // eps-hat > threshold (the paper's rule) against the same
  double appearance_threshold = 0.0;  // the model's, applied in `confusion`
  double threshold = 0.0;             // the model's median eps* threshold (the paper's rule)
  double naive_bayes_error = 0.0;  // NaN without a classifier
  // Against its own kind of label: eps* > threshold on the moving test frames (NaN without a
  // classifier or such frames).
  double naive_bayes_label_error = 0.0;
  double mean_entropy = 0.0;       // bits; NaN without a classifier
  std::vector<RocPoint> roc;       // empty when AUC is NaN
  std::vector<double> eps_hat;     // per test frame, in test order
  std::vector<double> entropy;     // per test frame (NaN without a classifier)
};

// The appearance options of the loop's parameters: its dictionary, regression and classifier,
// and its K (texton_patches) for the training and the test histograms.
AppearanceOptions appearance_options(const SslParams& ssl);

// Every frame of records[scene].
std::vector<FrameRef> all_frames(const std::vector<SceneRecord>& records, int scene);
// The paper's K-fold 1: each scene's frames dealt at random (a permutation drawn from `seed`
// and the scene's index) into `k` folds of (nearly) equal size; fold i tests on its share of
// every scene and trains on the rest.
std::vector<Fold> kfold_random(const std::vector<SceneRecord>& records,
                               const std::vector<int>& scenes, int k, std::uint64_t seed);
// A stricter K-fold 1: each scene cut into `k` contiguous blocks in time; fold i tests on block
// i of every scene (its neighbouring frames, nearly identical views, are then not in training).
std::vector<Fold> kfold_blocks(const std::vector<SceneRecord>& records,
                               const std::vector<int>& scenes, int k);
// Fold i tests on scene scenes[i] and trains on the others (the paper's K-fold 2).
std::vector<Fold> leave_one_scene_out(const std::vector<SceneRecord>& records,
                                      const std::vector<int>& scenes);
// The first `fraction` of each scene's frames (in time order) train, the rest test.
Fold time_split(const std::vector<SceneRecord>& records, const std::vector<int>& scenes,
                double fraction, const std::string& name);

// Throws Error when the training frames give no dictionary (too few distinct patches) or fewer
// than 2 regression samples.
AppearanceModel train_appearance(const std::vector<SceneRecord>& records,
                                 const std::vector<FrameRef>& train,
                                 const AppearanceOptions& options);
AppearanceResult test_appearance(const AppearanceModel& model,
                                 const std::vector<SceneRecord>& records,
                                 const std::vector<FrameRef>& test);

// The normalised texton histogram of a frame's atlas patches under `dictionary`: the first
// `patches` of them (0 = all).
class AtlasHistograms {
 public:
  explicit AtlasHistograms(const TextonDictionary& dictionary, int patches = 0);
  const std::vector<float>& histogram(const SceneRecord& record, int frame);
  // The texton of each patch of the last histogram() call, in atlas order.
  const std::vector<std::uint16_t>& labels() const { return labels_; }

 private:
  TextonDictionary dictionary_;
  int patches_ = 0;
  int used_ = 0;
  std::unique_ptr<TextonStage> stage_;
  Shape configured_{};
  std::vector<PatchPosition> positions_;
  std::vector<std::uint16_t> labels_;
  std::vector<float> histogram_;
};

}  // namespace landsight::eval
