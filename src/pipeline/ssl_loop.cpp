// The self-supervised loop (METHOD.md stage 12): flow roughness teaches an appearance model.
// The per-frame path (flow, texton matching, prediction, grid) runs on buffers sized in
// configure(); only the sample store (one histogram per sample) and the (rare) retraining
// allocate.
#include "landsight/ssl_loop.h"
#include "pipeline/grid_histograms.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include "landsight/error.h"
#include "landsight/flow_geometry.h"
#include "landsight/judge.h"
#include "landsight/metrics.h"
#include "landsight/resample.h"

namespace landsight {
namespace {

template <typename T>
void check(bool ok, const char* field, T value, const char* allowed) {
  if (ok) return;
  std::ostringstream msg;
  msg << "ssl." << field << " = " << value << " is invalid: " << allowed;
  throw Error(msg.str());
}

}  // namespace

double calibrated_appearance_threshold(const LinearRegression& regression,
                                       const std::vector<std::vector<float>>& histograms,
                                       const std::vector<bool>& obstacle) {
  std::vector<double> fitted;
  fitted.reserve(histograms.size());
  for (const std::vector<float>& q : histograms) fitted.push_back(regression.predict(q));
  return rate_matching_threshold(fitted, obstacle);
}

std::uint64_t grid_cell_seed(std::uint64_t seed, std::int64_t frame, int cell) {
  std::uint64_t z = seed + static_cast<std::uint64_t>(frame) * 0x9E3779B97F4A7C15ull +
                    static_cast<std::uint64_t>(cell + 1) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

namespace {

// A height above the ground the frame can be judged with (given, finite, > 0).
bool known_height(const SslFrame& frame) {
  return frame.height && std::isfinite(*frame.height) && *frame.height > 0;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

void SslParams::validate() const {
  check(texton_patches >= 1, "texton_patches", texton_patches, "must be >= 1");
  check(dictionary_frames >= 1, "dictionary_frames", dictionary_frames, "must be >= 1");
  check(min_samples >= 2, "min_samples", min_samples,
        "must be >= 2 (a training part and a holdout)");
  check(retrain_interval >= 1, "retrain_interval", retrain_interval, "must be >= 1");
  check(std::isfinite(holdout_fraction) && holdout_fraction > 0 && holdout_fraction < 1,
        "holdout_fraction", holdout_fraction, "must be in (0, 1)");
  {
    // Both parts must be non-empty already at the first attempt.
    const int train = static_cast<int>(std::floor((1.0 - holdout_fraction) * min_samples));
    check(train >= 1 && train < min_samples, "holdout_fraction", holdout_fraction,
          "leaves an empty training part or holdout at min_samples");
  }
  check(std::isfinite(max_nrmse) && max_nrmse > 0, "max_nrmse", max_nrmse, "must be > 0");
  check(std::isfinite(max_entropy) && max_entropy >= 0 && max_entropy <= 1, "max_entropy",
        max_entropy, "must be in [0, 1] bits (1 = never fall back)");
  check(std::isfinite(max_novelty) && max_novelty >= 0, "max_novelty", max_novelty,
        "must be >= 0 (0 = the novelty rule is off)");
  check(entropy_frames >= 1, "entropy_frames", entropy_frames, "must be >= 1");
  check(std::isfinite(min_speed) && min_speed >= 0, "min_speed", min_speed, "must be >= 0 m/s");
  check(std::isfinite(fixed_threshold) && fixed_threshold > 0, "fixed_threshold",
        fixed_threshold, "must be > 0 px per frame");
  check(std::isfinite(min_threshold) && min_threshold >= 0, "min_threshold", min_threshold,
        "must be >= 0 px per frame");
  check(grid_rows >= 1, "grid_rows", grid_rows, "must be >= 1");
  check(grid_cols >= 1, "grid_cols", grid_cols, "must be >= 1");
  check(std::isfinite(grid_neighbour_weight) && grid_neighbour_weight >= 0, "grid_neighbour_weight",
        grid_neighbour_weight, "must be finite and >= 0");
  check(std::isfinite(regression.ridge) && regression.ridge >= 0, "regression.ridge",
        regression.ridge, "must be >= 0");
  threshold.validate();
  dictionary.validate();
  naive_bayes.validate();
  novelty.validate();
}

std::string_view ssl_phase_name(SslPhase phase) {
  return phase == SslPhase::learning ? "learning" : "appearance";
}

void SelfSupervisedLoop::configure(Shape shape, const FlowConfig& flow, const SslParams& params,
                                   std::optional<Model> initial_model) {
  params.validate();
  times_ = StageTimes{};
  const int patch = initial_model ? initial_model->dictionary.patch_size
                                  : params.dictionary.patch_size;
  require(shape.width >= patch && shape.height >= patch,
          "ssl: image " + std::to_string(shape.width) + "x" + std::to_string(shape.height) +
              " is smaller than a " + std::to_string(patch) + " px patch");
  cells_ = grid_cells(shape.width, shape.height, params.grid_rows, params.grid_cols);
  // Every cell is at least floor(W / cols) x floor(H / rows): the smallest must hold a patch.
  require(shape.width / params.grid_cols >= patch && shape.height / params.grid_rows >= patch,
          "ssl: grid " + std::to_string(params.grid_rows) + "x" +
              std::to_string(params.grid_cols) + " on a " + std::to_string(shape.width) + "x" +
              std::to_string(shape.height) + " image gives cells smaller than a " +
              std::to_string(patch) + " px patch");
  if (initial_model) {
    initial_model->validate();
    require(initial_model->dictionary.format == params.dictionary.format,
            "ssl: the initial model's pixel format is " +
                std::string(pixel_format_name(initial_model->dictionary.format)) +
                " but params.dictionary.format is " +
                std::string(pixel_format_name(params.dictionary.format)) +
                " (the appearance images must be in the model's format)");
  }

  shape_ = shape;
  flow_config_ = flow;
  params_ = params;
  flow_.configure(shape, flow);
  camera_ = flow.camera.resolved(shape.width, shape.height);
  previous_grey_ = Image(shape.width, shape.height, 1);
  have_previous_ = false;

  const auto k = static_cast<std::size_t>(params.texton_patches);
  positions_.assign(k * (1 + cells_.size()), PatchPosition{});
  group_sizes_.reserve(1 + cells_.size());
  cell_values_.assign(cells_.size(), 0.0);

  histograms_.clear();
  targets_.clear();
  thresholds_.clear();
  heights_.clear();
  safe_runs_ = SafeRunTracker(SafeRunParams{params.min_speed});
  frames_seen_ = 0;
  unfamiliar_run_ = 0;
  // The first attempt comes as soon as min_samples are in, later ones every retrain_interval.
  since_attempt_ = params.retrain_interval;
  last_nrmse_ = 0.0;
  model_.reset();
  dictionary_.reset();
  texton_.reset();
  learner_.reset();
  phase_ = SslPhase::learning;

  // What a model trained here records about its dictionary: ours, or the initial model's.
  dictionary_origin_ = ModelParams{};
  dictionary_origin_.format = params.dictionary.format;
  dictionary_origin_.training_patches_per_image = params.dictionary.patches_per_image;
  dictionary_origin_.patch_budget = params.dictionary.patch_budget;
  dictionary_origin_.schedule = params.dictionary.schedule;
  dictionary_origin_.alpha = params.dictionary.alpha;
  dictionary_origin_.half_life = params.dictionary.half_life;
  dictionary_origin_.init = params.dictionary.init;
  dictionary_origin_.seed = params.dictionary.seed;

  if (initial_model) {
    dictionary_origin_ = initial_model->params;
    appearance_threshold_ = obstacle_threshold(*initial_model).value_or(params.fixed_threshold);
    freeze_dictionary(initial_model->dictionary);
    model_ = std::move(initial_model);
    phase_ = SslPhase::appearance;
  } else {
    learner_ = std::make_unique<DictionaryLearner>(params.dictionary);
  }
}

void SelfSupervisedLoop::freeze_dictionary(const TextonDictionary& dictionary) {
  dictionary_ = dictionary;
  texton_ = std::make_unique<TextonBatch>(params_.texton_backend);
  texton_->configure(shape_, *dictionary_, static_cast<int>(positions_.size()));
  texton_shape_ = shape_;
  const auto textons = static_cast<std::size_t>(dictionary_->textons);
  histograms_all_.assign(textons * (1 + cells_.size()), 0.0f);
  segment_.reset();
  segment_shape_ = Shape{};
  if (params_.judge_every_position) {
    segment_ = make_segment(params_.segment_backend);
    judged_all_.assign(histograms_all_.size(), 0.0f);
    label_counts_.assign(grid_histograms::kCountWays * textons, 0);
  }
  learner_.reset();
}

double SelfSupervisedLoop::frame_threshold(const SslFrame& frame) const {
  if (frame.height && frame.speed && *frame.height > params_.threshold.dh && frame.dt > 0) {
    return std::max(params_.min_threshold,
                    roughness_threshold(*frame.speed, *frame.height, flow_config_.camera.fx,
                                        1.0 / frame.dt, params_.threshold));
  }
  return std::max(params_.min_threshold, params_.fixed_threshold);
}

long SelfSupervisedLoop::texton_histograms(const SslFrame& frame, bool cells) {
  const int p = dictionary_->patch_size;
  const auto k = static_cast<std::size_t>(params_.texton_patches);
  // The appearance phase judges at the model's ground scale (SslParams::ground_scale).
  double scale = 1.0;
  if (params_.ground_scale && model_ && phase_ == SslPhase::appearance) {
    scale = ground_scale_factor(*model_, frame.height);
    if (scale != 1.0) scale = std::max(kMinGroundScale, std::round(scale * 16.0) / 16.0);
  }
  ImageView image = frame.appearance;
  Shape shape = shape_;
  const std::vector<CellRect>* rects = &cells_;
  if (scale != 1.0) {
    shape = scaled_shape(shape_, scale);
    if (shape.width < p || shape.height < p) {
      throw Error("ssl: frame " + std::to_string(frame.number) + ": resampled by " + std::to_string(scale) +
                  " to the model's ground scale it is " + std::to_string(shape.width) + "x" +
                  std::to_string(shape.height) + " px, smaller than a patch");
    }
    resampler_.run(frame.appearance, shape, scaled_);
    image = scaled_.view();
  }
  if (texton_shape_ != shape) {
    texton_->configure(shape, *dictionary_, static_cast<int>(positions_.size()));
    texton_shape_ = shape;
    if (scale != 1.0) scaled_cells_ = grid_cells(shape.width, shape.height, params_.grid_rows, params_.grid_cols);
  }
  if (scale != 1.0) rects = &scaled_cells_;
  const std::span<PatchPosition> all(positions_);
  draw_patch_positions(0, 0, shape.width, shape.height, p,
                       params_.seed + static_cast<std::uint64_t>(frame.number), all.first(k));
  judged_every_ = segment_ && model_ && phase_ == SslPhase::appearance;
  if (judged_every_) {
    // Every position labelled: the frame's K random patches (the entropy's and the novelty's
    // histogram) are read off the label grid, the same labels a texton run gives them.
    every_position_histograms(image, *rects, cells);
    const std::span<const std::uint16_t> labels = segment_->labels();
    grid_histograms::of_positions(labels, shape.width - p + 1, all.first(k), label_counts_, histograms_all_.data());
    return static_cast<long>(labels.size());
  }
  group_sizes_.assign(1, k);
  if (cells) {
    for (std::size_t c = 0; c < rects->size(); ++c) {
      const CellRect& r = (*rects)[c];
      draw_patch_positions(r.x, r.y, r.width, r.height, p,
                           grid_cell_seed(params_.seed, frame.number, static_cast<int>(c)),
                           all.subspan((1 + c) * k, k));
    }
    group_sizes_.resize(1 + cells_.size(), k);
  }
  const std::size_t groups = group_sizes_.size();
  const auto textons = static_cast<std::size_t>(dictionary_->textons);
  texton_->run(image, all.first(groups * k), group_sizes_,
               std::span<float>(histograms_all_).first(groups * textons));
  return static_cast<long>(groups * k);
}

void SelfSupervisedLoop::every_position_histograms(const ImageView& image, const std::vector<CellRect>& rects,
                                                   bool cells) {
  const int p = dictionary_->patch_size;
  if (segment_shape_ != image.shape()) {
    // The labels do not depend on the regression; the stage needs one of the right size.
    LinearRegression unused;
    unused.weights.assign(static_cast<std::size_t>(dictionary_->textons), 0.0);
    segment_->configure(image.shape(), *dictionary_, unused, grid_histograms::label_grid_params(p, image.shape()));
    const SegmentGrid grid = segment_->grid();
    segment_map_.assign(static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols), 0.0f);
    segment_shape_ = image.shape();
  }
  segment_->run(image, segment_map_);
  const std::span<const std::uint16_t> labels = segment_->labels();
  const int gw = image.width - p + 1;
  const auto textons = static_cast<std::size_t>(dictionary_->textons);
  // The same histograms as judge_frame's of every position (pipeline/grid_histograms.h).
  grid_histograms::of_rectangle(labels, gw, p, 0, 0, image.width, image.height, label_counts_, judged_all_.data());
  if (!cells) return;
  for (std::size_t c = 0; c < rects.size(); ++c) {
    const CellRect& r = rects[c];
    grid_histograms::of_rectangle(labels, gw, p, r.x, r.y, r.width, r.height, label_counts_,
                                  judged_all_.data() + (1 + c) * textons);
  }
}

std::span<const float> SelfSupervisedLoop::judged_histogram(std::size_t group) const {
  const auto textons = static_cast<std::size_t>(dictionary_->textons);
  const std::vector<float>& from = judged_every_ ? judged_all_ : histograms_all_;
  return std::span<const float>(from).subspan(group * textons, textons);
}

SslDecision SelfSupervisedLoop::process(const SslFrame& frame) {
  require(shape_.width > 0, [] { return std::string("ssl: process() before configure()"); });
  require(frame.grey.channels == 1 && frame.grey.shape() == shape_ && !frame.grey.empty(),
          [&] {
            return "ssl: frame " + std::to_string(frame.number) + ": grey image " +
                   std::to_string(frame.grey.width) + "x" + std::to_string(frame.grey.height) +
                   "x" + std::to_string(frame.grey.channels) + ", expected " +
                   std::to_string(shape_.width) + "x" + std::to_string(shape_.height) + "x1";
          });
  require(!have_previous_ || (std::isfinite(frame.dt) && frame.dt > 0), [&] {
    return "ssl: frame " + std::to_string(frame.number) + ": dt = " + std::to_string(frame.dt) +
           " s (must be > 0 after the first frame)";
  });

  SslDecision d;
  d.frame = frame.number;
  d.phase = phase_;
  d.threshold = frame_threshold(frame);

  if (have_previous_ && (phase_ == SslPhase::learning || params_.flow_in_appearance)) {
    const FramePairFlow f = flow_.process(previous_grey_.view(), frame.grey, frame.dt,
                                          frame.gyro, static_cast<std::uint64_t>(frame.number));
    d.flow_valid = f.fit.valid;
    if (f.fit.valid) {
      d.eps_star = f.fit.eps;
      d.divergence = f.divergence;
    }
  }
  for (int y = 0; y < shape_.height; ++y) {
    std::memcpy(previous_grey_.row(y), frame.grey.row(y), static_cast<std::size_t>(shape_.width));
  }
  have_previous_ = true;
  ++frames_seen_;

  // Dictionary first: while it learns, the frame is training data, not a sample.
  bool dictionary_frame = false;
  if (!dictionary_) {
    dictionary_frame = true;
    learner_->add_image(frame.appearance);
    if (learner_->initialised() &&
        (learner_->done() || frames_seen_ >= params_.dictionary_frames)) {
      freeze_dictionary(learner_->dictionary());
    }
  }

  const bool have_histogram = dictionary_.has_value() && !dictionary_frame;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  // While hovering at a known height the grid cells are judged too: their patches join the
  // frame's in one texton run.
  const bool hover_grid = have_histogram && model_ && phase_ == SslPhase::appearance &&
                          known_height(frame);
  const long patches = have_histogram ? texton_histograms(frame, hover_grid) : 0;
  if (have_histogram && model_) {
    d.have_model = true;
    const Clock::time_point t1 = Clock::now();
    d.eps_hat = model_->regression.predict(judged_histogram(0));
    const Clock::time_point t2 = Clock::now();
    times_.texton_distribution += std::chrono::duration<double>(t1 - t0).count();
    times_.regression += std::chrono::duration<double>(t2 - t1).count();
    ++times_.appearance_frames;
    times_.texton_patches += patches;
    d.entropy = model_->naive_bayes ? entropy(model_->naive_bayes->posterior(frame_histogram())) : 0.0;
    d.novelty = model_->novelty ? model_->novelty->score(frame_histogram()) : 0.0;
  }

  if (phase_ == SslPhase::learning) {
    d.obstacle = d.flow_valid && d.eps_star > d.threshold;
    const bool moving = !frame.speed || *frame.speed >= params_.min_speed;
    if (have_histogram && d.flow_valid && moving) {
      histograms_.emplace_back(frame_histogram().begin(), frame_histogram().end());
      targets_.push_back(d.eps_star);
      thresholds_.push_back(d.threshold);
      heights_.push_back(known_height(frame) ? *frame.height : std::numeric_limits<double>::quiet_NaN());
      ++since_attempt_;
      if (samples() >= params_.min_samples && since_attempt_ >= params_.retrain_interval) {
        since_attempt_ = 0;
        if (attempt_training()) {
          phase_ = SslPhase::appearance;
          unfamiliar_run_ = 0;
          d.switched = true;
        }
      }
    }
  } else {
    // eps-hat predicts the eps* the frame would show when flown like the training frames, so
    // it is judged by the threshold that labelled those frames, not by this frame's eq. 8 value
    // (which is 0 while hovering).
    d.threshold = appearance_threshold_;
    d.obstacle = d.eps_hat > d.threshold;
    if (hover_grid) {
      for (std::size_t c = 0; c < cells_.size(); ++c) {
        cell_values_[c] = model_->regression.predict(judged_histogram(1 + c));
      }
      d.grid = choose_landing_cell(
          cell_values_,
          GridLandingParams{params_.grid_rows, params_.grid_cols, d.threshold, params_.grid_neighbour_weight},
          shape_.width, shape_.height, camera_, *frame.height);
    }
    d.unfamiliar = d.entropy > params_.max_entropy ||
                   (params_.max_novelty > 0 && model_->novelty && d.novelty > params_.max_novelty);
    unfamiliar_run_ = d.unfamiliar ? unfamiliar_run_ + 1 : 0;
    if (unfamiliar_run_ >= params_.entropy_frames) {
      phase_ = SslPhase::learning;
      unfamiliar_run_ = 0;
      since_attempt_ = 0;  // retrain only after retrain_interval new samples
      d.switched = true;
    }
  }

  PathFrame path;
  path.roughness = d.flow_valid ? d.eps_star : std::numeric_limits<double>::quiet_NaN();
  path.threshold = d.threshold;
  // Unknown speed: the speed condition cannot be checked, so it does not break runs.
  path.speed = frame.speed.value_or(params_.min_speed);
  path.position = frame.position.value_or(std::array<double, 3>{});
  safe_runs_.update(path);
  d.safe_run = safe_runs_.best();
  d.samples = samples();
  return d;
}

Model SelfSupervisedLoop::build_model(bool require_classifier) const {
  Model m;
  m.dictionary = *dictionary_;
  m.regression = fit_regression(histograms_, targets_, params_.regression);

  std::vector<bool> obstacle(targets_.size());
  std::size_t positives = 0;
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    obstacle[i] = targets_[i] > thresholds_[i];
    positives += obstacle[i] ? 1 : 0;
  }
  const bool both_classes = positives > 0 && positives < targets_.size();
  require(both_classes || !require_classifier, [&] {
    return "ssl: cannot train the Naive Bayes: all " + std::to_string(targets_.size()) +
           " samples are " + (positives == 0 ? "below" : "above") +
           " their roughness threshold (one class has no samples)";
  });
  // Without both classes there is no classifier: entropy is then reported as 0 and the
  // entropy fallback never triggers (a one-class "classifier" would be certain everywhere).
  if (both_classes) m.naive_bayes = NaiveBayes::train(histograms_, obstacle, params_.naive_bayes);
  // The novelty needs a few samples per calibration block; fewer (only with a tiny min_samples)
  // leave the model without one, and the novelty rule then never triggers.
  if (histograms_.size() >= 2 * static_cast<std::size_t>(params_.novelty.calibration_blocks))
    m.novelty = NoveltyModel::fit(histograms_, params_.novelty);

  m.params = dictionary_origin_;
  m.params.format = m.dictionary.format;
  m.params.patches_per_image = params_.texton_patches;
  m.params.judge_every_position = params_.judge_every_position;
  m.params.ridge = params_.regression.ridge;
  if (m.naive_bayes) {
    // One number for the file: the labels used each sample's own threshold (eq. 8 varies with
    // height and speed), so the median of those is the representative value; it is exactly
    // fixed_threshold when no sample had height and speed.
    m.params.roughness_threshold = median_of(thresholds_);
    // The obstacle threshold on eps-hat (model.h says why not the roughness threshold).
    if (params_.calibrate_threshold) {
      m.params.appearance_threshold = calibrated_appearance_threshold(m.regression, histograms_, obstacle);
    }
  }
  // The ground scale the model learnt at: the median height of the samples that had one (none:
  // frames are judged as they are).
  std::vector<double> known;
  for (double h : heights_)
    if (std::isfinite(h)) known.push_back(h);
  m.params.reference_height_m.reset();
  if (!known.empty()) m.params.reference_height_m = median_of(known);
  m.params.source = "landsight self-supervised loop";
  return m;
}

double SelfSupervisedLoop::holdout_nrmse() const {
  const std::size_t n = targets_.size();
  const auto n_train = static_cast<std::size_t>(
      std::floor((1.0 - params_.holdout_fraction) * static_cast<double>(n)));
  if (n_train < 1 || n_train >= n) return std::numeric_limits<double>::infinity();
  const LinearRegression part =
      fit_regression(std::span(histograms_).first(n_train),
                     std::span(targets_).first(n_train), params_.regression);
  std::vector<double> predicted;
  predicted.reserve(n - n_train);
  for (std::size_t i = n_train; i < n; ++i) predicted.push_back(part.predict(histograms_[i]));
  // nrmse is +inf when the holdout's truth has no range: never acceptable.
  return nrmse(predicted, std::span(targets_).subspan(n_train));
}

bool SelfSupervisedLoop::attempt_training() {
  last_nrmse_ = holdout_nrmse();
  if (!(last_nrmse_ <= params_.max_nrmse)) return false;
  model_ = build_model(false);
  appearance_threshold_ = obstacle_threshold(*model_).value_or(median_of(thresholds_));
  return true;
}

const Model& SelfSupervisedLoop::train_now() {
  require(dictionary_.has_value(), "ssl: cannot train: the texton dictionary is not learned yet");
  require(samples() >= params_.min_samples,
          "ssl: cannot train: " + std::to_string(samples()) + " samples, at least min_samples = " +
              std::to_string(params_.min_samples) + " needed");
  // The holdout NRMSE is still computed, for the record; it does not gate a forced training.
  last_nrmse_ = holdout_nrmse();
  Model m = build_model(true);
  appearance_threshold_ = *obstacle_threshold(m);  // build_model(true) has a classifier
  model_ = std::move(m);
  return *model_;
}

StageTimes SelfSupervisedLoop::times() const {
  StageTimes t = flow_.times();
  t.texton_distribution = times_.texton_distribution;
  t.regression = times_.regression;
  t.appearance_frames = times_.appearance_frames;
  t.texton_patches = times_.texton_patches;
  return t;
}

}  // namespace landsight
