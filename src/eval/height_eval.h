// Height: how a model trained at one height judges frames at another (`landsight eval
// --heights F,...`).
//
// eps* depends on height and speed (paper eq. 8: an obstacle of height H seen from height h at
// speed V gives about V f H / (h (h - H)) px/s), and the ground's texture shrinks in the image
// as the camera climbs (a 6 px patch covers h / f * 6 m of ground). So a model trained at one
// height meets other eps* values and other histograms at another. The experiment flies every
// scene again with its flight's heights multiplied by each factor (same path, speed, obstacles,
// textures and seed), and per environment:
//
//  - trained at 1x (the first train_fraction of every scene, as section 4 of the report),
//    judged on the rest of every scene flown at the factor: eps-hat's AUC against the truth,
//    TP/FP of eps-hat > the training threshold, NRMSE against that flight's eps*;
//  - the same, learning eps* relative to eq. 8 (AppearanceOptions::relative_target: eps* / du,
//    about H / dh for any height and speed), decided against the training threshold in du;
//  - the same model on the flight at the factor judged at the 1x ground scale: its frames
//    resampled by the factor before the patches are cut (RecordOptions::appearance_scale), what
//    the loop and `landsight predict --height` do with the model's reference height
//    (SslParams::ground_scale, JudgeParams::ground_scale) on a flight at constant height;
//  - the reference: trained and judged at the factor (the first part / the rest of those
//    flights), what a model learnt at that height gives;
//  - the flow's own detection at that height (eps* > that frame's threshold);
//  - the novelty (the loop's "learn again" signal) of those frames under the 1x model.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "eval/appearance_eval.h"
#include "eval/experiments.h"
#include "eval/scene_record.h"
#include "synth/scene.h"

namespace landsight::eval {

// The least clearance, m, between the camera's lowest point and the tallest obstacle that a
// scaled flight must keep (the renderer draws no camera inside an obstacle).
inline constexpr double kHeightClearance = 0.5;

// The scene with every height of its flight (start and the vertical and move segments' targets)
// multiplied by `factor`; its name gets "@<factor>x". Throws Error naming the scene when the
// factor is not finite and > 0, or when the scaled flight comes within kHeightClearance of its
// tallest obstacle.
synth::Scene scale_flight_height(const synth::Scene& scene, double factor);

struct HeightRow {
  std::string environment;
  double factor = 1.0;
  double median_height = 0.0;  // m, the test frames
  Confusion flow;              // eps* > the frame's threshold vs the truth (moving, valid fit)
  AppearanceResult trained_here;  // trained and tested at this factor
  AppearanceResult plain;         // trained at 1x, eps* as the target
  AppearanceResult relative;      // trained at 1x, eps* / eq. 8 as the target
  AppearanceResult rescaled;      // trained at 1x, judged at the 1x ground scale
  // Does the loop see that it should learn again? The novelty under the 1x model (the loop's
  // signal, novelty_eval.h): the AUC of telling these test frames from the held-out 1x frames
  // (NaN at 1x, where they are the same frames), and the share of them above ssl.max_novelty.
  double novelty_auc = 0.0;
  double novelty_above = 0.0;
};

// `records[i]` was flown at height factor `factor_of[i]`; every scene is there at factor 1 and at
// each of `factors` (the same scenes, in the same order, per factor). One row per environment and
// factor (1 included, first), options.jobs rows at a time; the rows do not depend on it.
// `rescaled[i]`: records[i]'s flight recorded with appearance_scale = factor_of[i] (unused, and
// may be empty, at factor 1).
std::vector<HeightRow> height_experiment(const std::vector<SceneRecord>& records,
                                         const std::vector<SceneRecord>& rescaled,
                                         const std::vector<double>& factor_of,
                                         const std::vector<double>& factors,
                                         const EvalOptions& options);

// Every scene of `scenes` (scenes[i] flown at factor_of[i]) rendered once and recorded as it is
// (out.first) and, at a factor other than 1, with appearance_scale = the factor (out.second);
// options.jobs scenes at a time.
std::pair<std::vector<SceneRecord>, std::vector<SceneRecord>> record_height_flights(
    const std::vector<SceneInput>& scenes, const std::vector<double>& factor_of,
    const EvalOptions& options, const Progress& progress);

// OUTDIR/height-experiments.md and .json, each written atomically. `command`: the command line;
// `max_novelty`: the preset's ssl.max_novelty (the novelty column's threshold).
void write_height_report(const std::filesystem::path& outdir, const std::vector<HeightRow>& rows,
                         const std::vector<SceneRecord>& records,
                         const std::vector<double>& factor_of, const std::string& command,
                         double max_novelty);

}  // namespace landsight::eval
