// Scoring the segmentation and the landing strategies against the renderer's truth (see
// scoring.h).
#include "eval/scoring.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/judge.h"
#include "landsight/landing.h"
#include "landsight/metrics.h"

namespace landsight::eval {

Backend fastest_cpu(std::string_view stage) {
  for (Backend b : auto_preference(stage)) {
    if (b == Backend::opencl) continue;
    if (stage_has_port(stage, b) && backend_status(b).available) return b;
  }
  return Backend::scalar;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Calls f(index, gx0, gx1, gy0, gy1) for every window of the segment stage's layout (rows x
// cols at `stride`), with the inclusive range of s x s grid positions inside it (positions x0 ..
// x0 + window - patch lie inside a window starting at x0).
template <class F>
void for_each_grid_window(int rows, int cols, int window, int patch, int stride, int s, int gw,
                          int gh, F&& f) {
  const int span = window - patch;
  for (int i = 0; i < rows; ++i) {
    const int y0 = i * stride;
    const int gy0 = (y0 + s - 1) / s, gy1 = std::min(gh - 1, (y0 + span) / s);
    for (int j = 0; j < cols; ++j) {
      const int x0 = j * stride;
      const int gx0 = (x0 + s - 1) / s, gx1 = std::min(gw - 1, (x0 + span) / s);
      f(static_cast<std::size_t>(i) * cols + j, gx0, gx1, gy0, gy1);
    }
  }
}

// map_from_grid for a regression that is not linear in the histogram: per-texton integral images
// of the label counts, then each window's histogram through the model (slow, 4 K lookups per
// window; the eval's stride experiment only).
std::vector<float> counted_map_from_grid(const std::uint16_t* grid_labels, int gw, int gh, int patch,
                                         const LinearRegression& regression, int window, int stride,
                                         int s, int cols, int rows) {
  const std::size_t k_count = regression.weights.size();
  const std::size_t iw = static_cast<std::size_t>(gw) + 1;
  // [y][x][k]: the counts of texton k over grid positions (< x, < y).
  std::vector<std::int32_t> integral(iw * (static_cast<std::size_t>(gh) + 1) * k_count, 0);
  auto at = [&](std::size_t k, int x, int y) -> std::int32_t& {
    return integral[(static_cast<std::size_t>(y) * iw + static_cast<std::size_t>(x)) * k_count + k];
  };
  std::vector<std::int32_t> line(k_count);
  for (int y = 0; y < gh; ++y) {
    std::fill(line.begin(), line.end(), 0);
    for (int x = 0; x < gw; ++x) {
      ++line[grid_labels[static_cast<std::size_t>(y) * gw + x]];
      const std::int32_t* above = &at(0, x + 1, y);
      std::int32_t* out = &at(0, x + 1, y + 1);
      for (std::size_t k = 0; k < k_count; ++k) out[k] = above[k] + line[k];
    }
  }
  std::vector<float> map(static_cast<std::size_t>(rows) * cols);
  std::vector<float> histogram(k_count);
  for_each_grid_window(rows, cols, window, patch, stride, s, gw, gh,
                       [&](std::size_t w, int gx0, int gx1, int gy0, int gy1) {
    const float n = static_cast<float>((gx1 - gx0 + 1) * (gy1 - gy0 + 1));
    for (std::size_t k = 0; k < k_count; ++k) {
      const std::int32_t c = at(k, gx1 + 1, gy1 + 1) - at(k, gx0, gy1 + 1) - at(k, gx1 + 1, gy0) + at(k, gx0, gy0);
      histogram[k] = static_cast<float>(c) / n;
    }
    map[w] = static_cast<float>(regression.predict(histogram));
  });
  return map;
}

// The map from labels on the s x s grid of patch positions (grid_labels: gh x gw, position
// (gx * s, gy * s)), windows laid out as the segment stage lays them.
std::vector<float> map_from_grid(const std::uint16_t* grid_labels, int gw, int gh, Shape image,
                                 int patch, const LinearRegression& regression, int window,
                                 int stride, int s) {
  const int cols = (image.width - window) / stride + 1;
  const int rows = (image.height - window) / stride + 1;
  if (regression.features != RegressionFeatures::histogram) {
    return counted_map_from_grid(grid_labels, gw, gh, patch, regression, window, stride, s, cols, rows);
  }
  // Integral image of the labels' weights over the grid.
  std::vector<double> integral(static_cast<std::size_t>(gw + 1) * (gh + 1), 0.0);
  auto at = [&](int x, int y) -> double& {
    return integral[static_cast<std::size_t>(y) * (gw + 1) + x];
  };
  for (int y = 0; y < gh; ++y) {
    double line = 0.0;
    for (int x = 0; x < gw; ++x) {
      line += regression.weights[grid_labels[static_cast<std::size_t>(y) * gw + x]];
      at(x + 1, y + 1) = at(x + 1, y) + line;
    }
  }
  std::vector<float> map(static_cast<std::size_t>(rows) * cols);
  for_each_grid_window(rows, cols, window, patch, stride, s, gw, gh,
                       [&](std::size_t w, int gx0, int gx1, int gy0, int gy1) {
    const double n = static_cast<double>(gx1 - gx0 + 1) * (gy1 - gy0 + 1);
    const double sum = at(gx1 + 1, gy1 + 1) - at(gx0, gy1 + 1) - at(gx1 + 1, gy0) + at(gx0, gy0);
    map[w] = static_cast<float>(regression.response(regression.intercept + sum / n));
  });
  return map;
}

// Per window of the layout, its share of obstacle pixels.
std::vector<double> window_shares(const Image& mask, int window, int stride) {
  const int w = mask.width(), h = mask.height();
  std::vector<long> integral(static_cast<std::size_t>(w + 1) * (h + 1), 0);
  for (int y = 0; y < h; ++y) {
    long line = 0;
    const std::uint8_t* row = mask.row(y);
    for (int x = 0; x < w; ++x) {
      line += row[x] != 0;
      integral[static_cast<std::size_t>(y + 1) * (w + 1) + x + 1] =
          integral[static_cast<std::size_t>(y) * (w + 1) + x + 1] + line;
    }
  }
  const int cols = (w - window) / stride + 1, rows = (h - window) / stride + 1;
  std::vector<double> out(static_cast<std::size_t>(rows) * cols);
  auto I = [&](int x, int y) { return integral[static_cast<std::size_t>(y) * (w + 1) + x]; };
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const int x0 = j * stride, y0 = i * stride, x1 = x0 + window, y1 = y0 + window;
      out[static_cast<std::size_t>(i) * cols + j] =
          static_cast<double>(I(x1, y1) - I(x0, y1) - I(x1, y0) + I(x0, y0)) /
          (static_cast<double>(window) * window);
    }
  }
  return out;
}

void score_windows(const std::vector<float>& map, const std::vector<double>& shares,
                   WindowScores& into) {
  for (std::size_t k = 0; k < map.size(); ++k) {
    if (shares[k] >= kSegmentPositiveShare) into.positive.push_back(map[k]);
    else if (shares[k] == 0.0) into.negative.push_back(map[k]);
  }
}

}  // namespace

void WindowScores::append(const WindowScores& other) {
  positive.insert(positive.end(), other.positive.begin(), other.positive.end());
  negative.insert(negative.end(), other.negative.begin(), other.negative.end());
}

double WindowScores::auc() const {
  if (positive.empty() || negative.empty()) return kNaN;
  std::vector<double> scores;
  std::vector<bool> truth;
  scores.reserve(positive.size() + negative.size());
  for (float v : positive) { scores.push_back(v); truth.push_back(true); }
  for (float v : negative) { scores.push_back(v); truth.push_back(false); }
  return auc_mann_whitney(scores, truth);
}

std::vector<float> strided_exact_map(std::span<const std::uint16_t> labels, Shape image, int patch,
                                     const LinearRegression& regression, int window, int stride,
                                     int s) {
  require(s >= 1, "segment: the position stride must be >= 1");
  const int lw = image.width - patch + 1, lh = image.height - patch + 1;
  require(labels.size() == static_cast<std::size_t>(lw) * lh, "segment: label grid size mismatch");
  const int gw = (lw + s - 1) / s, gh = (lh + s - 1) / s;
  std::vector<std::uint16_t> grid(static_cast<std::size_t>(gw) * gh);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx)
      grid[static_cast<std::size_t>(gy) * gw + gx] =
          labels[static_cast<std::size_t>(gy * s) * lw + gx * s];
  return map_from_grid(grid.data(), gw, gh, image, patch, regression, window, stride, s);
}

std::vector<SegmentedScene> segment_keyframes(const AppearanceModel& model,
                                              const std::vector<SceneRecord>& records,
                                              const std::vector<FrameRef>& test,
                                              const SegmentParams& p, bool all_strides) {
  SegmentParams params = p;
  params.mode = SegmentMode::exact;
  std::vector<SegmentedScene> out;
  std::unique_ptr<SegmentStage> stage = make_segment(fastest_cpu("segment"));
  Shape configured{};
  // The keyframes of each scene among the test frames.
  std::vector<std::pair<int, int>> wanted;  // (scene, frame)
  for (const FrameRef& r : test) wanted.emplace_back(r.scene, r.frame);
  std::sort(wanted.begin(), wanted.end());
  int last_scene = -1;
  for (std::size_t s = 0; s < records.size(); ++s) {
    const SceneRecord& rec = records[s];
    for (const KeyFrame& k : rec.keyframes) {
      if (!std::binary_search(wanted.begin(), wanted.end(), std::make_pair(static_cast<int>(s), k.index)))
        continue;
      if (last_scene != static_cast<int>(s)) {
        out.push_back(SegmentedScene{});
        out.back().scene = static_cast<int>(s);
        last_scene = static_cast<int>(s);
      }
      if (!(k.bgr.shape() == configured)) {
        stage->configure(k.bgr.shape(), model.dictionary, model.regression, params);
        configured = k.bgr.shape();
      }
      const SegmentGrid grid = stage->grid();
      std::vector<float> map(static_cast<std::size_t>(grid.rows) * grid.cols);
      stage->run(k.bgr.view(), map);
      const std::vector<double> shares = window_shares(k.mask, params.window, params.stride);
      SegmentedScene& into = out.back();
      ++into.keyframes;
      score_windows(map, shares, into.strides[0]);
      if (!all_strides) continue;
      for (std::size_t i = 1; i < kPositionStrides.size(); ++i) {
        const std::vector<float> m =
            strided_exact_map(stage->labels(), k.bgr.shape(), model.dictionary.patch_size,
                              model.regression, params.window, params.stride, kPositionStrides[i]);
        score_windows(m, shares, into.strides[i]);
      }
    }
  }
  return out;
}

void LandingScore::add(const LandingScore& o) {
  decisions += o.decisions;
  chosen += o.chosen;
  free += o.free;
  no_free_place += o.no_free_place;
}

double LandingScore::rate() const {
  return chosen > 0 ? static_cast<double>(free) / chosen : kNaN;
}

double KeyframeJudgements::auc() const {
  const long pos = std::count(obstacle.begin(), obstacle.end(), true);
  if (pos == 0 || pos == static_cast<long>(obstacle.size())) return kNaN;
  return landsight::auc(eps_hat, obstacle);
}

std::vector<LandingScore> grid_landing(const AppearanceModel& model,
                                       const std::vector<SceneRecord>& records,
                                       const std::vector<FrameRef>& test, KeyframeJudgements* still,
                                       std::vector<LandingScore>* lowest) {
  std::vector<LandingScore> out(records.size());
  if (lowest) lowest->assign(records.size(), LandingScore{});
  std::vector<std::pair<int, int>> wanted;  // (scene, frame)
  for (const FrameRef& r : test) wanted.emplace_back(r.scene, r.frame);
  std::sort(wanted.begin(), wanted.end());
  Model m;
  m.dictionary = model.dictionary;
  m.regression = model.regression;
  m.naive_bayes = model.naive_bayes;
  m.params.format = model.dictionary.format;
  m.params.judge_every_position = model.judge_every_position;
  JudgeParams params;
  params.grid_rows = kLandingGridRows;
  params.grid_cols = kLandingGridCols;
  params.neighbour_weight = model.grid_neighbour_weight;
  params.threshold = model.appearance_threshold;
  params.backend = fastest_cpu("texton");
  params.segment_backend = fastest_cpu("segment");
  // The paper's rule on the same cell values: the lowest cell (neighbour weight 0).
  const GridLandingParams lowest_rule{kLandingGridRows, kLandingGridCols, model.appearance_threshold, 0.0};
  std::vector<double> values;
  const auto score_choice = [](LandingScore& score, const FrameRecord& r, const std::optional<GridChoice>& c) {
    ++score.decisions;
    if (!c || c->index < 0) return;
    ++score.chosen;
    score.free += r.cell_obstacle[static_cast<std::size_t>(c->index)] == 0.0f;
  };
  for (std::size_t s = 0; s < records.size(); ++s) {
    const SceneRecord& rec = records[s];
    // K per group as the loop and `landsight predict` draw them (the model's K, at most what
    // the recording kept per frame when that is fewer); judging every position, K is the
    // entropy's, which no score here reads.
    const int k = model.test_patches > 0 ? model.test_patches : rec.patches_per_frame;
    m.params.patches_per_image = k;
    params.camera = rec.scene.camera.resolved(rec.scene.image.width, rec.scene.image.height);
    for (const KeyFrame& key : rec.keyframes) {
      if (!std::binary_search(wanted.begin(), wanted.end(), std::make_pair(static_cast<int>(s), key.index)))
        continue;
      const FrameRecord& r = rec.frames[static_cast<std::size_t>(key.index)];
      bool any_free = false;
      for (float v : r.cell_obstacle) any_free = any_free || v == 0.0f;
      if (!any_free && !still) {
        ++out[s].no_free_place;
        if (lowest) ++(*lowest)[s].no_free_place;
        continue;
      }
      params.seed = rec.atlas_seed + static_cast<std::uint64_t>(key.index);
      const FrameJudgement j = judge_frame(m, key.bgr.view(), params);
      if (still) {
        still->eps_hat.push_back(j.whole.eps_hat);
        still->obstacle.push_back(r.obstacle);
      }
      if (!any_free) {
        ++out[s].no_free_place;
        if (lowest) ++(*lowest)[s].no_free_place;
        continue;
      }
      score_choice(out[s], r, j.landing);
      if (lowest) {
        values.clear();
        for (const CellJudgement& c : j.cells) values.push_back(c.judgement.eps_hat);
        score_choice((*lowest)[s], r,
                     choose_landing_cell(values, lowest_rule, key.bgr.width(), key.bgr.height(), params.camera, 1.0));
      }
    }
  }
  return out;
}

FlyingLanding flying_landing(const SceneRecord& rec, double min_speed) {
  FlyingLanding out;
  SafeRunParams params;
  params.min_speed = min_speed;
  const int n = static_cast<int>(rec.frames.size());
  const int stretch = std::max(1, static_cast<int>(std::lround(kFlyingStretchSeconds * rec.scene.fps)));
  auto decide = [&](int first, int last, LandingScore& score) {
    std::vector<PathFrame> path;
    bool any_free = false;
    for (int f = first; f < last; ++f) {
      const FrameRecord& r = rec.frames[static_cast<std::size_t>(f)];
      PathFrame p;
      p.roughness = r.flow_valid ? r.eps_star : kNaN;
      p.threshold = r.threshold;
      p.speed = r.speed;
      path.push_back(p);
      any_free = any_free || (r.moving && r.footprint_obstacle == 0.0);
    }
    if (!any_free) {
      ++score.no_free_place;
      return;
    }
    ++score.decisions;
    const SafeRun run = longest_safe_run(path, params);
    if (!run.found()) return;
    ++score.chosen;
    score.free += rec.frames[static_cast<std::size_t>(first + run.middle)].footprint_obstacle == 0.0;
  };
  for (int first = 0; first < n; first += stretch) decide(first, std::min(n, first + stretch), out.stretches);
  decide(0, n, out.flight);
  return out;
}

double time_exact_map(const AppearanceModel& model, const Image& bgr, const SegmentParams& p,
                      int repeats) {
  using Clock = std::chrono::steady_clock;
  SegmentParams params = p;
  params.mode = SegmentMode::exact;
  std::unique_ptr<SegmentStage> stage = make_segment(fastest_cpu("segment"));
  stage->configure(bgr.shape(), model.dictionary, model.regression, params);
  std::vector<float> map(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
  stage->run(bgr.view(), map);  // warm
  const auto t0 = Clock::now();
  for (int r = 0; r < repeats; ++r) stage->run(bgr.view(), map);
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / repeats;
}

std::array<double, kPositionStrides.size()> time_position_strides(const AppearanceModel& model,
                                                                  const Image& bgr,
                                                                  const SegmentParams& p,
                                                                  int repeats) {
  using Clock = std::chrono::steady_clock;
  SegmentParams params = p;
  params.mode = SegmentMode::exact;
  std::array<double, kPositionStrides.size()> out{};
  const Shape shape = bgr.shape();
  const int patch = model.dictionary.patch_size;
  out[0] = time_exact_map(model, bgr, params, repeats);
  for (std::size_t i = 1; i < kPositionStrides.size(); ++i) {
    const int s = kPositionStrides[i];
    const int lw = shape.width - patch + 1, lh = shape.height - patch + 1;
    const int gw = (lw + s - 1) / s, gh = (lh + s - 1) / s;
    std::vector<PatchPosition> positions;
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx) positions.push_back({gx * s, gy * s});
    std::unique_ptr<TextonStage> texton = make_texton(fastest_cpu("texton"));
    texton->configure(shape, model.dictionary, static_cast<int>(positions.size()));
    std::vector<std::uint16_t> labels(positions.size());
    std::vector<float> histogram(static_cast<std::size_t>(model.dictionary.textons));
    std::vector<float> map;
    auto once = [&] {
      texton->run(bgr.view(), positions, labels, histogram);
      map = map_from_grid(labels.data(), gw, gh, shape, patch, model.regression, params.window,
                          params.stride, s);
    };
    once();
    const auto t0 = Clock::now();
    for (int r = 0; r < repeats; ++r) once();
    out[i] = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / repeats;
  }
  return out;
}

double time_texton_patches(const TextonDictionary& dictionary, const Image& bgr, int patches,
                           int repeats) {
  using Clock = std::chrono::steady_clock;
  std::vector<PatchPosition> positions(static_cast<std::size_t>(patches));
  draw_patch_positions(0, 0, bgr.width(), bgr.height(), dictionary.patch_size, 1, positions);
  std::unique_ptr<TextonStage> texton = make_texton(fastest_cpu("texton"));
  texton->configure(bgr.shape(), dictionary, patches);
  std::vector<std::uint16_t> labels(positions.size());
  std::vector<float> histogram(static_cast<std::size_t>(dictionary.textons));
  texton->run(bgr.view(), positions, labels, histogram);
  const auto t0 = Clock::now();
  for (int r = 0; r < repeats; ++r) texton->run(bgr.view(), positions, labels, histogram);
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / repeats;
}

}  // namespace landsight::eval
