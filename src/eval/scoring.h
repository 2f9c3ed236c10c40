// Scoring the segmentation and the two landing strategies against the renderer's truth.
//
// Segmentation: the sliding-window map of eps-hat (landsight/segment.h, exact mode) on the
// recorded keyframes; each window is scored against its share of obstacle pixels in the
// renderer's mask: positive at >= kSegmentPositiveShare, negative with none, left out in
// between (a window that only touches an obstacle is neither clear ground nor an obstacle). The
// AUC of eps-hat over the positive and negative windows is the map's quality. Exact mode labels
// every patch position (position stride 1); with position stride s only the positions on an
// s x s grid (x % s == 0, y % s == 0) are labelled and each window's histogram counts the grid
// positions inside it: the map costs about 1/s^2 of the labelling.
//
// Landing, the paper's two strategies:
//  - Flying (eps* waypoint, landsight/landing.h (a)): the flight cut into consecutive stretches
//    of kFlyingStretchSeconds; in each, the longest run of safe frames (eps* < threshold while
//    moving) and its middle frame's position. That place is free when the landing footprint
//    below the camera in that frame holds no obstacle pixel (FrameRecord::footprint_obstacle).
//    Also once over the whole flight, as the paper flew it.
//  - Hovering (appearance, 3x3 grid, landing.h (b)): on each keyframe, judge_frame as the
//    model judges (every patch position, or its K patches for the frame and K per cell), the
//    cell chosen by choose_landing_cell, as `landsight predict --grid 3x3`. That cell is free when none of its pixels sees an
//    obstacle.
// A decision counts where a free place exists (some free footprint of a moving frame of the
// stretch; some free cell of the frame).
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "eval/appearance_eval.h"
#include "eval/scene_record.h"
#include "landsight/backend.h"
#include "landsight/segment.h"

namespace landsight::eval {

inline constexpr double kSegmentPositiveShare = 0.2;
inline constexpr std::array<int, 3> kPositionStrides = {1, 2, 3};
inline constexpr double kFlyingStretchSeconds = 4.0;

// eps-hat of the positive and the negative windows.
struct WindowScores {
  std::vector<float> positive, negative;
  void append(const WindowScores& other);
  double auc() const;  // NaN unless both hold a window
};

// One scene's keyframes segmented by one model, per position stride (kPositionStrides order).
struct SegmentedScene {
  int scene = 0;
  int keyframes = 0;
  std::array<WindowScores, kPositionStrides.size()> strides;
};

// Segments the keyframes among `test` (scene by scene, in order) with `model`: exact mode,
// window and stride from `params`. `all_strides` false: position stride 1 only.
std::vector<SegmentedScene> segment_keyframes(const AppearanceModel& model,
                                              const std::vector<SceneRecord>& records,
                                              const std::vector<FrameRef>& test,
                                              const SegmentParams& params, bool all_strides);

// The map of exact mode with position stride s from the label grid of stride 1 (labels:
// (H - p + 1) x (W - p + 1), the stage's labels()), as the stage lays its windows out.
std::vector<float> strided_exact_map(std::span<const std::uint16_t> labels, Shape image, int patch,
                                     const LinearRegression& regression, int window, int stride,
                                     int position_stride);

struct LandingScore {
  int decisions = 0;    // where a free place existed
  int chosen = 0;       // of them, where the strategy chose a place
  int free = 0;         // of those, the chosen place was free
  int no_free_place = 0;  // decisions left out: no free place existed
  void add(const LandingScore& other);
  double rate() const;  // free / chosen (NaN for none)
};

// The still-frame judgement of each keyframe judged (every one, free cell or not): eps-hat of
// the whole frame and the ground truth (an obstacle in view).
struct KeyframeJudgements {
  std::vector<double> eps_hat;
  std::vector<bool> obstacle;
  double auc() const;  // NaN unless both classes occur
};

// The hovering strategy on the keyframes among `test` with `model`, per scene (index = scene):
// judged as the model says (AppearanceModel::judge_every_position, else its test_patches).
// `still`, when given, receives every judged keyframe's whole-frame eps-hat; `lowest`, the
// scores of the paper's rule (the lowest cell) on the same cell values.
std::vector<LandingScore> grid_landing(const AppearanceModel& model,
                                       const std::vector<SceneRecord>& records,
                                       const std::vector<FrameRef>& test,
                                       KeyframeJudgements* still = nullptr,
                                       std::vector<LandingScore>* lowest = nullptr);

// The flying strategy on a scene's flight: per stretch, and once over the whole flight.
struct FlyingLanding {
  LandingScore stretches;
  LandingScore flight;
};
FlyingLanding flying_landing(const SceneRecord& record, double min_speed);

// The fastest CPU port of a stage compiled in and usable here (scalar at worst): what the
// evaluation's timings use (OpenCL here is a CPU emulation and would say nothing of a device).
Backend fastest_cpu(std::string_view stage);

// Measured ms per frame of the exact map (every position) on the fastest CPU backend, window
// and stride from `params`. Varies from run to run.
double time_exact_map(const AppearanceModel& model, const Image& bgr, const SegmentParams& params,
                      int repeats);

// Measured ms per frame of the exact map at each position stride (kPositionStrides order) on
// the fastest CPU backend: stride 1 the segment stage, strides 2 and 3 the texton stage on the
// grid positions plus the box sums. Varies from run to run.
std::array<double, kPositionStrides.size()> time_position_strides(const AppearanceModel& model,
                                                                  const Image& bgr,
                                                                  const SegmentParams& params,
                                                                  int repeats);

// Measured ms per frame of labelling `patches` random patches of `bgr` in one texton run on the
// fastest CPU backend (the appearance work of one frame). Varies from run to run.
double time_texton_patches(const TextonDictionary& dictionary, const Image& bgr, int patches,
                           int repeats);

}  // namespace landsight::eval
