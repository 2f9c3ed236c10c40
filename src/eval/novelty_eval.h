// "Does the model know it is somewhere new?": the Naive Bayes entropy (the paper's signal) and
// landsight's novelty (landsight/novelty.h) as detectors of frames unlike the training frames,
// scored by the AUC of separating such frames from held-out frames of the training environment.
//
//  - Other environment: a model trained on the first train_fraction of every scene of one
//    environment (as section 4's) judges the rest of those scenes (negatives) and every frame of
//    the other environment (positives).
//  - Unseen scenes (K-fold 2): per environment and scene, a model trained on the first
//    train_fraction of the environment's other scenes judges the rest of them (negatives) and
//    every frame of the left-out scene (positives); AUCs averaged over the scenes.
// Measured (18 built-in scenes, paper preset, seed 1, 1000 patches per frame):
//   trained on  unfamiliar            AUC entropy  AUC novelty  novelty > 1.2: held-out / unfamiliar
//   indoor      outdoor frames        0.17         0.97         0.0 % / 59.5 %
//   indoor      unseen scenes (K2)    0.45         0.64         0.1 % / 22.3 %
//   outdoor     indoor frames         0.35         0.96         0.0 % / 74.5 %
//   outdoor     unseen scenes (K2)    0.59         0.64         0.3 % / 10.9 %
// Positives score high when a detector works: the entropy and the novelty both rise on
// unfamiliar ground by design, so an AUC under 0.5 means the signal points the wrong way.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/appearance_eval.h"
#include "eval/scene_record.h"

namespace landsight::eval {

struct EvalOptions;  // eval/experiments.h

struct NoveltyRow {
  std::string train_environment;
  std::string test;            // "other environment (<name>)" or "unseen scenes (K-fold 2)"
  int folds = 1;               // models behind the row (K-fold 2: one per scene)
  int own_frames = 0;          // held-out frames of the training environment (summed over folds)
  int novel_frames = 0;        // frames of the other environment / left-out scenes
  double auc_entropy = 0.0;    // mean over folds (NaN where no fold had a classifier)
  double auc_novelty = 0.0;
  double mean_entropy_own = 0.0, mean_entropy_novel = 0.0;  // bits
  double median_novelty_own = 0.0, median_novelty_novel = 0.0;
  double p95_novelty_own = 0.0;  // 95th percentile on the held-out frames
  double own_above = 0.0;      // share of own held-out frames with novelty > threshold
  double novel_above = 0.0;    // share of novel frames with novelty > threshold
};

// One model's signals (trained on `train`, as the loop's model: the appearance options and the
// preset's ssl.novelty): the entropy and the novelty of the held-out familiar frames `own` and of
// the unfamiliar frames `novel`, in frame order.
struct NoveltyScores {
  std::vector<double> entropy_own, entropy_novel, novelty_own, novelty_novel;
  bool classifier = false;  // the entropies are NaN without one
};
NoveltyScores novelty_scores(const std::vector<SceneRecord>& records, const std::vector<FrameRef>& train,
                             const std::vector<FrameRef>& own, const std::vector<FrameRef>& novel,
                             const EvalOptions& options);
// The same under `model`, already trained on `train` with options.appearance.
NoveltyScores novelty_scores(const std::vector<SceneRecord>& records, const AppearanceModel& model,
                             const std::vector<FrameRef>& train, const std::vector<FrameRef>& own,
                             const std::vector<FrameRef>& novel, const EvalOptions& options);
// The AUC of telling `novel` (positives) from `own` by the score; NaN when either is empty or a
// score is not finite.
double separation_auc(const std::vector<double>& own, const std::vector<double>& novel);
// The share of `v` above `threshold` (NaN for none).
double share_above(const std::vector<double>& v, double threshold);

// Both experiments for every environment (K-fold 2 where it has at least 3 scenes); `threshold`
// is the novelty the shares count above (the preset's ssl.max_novelty). options.jobs models at a
// time; the result does not depend on it.
std::vector<NoveltyRow> novelty_experiments(const std::vector<SceneRecord>& records,
                                            const EvalOptions& options, double threshold);

// The report's section and its JSON.
std::string novelty_markdown(const std::vector<NoveltyRow>& rows, double threshold);
nlohmann::json novelty_json(const std::vector<NoveltyRow>& rows, double threshold);

}  // namespace landsight::eval
