// The self-supervised loop (METHOD.md stage 12), the project's main job.
//
// Per frame, in order:
//  learning phase (the drone moves):
//   - flow between the previous and this frame (FlowPipeline) gives eps*; the frame is an
//     obstacle frame when eps* > threshold (eq. 8 from the log's height and speed, or
//     fixed_threshold when they are unknown; at least min_threshold);
//   - until the dictionary is learned, the frame's patches train it (DictionaryLearner; the
//     dictionary is frozen when its patch budget is spent or after dictionary_frames frames);
//   - after that, every frame with a valid eps* that moves fast enough (speed >= min_speed when
//     the speed is known) adds a sample (texton histogram of K patches, eps*);
//   - every retrain_interval new samples, once min_samples are in: fit the regression on the
//     first (1 - holdout_fraction) of the samples (in time order), NRMSE on the rest; when it is
//     <= max_nrmse, refit on all samples, train the Naive Bayes on them (classes: eps* above the
//     threshold used for each sample), and switch to the appearance phase;
//  appearance phase (hovering is fine):
//   - eps-hat = regression(histogram), entropy from the Naive Bayes posterior; obstacle when
//     eps-hat > threshold; per-cell eps-hat on a grid gives the landing choice;
//   - a frame looks unfamiliar when its novelty (landsight/novelty.h: distance of its histogram
//     to the training histograms, 1 = the 95th percentile of held-out training frames) is above
//     max_novelty, or its entropy above max_entropy (the paper's rule); after entropy_frames
//     consecutive unfamiliar frames: back to the learning phase (samples are kept, new ones
//     added, and the model is retrained by the same rule).
// Landing: in the learning phase the longest run of safe frames (SafeRunTracker) with the
// log's positions; in the appearance phase the grid choice (choose_landing_cell).
// Deterministic: the same frames, log and params give the same output. Buffers of the flow and
// texton stages are allocated once; sample storage grows with the samples collected.
//
// Details (implementation decisions):
//  - Patches: the frame's K positions come from draw_patch_positions over the whole image with
//    seed + frame.number; a grid cell's K positions from their own stream per (frame, cell).
//    Texton matching runs on params.texton_backend (bit-exact on every backend).
//  - Threshold per frame: eq. 8 (roughness_threshold with f = flow.camera.fx, fps = 1 / dt) when
//    height and speed are known and height > threshold.dh; else fixed_threshold; never below
//    min_threshold. A frame with a
//    known speed below min_speed adds no sample (its eps* says nothing about the ground).
//  - The frame that completes the dictionary is training data only; samples start after it.
//  - Appearance phase: eps-hat is judged by the model's appearance threshold (calibrate_threshold:
//    the training samples' fitted eps-hat flags as many of them as their labels do; model.h says
//    why not the roughness threshold that labelled them, the median of the per-sample
//    thresholds); for a model without one, its roughness_threshold (the paper's rule), else
//    fixed_threshold. Never the frame's own eq. 8 value, which is 0 when hovering.
//    SslDecision::threshold reports the one used.
//  - Naive Bayes: when the samples hold only one class, the model has no classifier (an
//    automatic switch still happens on the NRMSE rule): entropy is reported 0 and the entropy
//    fallback never triggers. train_now() refuses instead (throws).
//  - Grid landing needs the frame's height (the metric move d = d_c * h / f): when the height
//    is unknown, no grid choice is made (grid is nullopt) rather than guessing one.
//  - eps_hat / entropy are computed whenever a model exists and the dictionary is frozen, in
//    either phase (have_model); only the appearance phase acts on them.
//  - The safe-run tracker sees every frame (NaN roughness when the flow is invalid; an unknown
//    speed does not break a run); SafeRun indices count process() calls since configure().
//  - initial_model: its dictionary format must equal params.dictionary.format (Error otherwise);
//    its dictionary is kept for good (a fallback collects samples with it and retrains only the
//    regression and classifier); K is params.texton_patches.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/dictionary_learning.h"
#include "landsight/flow_pipeline.h"
#include "landsight/judge.h"
#include "landsight/landing.h"
#include "landsight/model.h"
#include "landsight/naive_bayes.h"
#include "landsight/novelty.h"
#include "landsight/regression.h"
#include "landsight/resample.h"
#include "landsight/segment.h"
#include "landsight/stage_times.h"
#include "landsight/texton.h"

namespace landsight {

struct SslParams {
  int texton_patches = 25;           // K per frame (and per grid cell)
  // Judge the frames of the appearance phase (eps-hat and the grid cells) from every patch
  // position, labelled by the segment stage's exact label grid (judge.h, JudgeParams::
  // every_position), instead of the K random ones; the training samples, the entropy and the
  // novelty stay K-patch histograms. The trained model carries it (ModelParams::
  // judge_every_position), so `landsight predict` judges the same way. Measured:
  // results/paper-experiments.md, sections 9 and 10.
  bool judge_every_position = false;
  int dictionary_frames = 100;       // freeze the dictionary after this many frames at most
  int min_samples = 100;             // before the first attempt to switch
  int retrain_interval = 25;         // samples between attempts
  double holdout_fraction = 0.2;     // tail of the samples held out for the NRMSE check
  double max_nrmse = 0.25;           // accept the model when the held-out NRMSE is at most this
  double max_entropy = 0.8;          // bits; above it the appearance is unfamiliar (1 = never)
  // Novelty above it: the appearance is unfamiliar (0 = the novelty rule is off, the paper's
  // entropy rule alone). The entropy falls, rather than rises, on unfamiliar ground (measured,
  // landsight/novelty.h), so the novelty is the rule that works. Default measured on the rendered
  // scenes (landsight eval, section "Novelty").
  double max_novelty = 1.2;
  int entropy_frames = 15;           // consecutive unfamiliar frames (either rule) before going back
  NoveltyParams novelty;             // how a trained model's novelty is fitted
  double min_speed = 0.3;            // m/s: learn from flow only when moving at least this fast
  double fixed_threshold = 0.4;      // px/frame: eps threshold when height/speed are unknown
  // px/frame: the least threshold, whatever eq. 8 says. A real camera's flat-ground roughness
  // is not 0 (tracking noise, unmodelled lens distortion); on the real ris-downward floor eps*
  // has median 0.11 px and 95th percentile 0.39 px, while eq. 8 at 0.3-1 m and slow speeds asks
  // for ~0.05 px. 0 restores the paper's eq. 8 alone.
  double min_threshold = 0.4;
  // Compute eps* in the appearance phase too (for evaluation against the flow). Off by default:
  // after learning, the paper's drone runs only the appearance stages (texton distribution and
  // regression), which is what makes it fast and lets it judge still images.
  bool flow_in_appearance = false;
  // Give the model an obstacle threshold on eps-hat of its own (ModelParams::appearance_threshold,
  // model.h). Off: eps-hat is judged by the eps* threshold, the paper's rule (presets paper,
  // ardrone2); with the defaults that flags 0.7-1.0 of the clear frames (eval, Table III).
  bool calibrate_threshold = true;
  // Judge each frame of the appearance phase at the ground scale the model learnt at: a frame
  // from another height than the model's reference height (ModelParams::reference_height_m,
  // the median height of its samples) is resampled by height / reference (judge.h,
  // ground_scale_factor; in steps of 1/16 so that a noisy height does not change the size every
  // frame) before its patches are cut. Off: frames as they are, the paper's rule (presets paper,
  // ardrone2). Measured: results/height-experiments.md.
  bool ground_scale = true;
  int grid_rows = 3;
  int grid_cols = 3;
  // The hovering landing's weight of a cell's roughest neighbour (GridLandingParams::
  // neighbour_weight; 0 = the paper's lowest cell). Measured: results/paper-experiments.md,
  // section 9.
  double grid_neighbour_weight = 0.5;
  RoughnessThresholdParams threshold;
  DictionaryLearningParams dictionary;  // format must match the appearance images
  RegressionParams regression;
  NaiveBayesParams naive_bayes;
  std::uint64_t seed = 1;
  // Backends of the texton stage (K random positions) and of the segment stage (every
  // position, judge_every_position); every backend gives the same labels, bit-exact.
  Backend texton_backend = Backend::scalar;
  Backend segment_backend = Backend::scalar;
  void validate() const;  // throws Error naming the field
};

// The seed of grid cell `cell`'s patch positions in frame `frame` (draw_patch_positions inside
// the cell): a stream of its own per (frame, cell), so that the cells' patches are not the
// frame's patches again. Displays that show the per-cell eps-hat use it to show the loop's values.
std::uint64_t grid_cell_seed(std::uint64_t seed, std::int64_t frame, int cell);

// The appearance threshold calibrate_threshold gives a model (ModelParams::appearance_threshold):
// the threshold at which `regression`'s eps-hat of the training histograms flags as many of them
// as their labels `obstacle` (eps* > threshold) do. Needs both classes (throws Error otherwise).
double calibrated_appearance_threshold(const LinearRegression& regression,
                                       const std::vector<std::vector<float>>& histograms,
                                       const std::vector<bool>& obstacle);

enum class SslPhase { learning, appearance };
std::string_view ssl_phase_name(SslPhase phase);

// One frame of input. `grey` feeds the flow, `appearance` (dictionary.format's channels, same
// size) the textons; they may be views of the same image for grey models.
struct SslFrame {
  GreyView grey;
  ImageView appearance;
  std::int64_t number = 0;            // frame number (for output and seeds)
  double dt = 0.0;                    // s since the previous frame (> 0 except the first)
  std::optional<GyroRates> gyro;      // for de-rotation
  std::optional<double> height;       // m above ground
  std::optional<double> speed;        // m/s, horizontal
  std::optional<std::array<double, 3>> position;  // m
};

struct SslDecision {
  std::int64_t frame = 0;
  SslPhase phase = SslPhase::learning;  // the phase that made this frame's decision
  bool flow_valid = false;
  double eps_star = 0.0;        // px per frame (0 when !flow_valid)
  double divergence = 0.0;      // 1/s
  double threshold = 0.0;       // px per frame, used for this frame's decisions
  bool have_model = false;      // eps_hat/entropy computed
  double eps_hat = 0.0;
  double entropy = 0.0;         // bits in [0, 1] (0 when no classifier)
  double novelty = 0.0;         // landsight/novelty.h score (0 when the model has none)
  bool unfamiliar = false;      // appearance phase: this frame counted as unfamiliar
  bool obstacle = false;        // from eps* (learning) or eps-hat (appearance)
  int samples = 0;              // training samples collected so far
  bool switched = false;        // the phase changed after this frame's decision (phase() now
                                // differs from `phase`)
  // Landing: learning phase: the longest safe run so far; appearance: the grid choice.
  SafeRun safe_run;
  std::optional<GridChoice> grid;
};

class SelfSupervisedLoop {
 public:
  // `initial_model`: start in the appearance phase with it (e.g. loaded from a file).
  void configure(Shape shape, const FlowConfig& flow, const SslParams& params,
                 std::optional<Model> initial_model = std::nullopt);
  SslDecision process(const SslFrame& frame);
  // The current model (nullopt before the first successful training).
  const std::optional<Model>& model() const { return model_; }
  // Forces training on the samples collected so far (used by `landsight train` at the end of
  // the input): throws Error when the dictionary is not learned, there are fewer than
  // min_samples samples, or one class is missing. Does not change the phase; the holdout NRMSE
  // is computed (last_holdout_nrmse) but does not gate it.
  const Model& train_now();
  SslPhase phase() const { return phase_; }
  int samples() const { return static_cast<int>(targets_.size()); }
  double last_holdout_nrmse() const { return last_nrmse_; }
  // Time per stage since configure(): the flow half from the flow pipeline, the appearance half
  // (the frame's texton distribution and regression, for frames that computed eps-hat).
  StageTimes times() const;

 private:
  void freeze_dictionary(const TextonDictionary& dictionary);
  double frame_threshold(const SslFrame& frame) const;
  // One texton run: the frame's K patches (histogram_) and, with `cells`, every grid cell's K
  // patches (cell_histograms_); judging every position, the label grid instead, with the
  // frame's K patches read off it (every_position_histograms).
  // Returns the number of patches labelled.
  long texton_histograms(const SslFrame& frame, bool cells);
  // The frame's histogram (the first of histograms_all_).
  std::span<const float> frame_histogram() const {
    return std::span<const float>(histograms_all_).first(static_cast<std::size_t>(dictionary_->textons));
  }
  // With judge_every_position in the appearance phase: the histograms of every position of the
  // frame and, with `cells`, of each cell (judged_all_), from the segment stage's label grid of
  // `image` (the frame at the model's ground scale; rects: its cells).
  void every_position_histograms(const ImageView& image, const std::vector<CellRect>& rects, bool cells);
  // What eps-hat and the grid are judged from: group g (0 = the frame, 1 + c = cell c) of
  // judged_all_ when this frame judged every position, else of histograms_all_.
  std::span<const float> judged_histogram(std::size_t group) const;
  double holdout_nrmse() const;
  bool attempt_training();
  Model build_model(bool require_classifier) const;

  Shape shape_{};
  FlowConfig flow_config_;
  Intrinsics camera_;  // resolved, for the grid's offsets
  SslParams params_;
  FlowPipeline flow_;
  std::unique_ptr<DictionaryLearner> learner_;
  std::unique_ptr<TextonBatch> texton_;
  std::optional<TextonDictionary> dictionary_;
  std::optional<Model> model_;
  ModelParams dictionary_origin_;     // dictionary-learning params recorded in trained models
  double appearance_threshold_ = 0.0;  // eps-hat threshold of the appearance phase
  SslPhase phase_ = SslPhase::learning;
  std::vector<std::vector<float>> histograms_;
  std::vector<double> targets_;
  std::vector<double> thresholds_;
  std::vector<double> heights_;  // m per sample, NaN when unknown (the model's reference height)
  std::vector<PatchPosition> positions_;   // K for the frame, then K per cell
  std::vector<std::size_t> group_sizes_;
  std::vector<float> histograms_all_;      // frame, then cells: textons values each
  // Every position (SslParams::judge_every_position): the segment stage, configured once per
  // dictionary and image size for its label grid only (its one-window map is not used).
  std::unique_ptr<SegmentStage> segment_;
  Shape segment_shape_;
  std::vector<float> segment_map_;
  std::vector<float> judged_all_;          // frame, then cells, as histograms_all_
  std::vector<std::uint32_t> label_counts_;
  bool judged_every_ = false;              // this frame's judged_all_ is current
  std::vector<CellRect> cells_;
  Resampler resampler_;                 // the frame to the model's ground scale, into scaled_
  Image scaled_;
  Shape texton_shape_;                  // the size texton_ is configured for
  std::vector<CellRect> scaled_cells_;  // the grid of texton_shape_ when that is not shape_
  std::vector<double> cell_values_;
  SafeRunTracker safe_runs_;
  Image previous_grey_;
  bool have_previous_ = false;
  int frames_seen_ = 0;
  int unfamiliar_run_ = 0;
  int since_attempt_ = 0;
  double last_nrmse_ = 0.0;
  StageTimes times_;  // appearance half
};

}  // namespace landsight
