// The end-to-end checks on the rendered flights of scenes/ (labelled "slow": about five
// minutes of CPU; the release test run has them, the sanitizer run skips them). They need the
// texture photographs that scripts/fetch-textures.sh fetches (install-deps runs it): the scenes'
// textures were paired by the photographs' corner strength (scenes/README.md), so with the
// procedural fallback the numbers below do not apply, and the tests skip, saying so.
//
// Asserted: the targets, where the evaluation (results/paper-experiments.md, the paper
// preset, seed 1) meets them, and a margin under what it measured elsewhere:
//  - the flow-based detector (eps* > eq. 8 threshold, pooled over the moving frames): TP >= 0.9
//    at FP <= 0.25 in both environments (measured outdoor 0.97 / 0.16, indoor 0.95 / 0.13; with
//    seed 2 0.97 / 0.17 and 0.95 / 0.12);
//  - landsight's flow against the ground truth: median endpoint error < 0.05 px in every scene,
//    95th percentile < 1 px (corners whose window straddles an obstacle's edge make the tail);
//  - the appearance model learned from eps*, K-fold 1 mean AUC against the ground truth: with
//    the paper's random folds >= 0.78 in both environments (measured outdoor 0.81, indoor 0.84,
//    250 patches per frame); in blocks of time outdoor >= 0.75, indoor >= 0.6 (measured 0.79
//    and 0.68);
//  - the segmentation map (exact mode) against the renderer's masks, window AUC pooled per
//    environment (report section 8): K-fold 1 >= 0.83 (measured outdoor 0.88, indoor 0.92),
//    K-fold 2 >= 0.65 (0.73, 0.84);
//  - the landing strategies (section 9): the eps* waypoint free in >= 90 % of the stretches
//    (measured 100 % and 100 %), the appearance 3x3 grid's cell free in >= 80 % of the frames
//    with K-fold 1 models (93 %, 88 %) and >= 75 % with K-fold 2 (85 %, 86 %).
//  - the novelty (landsight/novelty.h) as a detector of the other environment: AUC >= 0.9
//    (measured 0.97 and 0.96 with 1000 patches per frame).
// The defaults are the `landsight` preset's.
#include <gtest/gtest.h>

#include <iostream>
#include <string>

#include "eval/experiments.h"
#include "io/preset_file.h"
#include "synth/builtin_scenes.h"

namespace landsight::eval {
namespace {

struct Outcome {
  bool photos = true;
  std::string missing;
  EvalResults results;
};

const Outcome& builtin_evaluation() {
  static const Outcome outcome = [] {
    Outcome o;
    const synth::TextureSearch search = synth::default_texture_search();
    synth::TextureLibrary probe(search);
    for (const synth::CatalogueEntry& e : synth::texture_catalogue()) {
      if (e.photo.empty()) continue;
      if (probe.get(e.name).source().rfind("photo:", 0) != 0) {
        o.photos = false;
        o.missing = e.photo;
        return o;
      }
    }
    EvalOptions options;
    options.record.preset = io::load_preset(io::kDefaultPreset);
    options.appearance = appearance_options(options.record.preset.ssl_params());
    options.textures = search;
    options.jobs = 2;
    std::vector<SceneInput> scenes;
    for (synth::NamedScene& s : synth::builtin_evaluation_scenes()) {
      scenes.push_back({std::move(s.scene), s.origin});
    }
    o.results = run_evaluation(scenes, options, {});
    return o;
  }();
  return outcome;
}

#define REQUIRE_PHOTOS()                                                                  \
  if (!builtin_evaluation().photos)                                                       \
  GTEST_SKIP() << "texture photograph " << builtin_evaluation().missing                   \
               << " not found: run scripts/fetch-textures.sh (the scenes are tuned to the " \
                  "photographs)"

Confusion pooled(const EvalResults& r, const std::string& environment) {
  Confusion c;
  for (const DetectionRow& d : r.detection) {
    if (r.records[static_cast<std::size_t>(d.scene)].environment != environment) continue;
    c.tp += d.confusion.tp;
    c.fp += d.confusion.fp;
    c.tn += d.confusion.tn;
    c.fn += d.confusion.fn;
  }
  return c;
}

TEST(EvalBuiltinScenes, FlowDetector) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  ASSERT_EQ(r.records.size(), 18u);
  const Confusion out = pooled(r, "outdoor"), in = pooled(r, "indoor");
  std::cout << "outdoor: TP " << out.tp_rate() << " FP " << out.fp_rate() << "; indoor: TP "
            << in.tp_rate() << " FP " << in.fp_rate() << "\n";
  EXPECT_GE(out.tp_rate(), 0.9);
  EXPECT_LE(out.fp_rate(), 0.25);
  EXPECT_GE(in.tp_rate(), 0.9);
  EXPECT_LE(in.fp_rate(), 0.25);
}

TEST(EvalBuiltinScenes, FlowEndpointError) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  for (const FlowAccuracyRow& a : r.flow_accuracy) {
    const std::string& name = r.records[static_cast<std::size_t>(a.scene)].name;
    EXPECT_GT(a.corners, 5000) << name;
    EXPECT_LT(a.median, 0.05) << name;
    EXPECT_LT(a.p95, 1.0) << name;
  }
}

TEST(EvalBuiltinScenes, AppearanceKFold1) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  ASSERT_EQ(r.kfold1.size(), 2u);
  ASSERT_EQ(r.kfold1_blocks.size(), 2u);
  // The paper's protocol: random folds.
  for (const Experiment& e : r.kfold1) {
    std::cout << e.name << ": mean AUC " << e.mean_auc << " (vs eps* " << e.mean_auc_vs_eps
              << "), pooled " << e.pooled_auc << "\n";
    // Learning log(eps* + c) (the default): 0.92 / 0.86 here; learning eps*, 0.86 / 0.84.
    EXPECT_GE(e.mean_auc, 0.83) << e.name;
  }
  // Blocks of time: harder (a test frame's neighbours are not in training).
  for (const Experiment& e : r.kfold1_blocks) {
    std::cout << e.name << ": mean AUC " << e.mean_auc << ", pooled " << e.pooled_auc << "\n";
    EXPECT_GE(e.mean_auc, e.environment == "outdoor" ? 0.75 : 0.6) << e.name;
  }
}

// Pooled over the scenes of an environment.
struct PooledScores {
  WindowScores kfold1, kfold2;
  LandingScore grid1, grid2, flying;
};

PooledScores pooled_scores(const EvalResults& r, const std::string& environment) {
  PooledScores p;
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    if (r.records[i].environment != environment) continue;
    const SceneScores& s = r.scores[i];
    p.kfold1.append(s.kfold1);
    p.kfold2.append(s.kfold2);
    p.grid1.add(s.grid_kfold1);
    p.grid2.add(s.grid_kfold2);
    p.flying.add(s.flying.stretches);
  }
  return p;
}

TEST(EvalBuiltinScenes, SegmentationWindows) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  ASSERT_EQ(r.scores.size(), r.records.size());
  for (const std::string env : {"outdoor", "indoor"}) {
    const PooledScores p = pooled_scores(r, env);
    std::cout << env << ": segmentation window AUC, K-fold 1 " << p.kfold1.auc() << " ("
              << p.kfold1.positive.size() << " obstacle / " << p.kfold1.negative.size()
              << " clear windows), K-fold 2 " << p.kfold2.auc() << "\n";
    EXPECT_GT(p.kfold1.positive.size(), 5000u) << env;
    EXPECT_GT(p.kfold1.negative.size(), 5000u) << env;
    // At the defaults 0.97 / 0.90 (K-fold 1) and 0.92 / 0.82 (K-fold 2), indoor / outdoor.
    EXPECT_GE(p.kfold1.auc(), 0.87) << env;
    EXPECT_GE(p.kfold2.auc(), 0.78) << env;
  }
}

TEST(EvalBuiltinScenes, LandingSafeRate) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  for (const std::string env : {"outdoor", "indoor"}) {
    const PooledScores p = pooled_scores(r, env);
    std::cout << env << ": landing free, eps* waypoint " << p.flying.free << "/" << p.flying.chosen
              << ", grid K-fold 1 " << p.grid1.free << "/" << p.grid1.chosen << ", K-fold 2 "
              << p.grid2.free << "/" << p.grid2.chosen << "\n";
    EXPECT_GT(p.flying.chosen, 30) << env;
    EXPECT_GT(p.grid1.chosen, 150) << env;
    EXPECT_GE(p.flying.rate(), 0.9) << env;
    // At the defaults (every patch position judged) 96 / 95 % (K-fold 1) and 95 / 95 % (K-fold
    // 2), indoor / outdoor; from 250 random patches per cell it was 96 / 93 % and 94 / 94 %.
    EXPECT_GE(p.grid1.rate(), 0.9) << env;
    EXPECT_GE(p.grid2.rate(), 0.9) << env;
  }
}

// Still frames judged as the preset judges them (every patch position) on the keyframes, the
// frames the recording keeps whole, against the same keyframes judged from 250 random patches
// under the same models. Measured on unseen scenes (K-fold 2), indoor / outdoor: 0.949 / 0.937
// against 0.898 / 0.845 (the target 0.9).
TEST(EvalBuiltinScenes, StillFramesJudgedEveryPosition) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  ASSERT_EQ(r.kfold2.size(), 2u);
  for (const Experiment& e : r.kfold2) {
    std::cout << e.name << ": keyframes " << e.keyframes << ", AUC every position " << e.keyframe_auc
              << ", 250 random patches " << e.keyframe_auc_sampled << "\n";
    EXPECT_GT(e.keyframes, 200) << e.name;
    EXPECT_GE(e.keyframe_auc, 0.9) << e.name;
    EXPECT_GT(e.keyframe_auc, e.keyframe_auc_sampled) << e.name;
  }
}

// "Somewhere new": the novelty separates the other environment's frames from held-out frames
// of the training environment (measured AUC 0.97 indoor-trained, 0.96 outdoor-trained; the
// issue's target 0.8), where the paper's entropy points the wrong way (measured 0.17 and 0.35:
// it falls on unfamiliar ground). Unseen scenes of the same environment are harder (K-fold 2,
// measured 0.64 in both): asserted only to lie above chance.
TEST(EvalBuiltinScenes, NoveltyDetectsTheOtherEnvironment) {
  REQUIRE_PHOTOS();
  const EvalResults& r = builtin_evaluation().results;
  ASSERT_EQ(r.novelty.size(), 4u);
  int other = 0;
  for (const NoveltyRow& row : r.novelty) {
    std::cout << row.train_environment << " / " << row.test << ": AUC novelty " << row.auc_novelty
              << ", entropy " << row.auc_entropy << "\n";
    if (row.test.rfind("other environment", 0) == 0) {
      ++other;
      EXPECT_GE(row.auc_novelty, 0.9) << row.train_environment;
      EXPECT_GT(row.auc_novelty, row.auc_entropy + 0.3) << row.train_environment;
    } else {
      EXPECT_GE(row.auc_novelty, 0.55) << row.train_environment;
    }
  }
  EXPECT_EQ(other, 2);
}

}  // namespace
}  // namespace landsight::eval
