// `landsight eval`: the paper's experiments on rendered scenes and on the real sequence
// (METHOD.md "Evaluation"; the list), computed into one EvalResults.
//
//  - Detection from eps* (paper Table II): per scene, over the moving frames with a valid fit,
//    eps* > threshold (eq. 8 with the scene's dh, at least the preset's floor) against the ground
//    truth label; also the AUC of eps* itself.
//  - Appearance per scene (Table III): first train_fraction of the frames train, the rest test.
//  - K-fold 1 (Table IV): per environment, each scene's frames dealt at random into k folds
//    (the paper's protocol); also the stricter variant with k contiguous blocks in time. K-fold 2:
//    per environment, leave one scene out.
//  - Two environments: trained on one environment (its first train_fraction), tested on the
//    rest of it and on all of the other.
//  - Flow accuracy: endpoint error of every tracked corner against the ground-truth flow.
//  - The real sequence (real_sequence.h).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "eval/appearance_eval.h"
#include "eval/real_sequence.h"
#include "eval/novelty_eval.h"
#include "eval/scene_record.h"
#include "eval/scoring.h"

namespace landsight::eval {

struct EvalOptions {
  RecordOptions record;
  AppearanceOptions appearance;
  synth::TextureSearch textures;
  int kfold = 9;
  std::uint64_t kfold_seed = 1;  // the random K-fold 1 folds
  double train_fraction = 0.8;
  RealSequenceOptions real;
  // Threads for the scenes (rendered and flown) and the appearance folds. Results do not
  // depend on it: every scene and fold is independent, and results are merged in a fixed order.
  int jobs = 2;
};

struct DetectionRow {
  int scene = 0;
  int frames = 0;        // moving frames with a valid fit
  int positives = 0;     // of them with an obstacle in view
  Confusion confusion;
  double auc_eps = 0.0;  // AUC of eps* against the label (NaN with one class)
  double median_threshold = 0.0;
  double median_eps_clear = 0.0;     // px/frame, frames without obstacle
  double median_eps_obstacle = 0.0;  // frames with one
  // Over the obstacle frames: the share of tracked corners on an obstacle, and the share of the
  // view the obstacles cover (the flow sees an obstacle only through its corners).
  double obstacle_corner_share = 0.0;
  double obstacle_view_share = 0.0;
};

struct FlowAccuracyRow {
  int scene = 0;
  long corners = 0;
  double median = 0.0, p95 = 0.0, mean = 0.0;  // px
};

// The patches per frame the defaults table measures: histograms of K patches at test time under
// the fold's model (trained with the preset's K), and the paper's 25 at training and test.
inline constexpr std::array<int, 4> kPatchSweep = {25, 100, 250, 1000};

struct PatchSweepPoint {
  int train_patches = 0;
  int test_patches = 0;
  double auc = 0.0;           // of eps-hat against the ground truth, every test frame
  LandingScore grid_landing;  // the hovering strategy, every test frame
};

struct FoldResult {
  std::string name;
  int train_frames = 0;
  int samples = 0;
  AppearanceResult result;
  // K-fold 1 and 2 only (scoring.h): the test keyframes segmented, the hovering landing per
  // scene (index = scene; empty elsewhere).
  std::vector<SegmentedScene> segmented;
  std::vector<LandingScore> grid_landing;
  std::vector<LandingScore> grid_landing_lowest;  // the same with the paper's rule, the lowest cell
  // The same keyframes' still-frame eps-hat, judged as the preset judges (AppearanceOptions::
  // judge_every_position) and from K random patches (the same when the preset judges K).
  KeyframeJudgements keyframes, keyframes_sampled;
  std::vector<LandingScore> grid_landing_sampled;  // grid_landing from K random patches
  // K-fold 2 only: the appearance patches per frame measured (kPatchSweep).
  std::vector<PatchSweepPoint> patch_sweep;
};

// Segmentation and landing scored against the renderer's truth (scoring.h), per scene.
struct SceneScores {
  int keyframes = 0;
  WindowScores kfold1;                 // position stride 1
  WindowScores kfold2;
  std::array<double, kPositionStrides.size()> kfold1_stride_auc{};  // per position stride
  double kfold1_auc = 0.0, kfold2_auc = 0.0;
  LandingScore grid_kfold1, grid_kfold2;  // hovering, appearance
  LandingScore grid_kfold1_lowest, grid_kfold2_lowest;  // the same, the paper's lowest cell
  FlyingLanding flying;                   // eps* waypoint
};

struct Experiment {
  std::string name;          // e.g. "kfold1/outdoor"
  std::string environment;
  std::vector<FoldResult> folds;
  double mean_auc = 0.0, mean_nrmse = 0.0, mean_entropy = 0.0;  // over folds with a value
  double mean_auc_vs_eps = 0.0;      // AUC against eps* > threshold, mean over folds
  std::vector<RocPoint> pooled_roc;  // ROC of every fold's test frames together
  double pooled_auc = 0.0;
  // K-fold 2: per point of the folds' patch sweeps, the mean AUC over the folds and the
  // landing scores summed.
  std::vector<PatchSweepPoint> patch_sweep;
  // K-fold 1 and 2: the AUC of the keyframes' still-frame eps-hat (FoldResult::keyframes), mean
  // over the folds with both classes, as the preset judges and from K random patches.
  double keyframe_auc = 0.0, keyframe_auc_sampled = 0.0;
  int keyframes = 0;
};

struct TransferRow {
  std::string train_environment;
  std::string test_environment;
  bool same = false;
  AppearanceResult result;
  // The self-supervised labels' own error: (FP + FN) / n of eps* > threshold against the ground
  // truth over the training frames that gave samples (the Naive Bayes learns these labels).
  double training_label_error = 0.0;
};

struct EvalResults {
  std::vector<SceneRecord> records;
  std::vector<DetectionRow> detection;
  std::vector<FoldResult> per_scene;  // Table III, one per scene (name = scene name)
  std::vector<AppearanceModel> per_scene_models;  // the models of per_scene (segmentation plots)
  std::vector<Experiment> kfold1, kfold2;  // kfold1: random folds (the paper's)
  std::vector<Experiment> kfold1_blocks;   // K-fold 1 in blocks of time
  std::vector<TransferRow> transfer;
  std::vector<NoveltyRow> novelty;  // the entropy and the novelty as detectors (novelty_eval.h)
  std::vector<FlowAccuracyRow> flow_accuracy;
  std::vector<SceneScores> scores;  // per scene
  RealSequenceResult real;
  // Measured, so different in every run (the report keeps them in their own file):
  StageTimes times;               // flow half over every scene
  // ms per frame of the exact map per position stride (kPositionStrides; scoring.h), NaN when
  // not measured.
  std::array<double, kPositionStrides.size()> position_stride_ms{};
  // ms per frame of labelling the patches of a frame and its 3x3 cells (10 K) per K of
  // kPatchSweep, NaN when not measured.
  std::array<double, kPatchSweep.size()> patch_sweep_ms{};
  double render_seconds = 0.0;
  double total_seconds = 0.0;
};

struct SceneInput {
  synth::Scene scene;
  std::string file;
};

using Progress = std::function<void(const std::string&, int, int)>;

// Checks the options that do not depend on the scenes; throws Error naming the bad one.
void validate_options(const EvalOptions& options);

// Renders and flies scenes[indices[k]] into result k, options.jobs scenes at a time (the work
// units of a sweep: `landsight eval --shard` records a share of them). Throws Error for a bad
// scene or preset (the lowest failing index's error, whatever the number of jobs).
std::vector<SceneRecord> record_scenes(const std::vector<SceneInput>& scenes,
                                       const std::vector<int>& indices, const EvalOptions& options,
                                       const Progress& progress);

// Every experiment on the records of all the scenes (in scene order) and the real sequence's
// result: what run_evaluation does after recording. The appearance folds run options.jobs at a
// time; results are identical for any number of jobs.
EvalResults analyse(std::vector<SceneRecord> records, RealSequenceResult real,
                    const EvalOptions& options, const Progress& progress);

// record_scenes over every scene, evaluate_real_sequence, analyse. Progress: (stage text,
// done, total). Throws Error for bad options or scenes.
EvalResults run_evaluation(const std::vector<SceneInput>& scenes, const EvalOptions& options,
                           const Progress& progress);

}  // namespace landsight::eval
