// One rendered scene, flown and measured: per frame the flow half's output beside the ground
// truth, and a fixed set of appearance patches kept for the appearance experiments.
//
// Appearance patches: per frame, `appearance_patches` positions drawn uniformly over the whole
// frame (draw_patch_positions, seed + frame index); their pixels are copied side by side into
// one atlas row per frame (patch i of frame f at x = i * patch, y = f * patch). Every appearance
// experiment learns dictionaries and computes histograms from these patches only, so the folds
// of an experiment can learn their own dictionaries without keeping every frame.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "io/preset_file.h"
#include "landsight/image.h"
#include "landsight/metrics.h"
#include "landsight/stage_times.h"
#include "landsight/texton.h"
#include "synth/scene.h"
#include "synth/texture.h"

namespace landsight::eval {

struct RecordOptions {
  io::Preset preset;               // flow parameters, threshold, ssl (min_speed, min_threshold)
  int appearance_patches = 1000;   // per frame
  int frames = 0;                  // 0 = the scene's whole flight
  std::uint64_t seed = 1;          // added to the scene's seed (render noise) and the RNG seeds
  // Full frames kept with their obstacle masks (evenly spread over the flight): the
  // segmentation is scored on them, and the plots show one of them.
  int keyframes = 24;
  // Side of the landing footprint on the ground, m: the eps* waypoint's place is free when the
  // square of this size below the camera (centred in the image) holds no obstacle pixel.
  double landing_footprint_m = 0.5;
  // The frames resampled by this factor (core/resample.h) before the appearance patches are cut:
  // the height experiment records a flight flown at k times the height with k, which shows the
  // ground at the 1x flight's scale, as judging with the model's reference height does
  // (JudgeParams::ground_scale). The flow and the truth use the frames as rendered.
  double appearance_scale = 1.0;
};

// The landing grid of the hovering strategy (the paper's 3x3 cells, landsight/landing.h).
inline constexpr int kLandingGridRows = 3;
inline constexpr int kLandingGridCols = 3;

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
  // Ground truth for the landing strategies: the share of obstacle pixels in the landing
  // footprint below the camera, and in each cell of the 3x3 grid (grid_cells, row-major).
  double footprint_obstacle = 0.0;
  std::array<float, kLandingGridRows * kLandingGridCols> cell_obstacle{};
};

struct KeyFrame {
  int index = 0;
  Image bgr;   // the rendered frame
  Image mask;  // 1 channel: 0 ground, else an obstacle (the renderer's)
};

struct SceneRecord {
  std::string name;
  std::string environment;
  std::string file;
  synth::Scene scene;
  std::vector<FrameRecord> frames;  // frame 0 has no flow (flow_valid false)
  int patch_size = 6;
  int patches_per_frame = 0;
  Shape appearance_image;           // the size the atlas patches were cut from (appearance_scale)
  std::uint64_t atlas_seed = 0;     // frame f's patch positions: draw_patch_positions(seed + f)
  Image atlas;                      // frames.size() * patch rows, patches_per_frame * patch cols
  std::vector<double> endpoint_errors;  // px, every tracked corner of every pair vs ground truth
  std::vector<KeyFrame> keyframes;  // in frame order
  std::map<std::string, std::string> texture_sources;  // name -> "photo:<catalogue photo>" or "procedural:..."
  StageTimes times;                 // the flow half
  double render_seconds = 0.0;
};

// Renders the scene and runs the flow pipeline on it (scalar backends: the reference). Throws
// Error for a bad preset or scene.
SceneRecord record_scene(const synth::Scene& scene, const std::string& file,
                         const synth::TextureSearch& textures, const RecordOptions& options);
// The scene rendered once and recorded under each of `variants` (their own flow parameters,
// appearance patches and keyframes; they must share the seed and the frame count, which decide
// what is rendered): out[i] is what record_scene gives with variants[i].
std::vector<SceneRecord> record_scene_variants(const synth::Scene& scene, const std::string& file,
                                               const synth::TextureSearch& textures,
                                               std::span<const RecordOptions> variants);

// The frame's eq. 8 value without the floor, px/frame, with the scene's dh and camera: 0 when
// hovering or at or below dh (the record's threshold is this, at least the scene's floor).
double eq8_px_per_frame(const SceneRecord& record, const FrameRecord& frame);

// The flow detector on a flight: eps* > the frame's threshold against the ground truth, over the
// moving frames with a valid fit (paper Table II).
Confusion flow_detection(const SceneRecord& record);

// The view of frame f's atlas row (patches_per_frame patches side by side).
ImageView atlas_row(const SceneRecord& record, int frame);
// Where frame f's atlas patches came from in the frame (top-left corners, atlas order);
// out.size() == patches_per_frame.
void atlas_positions(const SceneRecord& record, int frame, std::span<PatchPosition> out);

}  // namespace landsight::eval
