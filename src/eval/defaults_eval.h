// Defaults: every setting of the preset measured against its alternatives, quality against cost
// (`landsight eval --defaults`).
//
// One row per value of one setting, every other setting at the preset's. The settings: the
// corners and their grid, the appearance patches per frame (training and prediction alike),
// the textons, what the regression is linear in (q or sqrt(q)) and what it learns (eps* or
// log(eps* + c)), the patch size, the
// segmentation window and its stride; and, as the noise floor
// the other rows are read against, the preset itself with its dictionaries learnt from other
// random samples of the same frames' patches. Per row:
//
//  - the flow detector on the evaluation scenes, per environment: TP / FP of eps* > threshold
//    (the moving frames with a valid fit, pooled over the environment's scenes);
//  - appearance on unseen flights (K-fold 2, leave one scene out, per environment): the mean
//    over the folds of eps-hat's AUC on still frames against the renderer's truth, the pooled
//    AUC of the segmentation windows (scoring.h) and the hovering landing's free share;
//  - the hard scenes (scenes/hard/), each judged by a model trained on every evaluation scene of
//    its environment: the flow detector's TP / FP, eps-hat's AUC, the window AUC;
//  - the cost on this machine's fastest CPU backend, ms per frame at the scenes' size: the flow
//    half (the corner rows), the judge's texton work of 10 K patches (the frame's K and K per
//    cell of the 3x3 grid; the appearance rows), the exact map (the segmentation rows); and the
//    per-frame pipeline, flow half plus texton work, against the preset's budget.
//
// The corner and patch-size rows need their own recording (other eps*, other atlas patches):
// every scene is rendered once and recorded under each of them (record_scene_variants).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "eval/experiments.h"
#include "eval/scoring.h"
#include "landsight/metrics.h"

namespace landsight::eval {

// The per-frame pipeline's budget the defaults are held to: flow half plus the judge's texton
// work at 320x240 on the fastest CPU backend of the machine that measures them.
inline constexpr double kFrameBudgetMs = 2.0;

// One value of one setting: the preset overrides (section.key=value) that give it.
struct DefaultsSetting {
  std::string setting;  // "corners", "appearance patches", "textons", "patch size", ...
  std::string value;    // as the table shows it, e.g. "25 over 5x5"
  std::vector<std::string> overrides;
  bool paper = false;   // the paper's value
  // Not a setting but the noise floor: the dictionary learnt from another random sample of the
  // same frames' patches (AppearanceOptions::dictionary_offset), everything else the preset's.
  int dictionary_offset = 0;
};

// The settings the experiment measures, in table order.
std::vector<DefaultsSetting> defaults_settings();

struct DefaultsEnvironment {
  std::string environment;
  Confusion flow;                 // pooled over the environment's evaluation scenes
  double auc = 0.0;               // K-fold 2, mean over the folds (NaN: none with two classes)
  double window_auc = 0.0;        // K-fold 2, pooled windows
  LandingScore grid;              // K-fold 2, summed
};

struct DefaultsHard {
  std::string scene;
  Confusion flow;
  double auc = 0.0;
  double window_auc = 0.0;
};

struct DefaultsRow {
  DefaultsSetting setting;
  bool preset_value = false;       // the overrides leave the preset as it is
  std::vector<DefaultsEnvironment> environments;  // in name order
  std::vector<DefaultsHard> hard;                 // in the order given
  // ms per frame on the fastest CPU backend (see above); NaN when not measured.
  double flow_ms = 0.0;    // the flow half
  double texton_ms = 0.0;  // the judge's texton work, 10 K patches
  double frame_ms = 0.0;   // flow_ms + texton_ms: the per-frame pipeline
  double map_ms = 0.0;     // the exact segmentation map
};

struct DefaultsResult {
  std::vector<DefaultsRow> rows;
  std::vector<std::string> scenes, hard_scenes;
  int frames = 0;             // rendered frames of every scene
  double total_seconds = 0.0;
};

// Runs the experiment: `scenes` the evaluation scenes, `hard` the hard ones (may be empty).
// options.record.preset is the preset every row starts from. Throws Error for a bad setting
// (one the preset's validation refuses) or scene.
DefaultsResult defaults_experiment(const std::vector<SceneInput>& scenes,
                                   const std::vector<SceneInput>& hard, const EvalOptions& options,
                                   const Progress& progress);

// OUTDIR/defaults-experiments.md and .json, each written atomically. `command`: the command
// line; `budget_ms`: the per-frame budget the table is held against.
void write_defaults_report(const std::filesystem::path& outdir, const DefaultsResult& result,
                           const std::string& preset, const std::string& command,
                           double budget_ms);

}  // namespace landsight::eval
