// Judging one still image with a model (the hovering case, `landsight predict`): the texton
// histogram of the whole image and, optionally, of each cell of a grid; eps-hat, the Naive Bayes
// entropy, the novelty and the obstacle flag of each; the landing cell.
//
// Every histogram of a call comes from one texton run: the positions of the whole image and of
// every cell are labelled together (on OpenCL one upload of positions and one wait), and each
// group's histogram is counted from its labels with the stage's own formula, so the result is
// bit-identical to judging each group with its own run, on every backend.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "landsight/backend.h"
#include "landsight/camera.h"
#include "landsight/image.h"
#include "landsight/landing.h"
#include "landsight/model.h"
#include "landsight/texton.h"

namespace landsight {

// ---------------------------------------------------------------------------------------------
// Several groups of patch positions labelled in one texton run.
class TextonBatch {
 public:
  explicit TextonBatch(Backend backend);
  ~TextonBatch();
  TextonBatch(TextonBatch&&) noexcept;
  TextonBatch& operator=(TextonBatch&&) noexcept;

  // Images of `shape`; up to max_patches positions per run, all groups together.
  void configure(Shape shape, const TextonDictionary& dictionary, int max_patches);
  // positions: the groups back to back; group_sizes: the number of positions of each group
  // (their sum == positions.size()); histograms: group_sizes.size() x textons, group-major,
  // each group's normalised histogram (all 0 for an empty group). Allocates nothing.
  void run(const ImageView& image, std::span<const PatchPosition> positions,
           std::span<const std::size_t> group_sizes, std::span<float> histograms);
  std::string name() const;  // the stage's, e.g. "texton/avx2"

 private:
  std::unique_ptr<TextonStage> stage_;
  int textons_ = 0;
  std::vector<std::uint16_t> labels_;
  std::vector<float> scratch_;     // the stage's whole-run histogram (unused)
  std::vector<std::uint32_t> counts_;
};

// ---------------------------------------------------------------------------------------------
// judge_frame: what `landsight predict` computes.

struct JudgeParams {
  // Which patch positions make the histograms of the image and of each cell:
  //  - patches set: that many random positions per group (from `seed`, below);
  //  - every_position: every position (stride 1), labelled by the segment stage's exact label
  //    grid (landsight/segment.h: the same nearest textons as the texton stage, without testing
  //    every texton everywhere), so the histograms carry no sampling noise and the result is
  //    deterministic;
  //  - neither: the model's way (ModelParams::judge_every_position, else its K random
  //    positions, ModelParams::patches_per_image).
  // Judging every position, the entropy and the novelty still come from the model's K random
  // positions of each group (their labels read off the same label grid): the classifier and the
  // novelty's scale were learnt on K-patch histograms, whose sampling spread a histogram of
  // every position lacks.
  std::optional<int> patches;
  bool every_position = false;
  // The whole image draws its positions from `seed`, cell i from seed + 1 + i.
  std::uint64_t seed = 1;
  // A grid of rows x cols cells (0 x 0 = no grid); each cell must hold one patch.
  int grid_rows = 0;
  int grid_cols = 0;
  // The landing choice's weight of a cell's roughest neighbour (GridLandingParams::
  // neighbour_weight): landsight's default, as SslParams; 0 = the paper's lowest cell.
  double neighbour_weight = 0.5;
  // Obstacle threshold on eps-hat: unset = the model's (obstacle_threshold in model.h: its
  // appearance threshold, else its roughness threshold); without one the obstacle flags are
  // unknown and every cell counts as safe for the landing choice.
  std::optional<double> threshold;
  // Height above the ground in m (> 0): adds the metric move to the landing cell, and, with a
  // model that knows its reference height, sets the ground scale (below).
  std::optional<double> height_m;
  // Resample the image by ground_scale_factor(model, height_m) before judging, so that the
  // textons see the ground at the scale they were learnt at (a frame from twice the training
  // height is enlarged twice). Off, or without height_m or a model reference height: the image
  // as it is. Cells, offsets and moves are reported in the given image's pixels either way.
  bool ground_scale = true;
  // Focal lengths and principal point of the camera (negative cx/cy = image centre), for the
  // landing offsets.
  Intrinsics camera;
  // The texton stage's (random positions) and the segment stage's (every position); every
  // backend gives the same result.
  Backend backend = Backend::scalar;
  Backend segment_backend = Backend::scalar;

  void validate() const;  // throws Error naming the field
};

struct Judgement {
  std::vector<float> histogram;  // textons values, sum 1 (0 for no patches)
  double eps_hat = 0.0;          // regression of `histogram`
  double entropy = 0.0;          // bits; 0 without a classifier
  // How unlike the training histograms this one is (landsight/novelty.h: 1 = the 95th
  // percentile of held-out training frames); unknown for a model without a novelty section.
  std::optional<double> novelty;
  std::size_t patches = 0;       // positions in `histogram`
  std::optional<bool> obstacle;  // eps_hat > threshold; unknown without a threshold
};

struct CellJudgement {
  int row = 0, col = 0;
  CellRect rect;
  Judgement judgement;
};

struct FrameJudgement {
  Judgement whole;
  double ground_scale = 1.0;        // the factor the image was resampled by (1: as it is)
  std::optional<double> threshold;  // the one applied
  std::vector<CellJudgement> cells; // row-major; empty without a grid
  std::optional<GridChoice> landing;  // with a grid; move_x_m/move_y_m are 0 without height_m
};

// The ground-scale factor for a frame taken from height_m: height_m / the model's reference
// height, kept within [kMinGroundScale, kMaxGroundScale] (beyond, the resampled frame would be
// a few pixels or mostly interpolation); 1 without a reference height or a finite height > 0,
// and 1 within kGroundScaleTolerance of 1 (a change of scale that small alters the textures
// less than the resampling's own smoothing would).
inline constexpr double kMinGroundScale = 0.25;
inline constexpr double kMaxGroundScale = 4.0;
inline constexpr double kGroundScaleTolerance = 0.1;
double ground_scale_factor(const Model& model, std::optional<double> height_m);

// Throws Error (naming the problem) for an image of the wrong channel count, smaller than one
// patch, a cell smaller than one patch, or invalid parameters.
FrameJudgement judge_frame(const Model& model, const ImageView& image, const JudgeParams& params);

}  // namespace landsight
