#include "landsight/judge.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <string>

#include "landsight/error.h"
#include "landsight/resample.h"
#include "landsight/segment.h"
#include "pipeline/grid_histograms.h"

namespace landsight {

// ---------------------------------------------------------------------------------------------
// TextonBatch

TextonBatch::TextonBatch(Backend backend) : stage_(make_texton(backend)) {}
TextonBatch::~TextonBatch() = default;
TextonBatch::TextonBatch(TextonBatch&&) noexcept = default;
TextonBatch& TextonBatch::operator=(TextonBatch&&) noexcept = default;

std::string TextonBatch::name() const { return stage_->name(); }

void TextonBatch::configure(Shape shape, const TextonDictionary& dictionary, int max_patches) {
  if (max_patches < 1) throw Error("texton batch: max_patches must be >= 1");
  stage_->configure(shape, dictionary, max_patches);
  textons_ = dictionary.textons;
  labels_.assign(static_cast<std::size_t>(max_patches), 0);
  scratch_.assign(static_cast<std::size_t>(textons_), 0.0f);
  counts_.assign(static_cast<std::size_t>(textons_), 0);
}

void TextonBatch::run(const ImageView& image, std::span<const PatchPosition> positions,
                      std::span<const std::size_t> group_sizes, std::span<float> histograms) {
  if (textons_ == 0) throw Error("texton batch: run() before configure()");
  const std::size_t textons = static_cast<std::size_t>(textons_);
  if (histograms.size() != group_sizes.size() * textons) {
    throw Error("texton batch: " + std::to_string(histograms.size()) + " histogram values for " +
                std::to_string(group_sizes.size()) + " groups of " + std::to_string(textons) +
                " textons");
  }
  const std::size_t total = std::accumulate(group_sizes.begin(), group_sizes.end(), std::size_t{0});
  if (total != positions.size()) {
    throw Error("texton batch: the groups hold " + std::to_string(total) + " positions, " +
                std::to_string(positions.size()) + " given");
  }
  if (positions.size() > labels_.size()) {
    throw Error("texton batch: " + std::to_string(positions.size()) +
                " positions, configured for at most " + std::to_string(labels_.size()));
  }
  const std::span<std::uint16_t> labels(labels_.data(), positions.size());
  if (!positions.empty()) stage_->run(image, positions, labels, scratch_);

  // Each group's histogram with the stage's formula (counts as float / count as float), so it
  // is bit-identical to a run of the stage on that group alone.
  std::size_t begin = 0;
  for (std::size_t g = 0; g < group_sizes.size(); ++g) {
    const std::size_t n = group_sizes[g];
    std::fill(counts_.begin(), counts_.end(), 0);
    for (std::size_t i = begin; i < begin + n; ++i) ++counts_[labels[i]];
    const float nf = static_cast<float>(n);
    float* h = histograms.data() + g * textons;
    for (std::size_t k = 0; k < textons; ++k) {
      h[k] = n == 0 ? 0.0f : static_cast<float>(counts_[k]) / nf;
    }
    begin += n;
  }
}

// ---------------------------------------------------------------------------------------------
// judge_frame

void JudgeParams::validate() const {
  if (patches && *patches < 1) {
    throw Error("judge: patches = " + std::to_string(*patches) + " (must be >= 1)");
  }
  if ((grid_rows == 0) != (grid_cols == 0) || grid_rows < 0 || grid_cols < 0) {
    throw Error("judge: grid " + std::to_string(grid_rows) + "x" + std::to_string(grid_cols) +
                " (both >= 1, or 0x0 for no grid)");
  }
  if (threshold && !std::isfinite(*threshold)) throw Error("judge: threshold must be finite");
  if (!(std::isfinite(neighbour_weight) && neighbour_weight >= 0)) {
    throw Error("judge: neighbour_weight " + std::to_string(neighbour_weight) + " (must be finite and >= 0)");
  }
  if (height_m && !(std::isfinite(*height_m) && *height_m > 0)) {
    throw Error("judge: height " + std::to_string(*height_m) + " m (must be > 0)");
  }
  camera.validate();
}

namespace {

// k positions drawn in a group's rectangle, appended to `out`.
void append_positions(int x0, int y0, int w, int h, int p, int k, std::uint64_t seed,
                      std::vector<PatchPosition>& out) {
  const std::size_t begin = out.size();
  out.resize(begin + static_cast<std::size_t>(k));
  draw_patch_positions(x0, y0, w, h, p, seed, std::span<PatchPosition>(out).subspan(begin));
}

// eps-hat of `histogram`; the entropy and the novelty of `calibrated` (the K-patch histogram
// the classifier and the novelty were learnt on; the same as `histogram` when judging K).
Judgement judgement_of(const Model& model, std::span<const float> histogram,
                       std::span<const float> calibrated, std::size_t patches,
                       const std::optional<double>& threshold) {
  Judgement j;
  j.histogram.assign(histogram.begin(), histogram.end());
  j.eps_hat = model.regression.predict(j.histogram);
  if (model.naive_bayes) j.entropy = entropy(model.naive_bayes->posterior(calibrated));
  if (model.novelty) j.novelty = model.novelty->score(calibrated);
  j.patches = patches;
  if (threshold) j.obstacle = j.eps_hat > *threshold;
  return j;
}

// A group of positions: a rectangle of the image (every position whose patch lies inside it)
// or k positions drawn in it.
struct Group {
  int x0 = 0, y0 = 0, width = 0, height = 0;
  std::uint64_t seed = 0;
};

// The histograms of every group from random positions: one texton run. sizes[g]: positions.
void sampled_histograms(const Model& model, const ImageView& work, const std::vector<Group>& groups,
                        int k, Backend backend, std::vector<float>& histograms,
                        std::vector<std::size_t>& sizes) {
  const int p = model.dictionary.patch_size;
  std::vector<PatchPosition> positions;
  for (const Group& g : groups) {
    const std::size_t before = positions.size();
    append_positions(g.x0, g.y0, g.width, g.height, p, k, g.seed, positions);
    sizes.push_back(positions.size() - before);
  }
  if (positions.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw Error("judge: " + std::to_string(positions.size()) + " patch positions are too many");
  }
  histograms.assign(groups.size() * static_cast<std::size_t>(model.dictionary.textons), 0.0f);
  TextonBatch batch(backend);
  batch.configure(work.shape(), model.dictionary, static_cast<int>(std::max<std::size_t>(positions.size(), 1)));
  batch.run(work, positions, sizes, histograms);
}

// The histograms of every group from every position (`every`, sizes[g]: positions) and from
// the model's K positions (`calibrated`), both counted off one exact label grid of the segment
// stage. Counts / n in float, as the texton stage's formula, so `every` is bit-identical to a
// texton run over every position.
void every_position_histograms(const Model& model, const ImageView& work,
                               const std::vector<Group>& groups, int k, Backend backend,
                               std::vector<float>& every, std::vector<float>& calibrated,
                               std::vector<std::size_t>& sizes) {
  const int p = model.dictionary.patch_size;
  const std::size_t textons = static_cast<std::size_t>(model.dictionary.textons);
  std::unique_ptr<SegmentStage> stage = make_segment(backend);
  stage->configure(work.shape(), model.dictionary, model.regression,
                   grid_histograms::label_grid_params(p, work.shape()));
  const SegmentGrid grid = stage->grid();
  std::vector<float> map(static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols));
  stage->run(work, map);
  const std::span<const std::uint16_t> labels = stage->labels();
  const int gw = work.width - p + 1;

  every.assign(groups.size() * textons, 0.0f);
  calibrated.assign(groups.size() * textons, 0.0f);
  std::vector<std::uint32_t> counts(grid_histograms::kCountWays * textons);
  std::vector<PatchPosition> drawn;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const Group& r = groups[g];
    sizes.push_back(grid_histograms::of_rectangle(labels, gw, p, r.x0, r.y0, r.width, r.height, counts,
                                                  every.data() + g * textons));
    drawn.clear();
    append_positions(r.x0, r.y0, r.width, r.height, p, k, r.seed, drawn);
    grid_histograms::of_positions(labels, gw, drawn, counts, calibrated.data() + g * textons);
  }
}

}  // namespace

double ground_scale_factor(const Model& model, std::optional<double> height_m) {
  const std::optional<double>& reference = model.params.reference_height_m;
  if (!reference || !height_m || !std::isfinite(*height_m) || *height_m <= 0) return 1.0;
  const double scale = std::clamp(*height_m / *reference, kMinGroundScale, kMaxGroundScale);
  return std::abs(scale - 1.0) < kGroundScaleTolerance ? 1.0 : scale;
}

FrameJudgement judge_frame(const Model& model, const ImageView& image, const JudgeParams& params) {
  params.validate();
  const int p = model.dictionary.patch_size;
  const int channels = model.dictionary.channels();
  if (image.empty() || image.width < 1 || image.height < 1) {
    throw Error("judge: empty image");
  }
  if (image.channels != channels) {
    throw Error("judge: image has " + std::to_string(image.channels) + " channel(s); the model's " +
                std::string(pixel_format_name(model.dictionary.format)) + " textons need " +
                std::to_string(channels));
  }
  // The image the patches are cut from: the given one, or resampled to the model's ground
  // scale. Cells and the landing choice are reported in the given image's pixels either way
  // (the grid cuts both alike, so cell i is cell i).
  const double scale = params.ground_scale ? ground_scale_factor(model, params.height_m) : 1.0;
  Image scaled;
  ImageView work = image;
  if (scale != 1.0) {
    scaled = resample_image(image, scaled_shape(image.shape(), scale));
    work = scaled.view();
  }
  if (work.width < p || work.height < p) {
    throw Error("judge: image of " + std::to_string(work.width) + "x" + std::to_string(work.height) +
                " px" + (scale != 1.0 ? " (resampled to the model's ground scale)" : "") +
                " is smaller than the model's " + std::to_string(p) + "x" + std::to_string(p) + " px patch");
  }
  const bool every = params.every_position || (!params.patches && model.params.judge_every_position);
  const int k = params.patches.value_or(model.params.patches_per_image);

  FrameJudgement out;
  out.threshold = params.threshold ? params.threshold : obstacle_threshold(model);
  out.ground_scale = scale;

  std::vector<CellRect> rects;  // of `work`
  if (params.grid_rows > 0) {
    rects = grid_cells(work.width, work.height, params.grid_rows, params.grid_cols);
    for (const CellRect& r : rects) {
      if (r.width < p || r.height < p) {
        throw Error("judge: grid " + std::to_string(params.grid_rows) + "x" +
                    std::to_string(params.grid_cols) + ": cells of " + std::to_string(r.width) +
                    "x" + std::to_string(r.height) + " px are smaller than the model's " +
                    std::to_string(p) + "x" + std::to_string(p) + " px patch");
      }
    }
  }

  // Group 0: the whole image (seed); group 1 + i: cell i (seed + 1 + i).
  std::vector<Group> groups{{0, 0, work.width, work.height, params.seed}};
  for (std::size_t i = 0; i < rects.size(); ++i) {
    groups.push_back({rects[i].x, rects[i].y, rects[i].width, rects[i].height, params.seed + 1 + i});
  }
  std::vector<float> histograms, calibrated;
  std::vector<std::size_t> sizes;
  if (every) {
    every_position_histograms(model, work, groups, k, params.segment_backend, histograms, calibrated, sizes);
  } else {
    sampled_histograms(model, work, groups, k, params.backend, histograms, sizes);
  }

  const std::size_t textons = static_cast<std::size_t>(model.dictionary.textons);
  const std::span<const float> all(histograms);
  const std::span<const float> cal(every ? calibrated : histograms);
  out.whole = judgement_of(model, all.subspan(0, textons), cal.subspan(0, textons), sizes[0], out.threshold);
  if (rects.empty()) return out;

  const std::vector<CellRect> reported =
      scale != 1.0 ? grid_cells(image.width, image.height, params.grid_rows, params.grid_cols) : rects;
  std::vector<double> values;
  for (std::size_t i = 0; i < rects.size(); ++i) {
    CellJudgement c;
    c.row = static_cast<int>(i) / params.grid_cols;
    c.col = static_cast<int>(i) % params.grid_cols;
    c.rect = reported[i];
    c.judgement = judgement_of(model, all.subspan((1 + i) * textons, textons),
                               cal.subspan((1 + i) * textons, textons), sizes[1 + i], out.threshold);
    values.push_back(c.judgement.eps_hat);
    out.cells.push_back(std::move(c));
  }
  GridLandingParams lp;
  lp.rows = params.grid_rows;
  lp.cols = params.grid_cols;
  lp.neighbour_weight = params.neighbour_weight;
  // No threshold: every cell counts as safe, so the lowest one is still reported.
  lp.threshold = out.threshold ? *out.threshold : std::numeric_limits<double>::infinity();
  const Intrinsics camera = params.camera.resolved(image.width, image.height);
  out.landing = choose_landing_cell(values, lp, image.width, image.height, camera,
                                    params.height_m.value_or(1.0));
  if (!params.height_m) out.landing->move_x_m = out.landing->move_y_m = 0.0;
  return out;
}

}  // namespace landsight
