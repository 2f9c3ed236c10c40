// Parameter presets: every stage's parameters, the camera and the roughness threshold, loaded
// from TOML (presets/*.toml, embedded into the library, or a file), then adjusted with
// "section.key=value" overrides (the CLI's --set).
//
// TOML layout (every key optional; a missing key keeps the built-in default of its struct):
//   name, description                                   strings
//   [fast]      threshold (int), nonmax (bool)
//   [select]    min_distance (px), max_corners (int, 0 = no limit), grid_cols, grid_rows
//               (spatial budget cells, 1..64)
//   [lk]        window (odd int), levels, max_iterations, epsilon (px), min_eigenvalue,
//               max_points
//   [fit]       model ("quadratic" | "linear"), hypotheses, inlier_threshold (px), max_points
//   [camera]    fx, fy, cx, cy (px; negative cx/cy = image centre), fps (frames/s)
//   [threshold] dh (m)
//   [ssl]       the self-supervised loop (landsight/ssl_loop.h SslParams), flat keys:
//               texton_patches (K per image and per grid cell), dictionary_frames, min_samples,
//               retrain_interval, holdout_fraction, max_nrmse, max_entropy (bits),
//               max_novelty (0 = off), entropy_frames, min_speed (m/s), fixed_threshold (px/frame), min_threshold
//               (px/frame), flow_in_appearance (bool), calibrate_threshold (bool), ground_scale (bool), grid_rows,
//               grid_cols, grid_neighbour_weight, seed; dictionary learning: format ("grey" | "bgr" | "yuv" | "uyvy"),
//               textons, patch_size (px), patches_per_image, patch_budget, schedule
//               ("constant" | "decaying" | "running_mean"), alpha, half_life (updates), init ("first_distinct" |
//               "random_patches"), dictionary_seed; ridge, features ("histogram" | "sqrt": what the
//               regression is linear in, landsight/regression.h), target ("linear" | "log": what
//               it learns, eps* or log(eps* + c)); Naive Bayes: naive_bayes_density
//               ("histogram" | "gaussian"), naive_bayes_bins, variance_floor_fraction, min_variance
//   [segment]   window (px), stride (px), patches (per window, sampled mode), mode
//               ("sampled" | "exact"), seed
// An unknown section or key is an error naming it and the file (a typo must not silently keep
// a default). A value of the wrong type is an error. After loading and after each set of
// overrides the whole preset is validated.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "landsight/camera.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/flow_geometry.h"
#include "landsight/flow_pipeline.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/ssl_loop.h"

namespace landsight::io {

struct Preset {
  std::string name;
  std::string description;
  FastParams fast;
  SelectParams select;
  LkParams lk;
  FitParams fit;
  Intrinsics camera;
  double fps = 60.0;  // frames/s: the frame interval when no log gives times
  RoughnessThresholdParams threshold;
  // The loop's parameters. ssl.threshold is not read from [ssl]: ssl_params() copies
  // `threshold` above into it, so [threshold] stays the one place for dh.
  SslParams ssl;
  SegmentParams segment;
  // `ssl` with threshold filled in from [threshold]: what SelfSupervisedLoop::configure takes.
  SslParams ssl_params() const;
  // Validates every struct; throws Error naming the bad field.
  void validate() const;
};

// The preset every entry point uses when none is named (the CLI, the C API, Python, `eval`):
// landsight's measured defaults. "paper" is the paper's settings, "ardrone2" the flown code's.
inline constexpr const char* kDefaultPreset = "landsight";

// Names of the embedded presets ("landsight", "paper", "ardrone2", ...), sorted.
std::vector<std::string> preset_names();

// `name_or_path`: an embedded preset's name, or a path to a .toml file (anything containing '/'
// or ending in ".toml"). Throws Error for an unknown name (listing the known ones), a missing
// file, TOML syntax errors (with line and column), unknown keys and invalid values.
Preset load_preset(std::string_view name_or_path);

// Parses TOML text; `source` names it in messages.
Preset parse_preset(std::string_view toml_text, const std::string& source);

// Applies "section.key=value", e.g. "fast.threshold=30", "fit.model=linear",
// "fast.nonmax=false". Throws Error for a malformed assignment, an unknown key (listing the
// valid keys) or a value that is not of the key's type. Does not validate: call
// Preset::validate() after the last override.
void apply_override(Preset& preset, std::string_view assignment);

// The flow pipeline's stage parameters and camera from `preset` (backends scalar and seed 1 as
// FlowConfig's defaults: the caller picks them).
FlowConfig flow_config(const Preset& preset);

// Every "section.key" a preset accepts, in table order (for help texts and messages).
std::vector<std::string> preset_keys();

}  // namespace landsight::io
