// One rendered scene, flown and measured: per frame the flow half's output beside the ground
// truth, and a fixed set of appearance patches kept for the appearance experiments.
//
// Appearance patches: per frame, `appearance_patches` positions drawn uniformly over the whole
// frame (draw_patch_positions, seed + frame index); their pixels are copied side by side into
// one atlas row per frame (patch i of frame f at x = i * patch, y = f * patch). Every appearance
// experiment learns dictionaries and computes histograms from these patches only, so the folds
// of an experiment can learn their own dictionaries without keeping every frame.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io/preset_file.h"
#include "landsight/image.h"
#include "landsight/stage_times.h"
#include "synth/scene.h"
#include "synth/texture.h"

namespace landsight::eval {

struct RecordOptions {
  io::Preset preset;               // flow parameters, threshold, ssl (min_speed, min_threshold)
  int appearance_patches = 1000;   // per frame
  int frames = 0;                  // 0 = the scene's whole flight
  std::uint64_t seed = 1;          // added to the scene's seed (render noise) and the RNG seeds
  int keyframes = 4;               // full frames kept for segmentation plots (evenly spread)
};

struct FrameRecord {
  int index = 0;
  double time = 0.0;
  double height = 0.0;            // m
  double speed = 0.0;             // m/s, horizontal
  bool moving = false;            // speed >= ssl.min_speed: eps* is meaningful
  bool flow_valid = false;        // the fit of the pair (previous frame, this frame) is valid
  double eps_star = 0.0;          // px/frame
  double divergence = 0.0;        // 1/s (fit)
  double true_divergence = 0.0;   // -vz / h, 1/s
  double threshold = 0.0;         // px/frame: eq. 8 (scene dh), at least the scene's min_threshold
  double obstacle_fraction = 0.0; // ground truth
  bool obstacle = false;          // ground truth label: obstacle_fraction >= min_fraction
  int corners = 0;
  int tracked = 0;
  int tracked_on_obstacles = 0;   // tracked corners whose pixel in the first frame sees an obstacle
};

struct SceneRecord {
  std::string name;
  std::string environment;
  std::string file;
  synth::Scene scene;
  std::vector<FrameRecord> frames;  // frame 0 has no flow (flow_valid false)
  int patch_size = 6;
  int patches_per_frame = 0;
  Image atlas;                      // frames.size() * patch rows, patches_per_frame * patch cols
  std::vector<double> endpoint_errors;  // px, every tracked corner of every pair vs ground truth
  std::vector<std::pair<int, Image>> keyframes;  // (frame index, BGR frame)
  std::map<std::string, std::string> texture_sources;
  StageTimes times;                 // the flow half
  double render_seconds = 0.0;
};

// Renders the scene and runs the flow pipeline on it (scalar backends: the reference). Throws
// Error for a bad preset or scene.
SceneRecord record_scene(const synth::Scene& scene, const std::string& file,
                         const synth::TextureSearch& textures, const RecordOptions& options);

// The view of frame f's atlas row (patches_per_frame patches side by side).
ImageView atlas_row(const SceneRecord& record, int frame);

}  // namespace landsight::eval
