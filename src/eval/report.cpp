// Writing the evaluation's JSON, Markdown report and plots (see report.h).
#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/defaults_eval.h"
#include "eval/plot.h"
#include "eval/statistics.h"
#include "eval/format.h"
#include "io/atomic_file.h"
#include "io/segment_map.h"
#include "landsight/error.h"
#include "landsight/model.h"
#include "landsight/segment.h"

namespace landsight::eval {
namespace {

using nlohmann::json;

// The paper's numbers (METHOD.md "Evaluation", paper Tables II-IV and the timing table).
constexpr double kPaperDetectTp[] = {0.99, 0.95, 0.96, 0.91};
constexpr double kPaperDetectFp[] = {0.12, 0.24, 0.01, 0.00};
constexpr double kPaperNrmse[] = {10.8, 12.7, 20.7, 19.1};
constexpr double kPaperAppTp[] = {0.96, 0.96, 0.97, 0.96};
constexpr double kPaperAppFp[] = {0.00, 0.20, 0.51, 0.18};
const std::map<std::string, std::vector<double>> kPaperKfold = {
    {"kfold1/outdoor/auc", {0.79, 0.77, 0.83, 0.84, 0.80, 0.81, 0.81, 0.80, 0.80}},
    {"kfold1/outdoor/nrmse", {15.4, 17.5, 16.4, 16.1, 16.2, 18.9, 14.0, 14.4, 12.9}},
    {"kfold1/indoor/auc", {0.72, 0.75, 0.81, 0.67, 0.77, 0.78, 0.80, 0.75, 0.64}},
    {"kfold1/indoor/nrmse", {13.0, 13.6, 17.7, 14.8, 12.8, 15.2, 15.9, 13.9, 13.4}},
    {"kfold2/outdoor/auc", {0.23, 0.68, 0.31, 0.90, 0.83, 0.22, 0.85, 0.75, 0.93}},
    {"kfold2/outdoor/nrmse", {84.2, 87.2, 43.8, 22.9, 33.2, 27.0, 21.8, 52.9, 18.1}},
    {"kfold2/indoor/auc", {0.52, 0.68, 0.37, 0.73, 0.65, 0.69, 0.82, 0.44, 0.85}},
    {"kfold2/indoor/nrmse", {30.0, 29.1, 34.8, 22.2, 83.3, 24.1, 28.9, 72.1, 27.6}},
};

std::string fmt(double v, int decimals) { return report_fixed(v, decimals); }
std::string pct(double fraction, int decimals = 1) { return fmt(100.0 * fraction, decimals); }

// Six significant digits: the report's numbers, without the file size of full doubles.
json number(double v) { return report_number(v); }

json confusion_json(const Confusion& c) {
  return {{"tp", c.tp}, {"fp", c.fp}, {"tn", c.tn}, {"fn", c.fn},
          {"tp_rate", number(c.tp_rate())}, {"fp_rate", number(c.fp_rate())}};
}

json roc_json(const std::vector<RocPoint>& roc) {
  json a = json::array();
  for (const RocPoint& p : roc) a.push_back({number(p.fpr), number(p.tpr)});
  return a;
}

json appearance_json(const AppearanceResult& r) {
  return {{"frames", r.frames},
          {"positives", r.positives},
          {"moving_frames", r.moving_frames},
          {"auc", number(r.auc)},
          {"auc_vs_eps", number(r.auc_vs_eps)},
          {"nrmse", number(r.nrmse)},
          {"appearance_threshold", number(r.appearance_threshold)},
          {"confusion", confusion_json(r.confusion)},
          {"threshold", number(r.threshold)},
          {"confusion_eps_threshold", confusion_json(r.confusion_eps_threshold)},
          {"naive_bayes_error", number(r.naive_bayes_error)},
          {"naive_bayes_label_error", number(r.naive_bayes_label_error)},
          {"mean_entropy", number(r.mean_entropy)},
          {"roc", roc_json(r.roc)}};
}

json fold_json(const FoldResult& f) {
  return {{"name", f.name}, {"train_frames", f.train_frames}, {"samples", f.samples},
          {"test", appearance_json(f.result)}};
}

json experiment_json(const Experiment& e) {
  json folds = json::array();
  for (const FoldResult& f : e.folds) folds.push_back(fold_json(f));
  json sweep = json::array();
  for (const PatchSweepPoint& p : e.patch_sweep) {
    sweep.push_back({{"train_patches", p.train_patches}, {"test_patches", p.test_patches},
                     {"mean_auc", number(p.auc)},
                     {"grid_landing", {{"chosen", p.grid_landing.chosen}, {"free", p.grid_landing.free},
                                       {"rate", number(p.grid_landing.rate())}}}});
  }
  return {{"name", e.name},           {"patch_sweep", sweep},           {"environment", e.environment},
          {"mean_auc", number(e.mean_auc)}, {"mean_auc_vs_eps", number(e.mean_auc_vs_eps)},
          {"mean_nrmse", number(e.mean_nrmse)},
          {"mean_entropy", number(e.mean_entropy)}, {"pooled_auc", number(e.pooled_auc)},
          {"keyframes", e.keyframes}, {"keyframe_auc", number(e.keyframe_auc)},
          {"keyframe_auc_sampled", number(e.keyframe_auc_sampled)},
          {"pooled_roc", roc_json(e.pooled_roc)}, {"folds", folds}};
}

double per_frame_ms(double seconds, long frames) {
  return frames > 0 ? 1000.0 * seconds / static_cast<double>(frames) : std::nan("");
}

struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void add(double v) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  std::string text(int d, double scale = 1.0) const {
    if (!(lo <= hi)) return "–";
    return fmt(lo * scale, d) + "–" + fmt(hi * scale, d);
  }
};

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  io::write_png_atomic(path, image);
}

// Roughness trace of one scene: eps* per frame, the threshold, eps-hat of the Table III model on
// its test frames, and the frames with an obstacle in view shaded.
cv::Mat trace_plot(const SceneRecord& rec, const FoldResult& fold, double train_fraction) {
  Chart c;
  c.title = rec.name + " (" + rec.environment + "): roughness per frame";
  c.x_label = "frame";
  c.y_label = "px/frame";
  c.band_label = "obstacle in view (truth)";
  Series eps{{}, {}, cv::Scalar(180, 119, 31), 1, false, "eps* (flow)"};
  Series thr{{}, {}, cv::Scalar(40, 39, 214), 1, true, "threshold (eq. 8)"};
  Series hat{{}, {}, cv::Scalar(44, 160, 44), 2, false, "eps-hat (appearance, test)"};
  const int n = static_cast<int>(rec.frames.size());
  const int cut = static_cast<int>(std::lround(train_fraction * n));
  int band_start = -1;
  for (int f = 0; f < n; ++f) {
    const FrameRecord& r = rec.frames[static_cast<std::size_t>(f)];
    eps.x.push_back(f);
    eps.y.push_back(r.flow_valid && r.moving ? r.eps_star : NAN);
    thr.x.push_back(f);
    thr.y.push_back(r.moving ? r.threshold : NAN);
    if (f >= cut && static_cast<std::size_t>(f - cut) < fold.result.eps_hat.size()) {
      hat.x.push_back(f);
      hat.y.push_back(fold.result.eps_hat[static_cast<std::size_t>(f - cut)]);
    }
    if (r.obstacle && band_start < 0) band_start = f;
    if ((!r.obstacle || f == n - 1) && band_start >= 0) {
      c.bands.push_back({band_start - 0.5, f + 0.5});
      band_start = -1;
    }
  }
  double ymax = 0;
  for (double v : eps.y) {
    if (std::isfinite(v)) ymax = std::max(ymax, v);
  }
  c.x_min = 0;
  c.x_max = std::max(1, n - 1);
  c.y_min = 0;
  c.y_max = std::max(0.1, ymax * 1.1);
  c.series = {eps, thr, hat};
  return draw_chart(c);
}

cv::Mat roc_plot(const Experiment& e) {
  Chart c;
  c.title = e.name + ": ROC of eps-hat per fold (pooled AUC " + fmt(e.pooled_auc, 2) + ")";
  c.x_label = "false positive rate";
  c.y_label = "true positive rate";
  c.x_min = 0;
  c.x_max = 1;
  c.y_min = 0;
  c.y_max = 1;
  c.diagonal = true;
  for (std::size_t i = 0; i < e.folds.size(); ++i) {
    Series s;
    s.colour = series_colour(static_cast<int>(i));
    for (const RocPoint& p : e.folds[i].result.roc) {
      s.x.push_back(p.fpr);
      s.y.push_back(p.tpr);
    }
    if (e.folds.size() <= 10) s.label = e.folds[i].name + " (" + fmt(e.folds[i].result.auc, 2) + ")";
    c.series.push_back(std::move(s));
  }
  Series pooled;
  pooled.colour = cv::Scalar(0, 0, 0);
  pooled.thickness = 3;
  pooled.label = "pooled";
  for (const RocPoint& p : e.pooled_roc) {
    pooled.x.push_back(p.fpr);
    pooled.y.push_back(p.tpr);
  }
  c.series.push_back(std::move(pooled));
  return draw_chart(c, 720, 560);
}

// The keyframe, its segmentation map (exact mode) and the renderer's obstacle mask, under
// one model; the map's colours on the scale anchored on the threshold (the same in every
// picture), with its legend; the borders no window covers hatched as "no data".
cv::Mat segmentation_plot(const KeyFrame& key, const AppearanceModel& model, const SegmentParams& p,
                          double threshold) {
  SegmentParams params = p;
  params.mode = SegmentMode::exact;
  auto stage = make_segment(Backend::scalar);
  const Image& bgr = key.bgr;
  stage->configure(bgr.shape(), model.dictionary, model.regression, params);
  const SegmentGrid grid = stage->grid();
  std::vector<float> map(static_cast<std::size_t>(grid.rows) * grid.cols);
  stage->run(bgr.view(), map);
  const cv::Mat frame(bgr.height(), bgr.width(), CV_8UC3, const_cast<std::uint8_t*>(bgr.data()));
  io::SegmentMapRender render;
  render.threshold = threshold;
  render.mark_no_data = true;
  const cv::Mat seg = io::render_segment_map(
      map, io::SegmentMapGeometry{bgr.shape(), grid, params.window, params.stride}, render);
  cv::Mat truth(bgr.height(), bgr.width(), CV_8UC3);
  for (int y = 0; y < bgr.height(); ++y)
    for (int x = 0; x < bgr.width(); ++x)
      truth.at<cv::Vec3b>(y, x) = key.mask.at(x, y) != 0 ? cv::Vec3b(255, 255, 255) : cv::Vec3b(0, 0, 0);
  cv::Mat row;
  cv::hconcat(std::vector<cv::Mat>{frame, seg, truth}, row);
  cv::Mat out;
  cv::vconcat(row, io::anchored_legend(threshold, row.cols), out);
  return out;
}

// Pooled over the scenes of an environment (all environments for ""), the window scores of
// one fold type and the landing scores.
struct Pooled {
  WindowScores k1, k2;
  std::array<WindowScores, kPositionStrides.size()> strides;
  LandingScore grid1, grid2, grid1_lowest, grid2_lowest, fly, fly_flight;
};

std::string rate_text(const LandingScore& l) {
  if (l.chosen == 0) return "–";
  return pct(l.rate(), 0) + " % (" + std::to_string(l.free) + "/" + std::to_string(l.chosen) + ")";
}

// Sections 8 and 9: the segmentation and the landing strategies scored against the renderer's
// truth (scoring.h).
void scored_sections(std::ostringstream& md, const EvalResults& res, const EvalOptions& options) {
  const auto& recs = res.records;
  if (res.scores.size() != recs.size()) return;
  std::map<std::string, Pooled> env;
  Pooled all;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const SceneScores& sc = res.scores[i];
    for (Pooled* p : {&env[recs[i].environment], &all}) {
      p->k1.append(sc.kfold1);
      p->k2.append(sc.kfold2);
      p->grid1.add(sc.grid_kfold1);
      p->grid2.add(sc.grid_kfold2);
      p->grid1_lowest.add(sc.grid_kfold1_lowest);
      p->grid2_lowest.add(sc.grid_kfold2_lowest);
      p->fly.add(sc.flying.stretches);
      p->fly_flight.add(sc.flying.flight);
    }
  }
  const SegmentParams& sp = options.record.preset.segment;
  md << "\n## 8. Segmentation scored against the renderer's masks\n\n"
     << "The sliding-window map of eps-hat (exact mode: every patch position; windows of "
     << sp.window << " px every " << sp.stride << " px) on " << options.record.keyframes
     << " frames per scene spread evenly over its flight, each under the model of the fold that "
        "tests it: K-fold 1 (random folds of the environment, as Table IV, so the scene's other "
        "frames trained the model) and K-fold 2 (the scene left out: an unseen flight). A window "
        "is an obstacle window when at least "
     << pct(kSegmentPositiveShare, 0)
     << " % of its pixels see an obstacle and a clear one when none does; windows in between are "
        "left out. AUC of eps-hat, obstacle windows against clear ones, pooled over the scene's "
        "frames. The paper shows segmentation maps but scores none.\n\n"
     << "| scene | env | frames | obstacle / clear windows | AUC, K-fold 1 | AUC, K-fold 2 |\n"
     << "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const SceneScores& sc = res.scores[i];
    md << "| " << recs[i].name << " | " << recs[i].environment << " | " << sc.keyframes << " | "
       << sc.kfold1.positive.size() << " / " << sc.kfold1.negative.size() << " | "
       << fmt(sc.kfold1_auc, 2) << " | " << fmt(sc.kfold2_auc, 2) << " |\n";
  }
  for (const auto& [name, p] : env) {
    md << "| **pooled** | " << name << " | | " << p.k1.positive.size() << " / "
       << p.k1.negative.size() << " | " << fmt(p.k1.auc(), 2) << " | " << fmt(p.k2.auc(), 2)
       << " |\n";
  }
  md << "| **pooled** | all | | " << all.k1.positive.size() << " / " << all.k1.negative.size()
     << " | " << fmt(all.k1.auc(), 2) << " | " << fmt(all.k2.auc(), 2) << " |\n";

  // Position stride of exact mode: the same K-fold 1 maps, labelling only every s-th position.
  std::array<WindowScores, kPositionStrides.size()> strided;
  std::vector<std::array<double, kPositionStrides.size()>> per_scene;
  for (std::size_t i = 0; i < recs.size(); ++i) per_scene.push_back(res.scores[i].kfold1_stride_auc);
  md << "\nThe position stride of exact mode (K-fold 1): labelling the patch positions on an s x s "
        "grid only is about 1/s^2 of the labelling's work; the time per frame of each is measured in "
        "`paper-experiments-timing.md` (where the every-position grid is avx512's dense one, stride 1 "
        "measures faster than stride 2: the strided positions go through the texton stage patch by "
        "patch).\n\n| position stride | AUC, mean over scenes | lowest scene |\n|---|---|---|\n";
  for (std::size_t k = 0; k < kPositionStrides.size(); ++k) {
    std::vector<double> v;
    for (const auto& a : per_scene) v.push_back(a[k]);
    double lo = NAN;
    for (double x : v)
      if (std::isfinite(x) && !(lo <= x)) lo = x;
    md << "| " << kPositionStrides[k] << " | " << fmt(mean_of_finite(v), 3) << " | " << fmt(lo, 3)
       << " |\n";
  }

  md << "\n## 9. Landing scored against the renderer's truth\n\n"
     << "Both strategies of the paper, each decision checked against the renderer's mask, counted "
        "where a free place existed.\n"
     << "- **Flying, eps* waypoint** (paper Section VII-A): the flight cut into stretches of "
     << fmt(kFlyingStretchSeconds, 0)
     << " s; in each, the longest run of frames with eps* below the threshold while moving, "
        "and the place below its middle frame. Free: no obstacle pixel in the landing footprint ("
     << fmt(options.record.landing_footprint_m, 1)
     << " m square) below the camera. Also once over the whole flight, as the paper flew it.\n"
     << "- **Hovering, 3x3 grid from appearance** (paper Section VII-B): on the same frames as "
        "section 8, eps-hat of each cell as the preset judges ("
     << (options.appearance.judge_every_position
             ? "every patch position in the cell, `ssl.judge` = every_position"
             : "K random patches in the cell")
     << "; `judge_frame`, as `landsight predict --grid 3x3`); free: none of the cell's pixels "
        "sees an obstacle. Models of K-fold 1 (the scene's other frames trained it) and K-fold 2 "
        "(an unseen flight). The cell chosen: the paper's, the lowest; landsight's "
        "(`ssl.grid_neighbour_weight`, here "
     << fmt(options.record.preset.ssl.grid_neighbour_weight, 2)
     << "), among the cells below the threshold the one of lowest risk = its eps-hat + the "
        "weight x the eps-hat of its roughest neighbour, because an obstacle beside a cell often "
        "reaches into it while the cell's histogram, mostly ground, still reads low. The "
        "columns per scene use the preset's rule; the pooled rows give both.\n\n"
     << "The share is free / chosen; \"chosen\" leaves out the decisions where the strategy found "
        "no place (no safe run) and the frames where no place was free.\n\n"
     << "| scene | env | eps* waypoint, per stretch | eps* waypoint, whole flight | grid, K-fold 1 | grid, K-fold 2 |\n"
     << "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const SceneScores& sc = res.scores[i];
    md << "| " << recs[i].name << " | " << recs[i].environment << " | "
       << rate_text(sc.flying.stretches) << " | " << (sc.flying.flight.chosen == 0 ? "–" : sc.flying.flight.free ? "free" : "obstacle")
       << " | " << rate_text(sc.grid_kfold1) << " | " << rate_text(sc.grid_kfold2) << " |\n";
  }
  for (const auto& [name, p] : env) {
    md << "| **pooled** | " << name << " | " << rate_text(p.fly) << " | " << rate_text(p.fly_flight)
       << " | " << rate_text(p.grid1) << " | " << rate_text(p.grid2) << " |\n";
  }
  md << "| **pooled** | all | " << rate_text(all.fly) << " | " << rate_text(all.fly_flight) << " | "
     << rate_text(all.grid1) << " | " << rate_text(all.grid2) << " |\n";
  for (const auto& [name, p] : env) {
    md << "| **pooled, the paper's lowest cell** | " << name << " | | | " << rate_text(p.grid1_lowest)
       << " | " << rate_text(p.grid2_lowest) << " |\n";
  }
  md << "| **pooled, the paper's lowest cell** | all | | | " << rate_text(all.grid1_lowest) << " | "
     << rate_text(all.grid2_lowest) << " |\n\n"
     << "Paper: 11 landing flights with the eps* waypoint (AR.Drone 2, indoors), \"all landings "
        "were successful and on flat/non-obstacle ground\", 4 of them rather close to obstacles; "
        "with the appearance grid 3 flights (two indoors at about 3.5 m, one outdoors at about "
        "7 m, trained in another environment), all landed on a place without obstacle.\n";
}

// Section 10: the appearance defaults measured (the K-fold 2 folds' patch sweep), and every
// default of the preset with where it was measured.
// The values `landsight eval --defaults` measures for one setting, "a / b / c".
std::string swept_values(const std::string& setting) {
  std::string out;
  for (const DefaultsSetting& d : defaults_settings())
    if (d.setting == setting) out += (out.empty() ? "" : " / ") + d.value;
  return out;
}

void defaults_section(std::ostringstream& md, const EvalResults& res, const EvalOptions& options,
                      const ReportContext& ctx) {
  md << "\n## 10. Defaults chosen by measurement\n\n"
     << "Preset `" << ctx.preset << "`. Patches per frame for the histograms, on unseen flights "
        "(K-fold 2, leave one scene out): the AUC of eps-hat against the ground truth (mean over "
        "the folds) and the hovering landing's free share (section 9), for histograms of K "
        "patches per frame under the fold's model, and for the paper's 25 patches at training "
        "and at test. Cost: the loop labels K patches for the frame and K per cell of its 3x3 "
        "grid (10 K per frame); the time of that is measured in `paper-experiments-timing.md` "
        "and by `landsight_bench` (judge/ cases), beside the flow half (pipeline/ cases).\n\n"
     << "| training patches | test patches | patches labelled per frame |";
  for (const Experiment& e : res.kfold2) md << " AUC " << e.environment << " |";
  for (const Experiment& e : res.kfold2) md << " grid landing free, " << e.environment << " |";
  md << "\n|---|---|---|";
  for (std::size_t k = 0; k < 2 * res.kfold2.size(); ++k) md << "---|";
  md << "\n";
  if (!res.kfold2.empty()) {
    const std::size_t points = res.kfold2.front().patch_sweep.size();
    for (std::size_t p = 0; p < points; ++p) {
      const PatchSweepPoint& first = res.kfold2.front().patch_sweep[p];
      md << "| " << first.train_patches << " | " << first.test_patches << " | "
         << 10 * first.test_patches << " |";
      for (const Experiment& e : res.kfold2)
        md << " " << (p < e.patch_sweep.size() ? fmt(e.patch_sweep[p].auc, 3) : "–") << " |";
      for (const Experiment& e : res.kfold2)
        md << " " << (p < e.patch_sweep.size() ? rate_text(e.patch_sweep[p].grid_landing) : "–") << " |";
      md << "\n";
    }
  }
  const io::Preset& pr = options.record.preset;
  const SslParams ssl = pr.ssl_params();
  md << "\n**Judging every patch position** (`ssl.judge`; this preset: "
     << (ssl.judge_every_position ? "every_position" : "sampled")
     << "): the still image's histogram and each cell's from every patch position (the segment "
        "stage's exact label grid, as section 8's maps), instead of K random patches; the models "
        "learn from K-patch histograms either way, and the entropy and the novelty stay those of "
        "K random patches (the histograms they were calibrated on). The recording keeps whole "
        "frames only for section 8's keyframes, so the two are compared there, under the same "
        "models: the AUC of the still-frame eps-hat against the truth (mean over the folds) and "
        "the hovering landing's free share. Cost: one exact label grid per judged frame, about "
        "the exact map's time in `paper-experiments-timing.md`. On avx512 that cost does not "
        "depend on the image (every distance by byte dot products); on the other CPU backends it "
        "depends on the ground's texture (their bounds prune less on fine, high-contrast ground). "
        "presets/landsight.toml has the figures.\n\n"
     << "| judging | keyframes |";
  for (const auto* group : {&res.kfold1, &res.kfold2})
    for (const Experiment& e : *group)
      md << " AUC " << (group == &res.kfold1 ? "K-fold 1" : "K-fold 2") << ", " << e.environment << " |";
  for (const auto* group : {&res.kfold1, &res.kfold2})
    md << " grid landing free, " << (group == &res.kfold1 ? "K-fold 1" : "K-fold 2") << " |";
  md << "\n|---|---|";
  for (std::size_t k = 0; k < res.kfold1.size() + res.kfold2.size() + 2; ++k) md << "---|";
  md << "\n";
  // The every-position row only where the preset judges so (else both rows are the same).
  const std::vector<bool> rows = ssl.judge_every_position ? std::vector<bool>{false, true} : std::vector<bool>{false};
  for (const bool every : rows) {
    md << "| " << (every ? std::string("every position") : std::to_string(ssl.texton_patches) + " random patches")
       << (every == ssl.judge_every_position ? " (**this preset**)" : "") << " | ";
    int keyframes = 0;
    for (const Experiment& e : res.kfold2) keyframes += e.keyframes;
    md << keyframes << " |";
    for (const auto* group : {&res.kfold1, &res.kfold2})
      for (const Experiment& e : *group) md << " " << fmt(every ? e.keyframe_auc : e.keyframe_auc_sampled, 3) << " |";
    for (const auto* group : {&res.kfold1, &res.kfold2}) {
      LandingScore sum;
      for (const Experiment& e : *group)
        for (const FoldResult& f : e.folds)
          for (const LandingScore& l : every == ssl.judge_every_position ? f.grid_landing : f.grid_landing_sampled)
            sum.add(l);
      md << " " << rate_text(sum) << " |";
    }
    md << "\n";
  }
  md << "\nEvery default of the preset, and where it is measured. `defaults-experiments.md` "
        "(written by `landsight eval --defaults`) has one row per value of each setting, the "
        "others at the preset's: the flow detector's TP / FP, the still-frame and window AUC and "
        "the grid landing on unseen scenes (K-fold 2), the same on the two hard scenes of "
        "`scenes/hard/`, and each value's cost on the fastest CPU backend.\n\n"
     << "| setting | this preset | paper | measured |\n|---|---|---|---|\n"
     << "| corners | " << pr.select.max_corners << " over a " << pr.select.grid_cols << "x"
     << pr.select.grid_rows << " grid | 25 strongest | section 1 (the flow detector); "
        "`defaults-experiments.md`: " << swept_values("corners") << " |\n"
     << "| judging a still image | "
     << (ssl.judge_every_position ? "every patch position (entropy, novelty: K random)" : "K random patches")
     << " | K random patches | the table above (keyframes) |\n"
     << "| patches per frame (training and prediction) | " << ssl.texton_patches
     << " | 25 | the table above; `defaults-experiments.md`: "
     << swept_values("appearance patches per frame") << ", at training and test alike |\n"
     << "| textons | " << ssl.dictionary.textons << " | 30 | `defaults-experiments.md`: " << swept_values("textons") << " |\n"
     << "| regression linear in | "
     << (ssl.regression.features == RegressionFeatures::sqrt ? "sqrt(q)" : "q")
     << " | q (eq. 7) | `defaults-experiments.md`: " << swept_values("regression features") << " |\n"
     << "| regression learns | "
     << (ssl.regression.target == RegressionTarget::log ? "log(eps* + c), c = 0.1 x mean eps*" : "eps*")
     << " | eps* (eq. 7) | `defaults-experiments.md`: " << swept_values("regression target") << " |\n"
     << "| patch size | " << ssl.dictionary.patch_size << " px | 6 px | `defaults-experiments.md`: " << swept_values("patch size") << " |\n"
     << "| segmentation window / stride | " << pr.segment.window << " / " << pr.segment.stride
     << " px | 50 / 4 px | section 8 scores the map; `defaults-experiments.md`: windows "
     << swept_values("segmentation window") << ", strides " << swept_values("segmentation stride") << " |\n"
     << "| segmentation mode | " << segment_mode_name(pr.segment.mode)
     << " | sampled (50 patches per window) | section 8 (exact; position strides 1-3) |\n"
     << "| hovering landing cell | "
     << (ssl.grid_neighbour_weight > 0
             ? "lowest eps-hat + " + fmt(ssl.grid_neighbour_weight, 2) + " x the roughest neighbour's"
             : std::string("lowest eps-hat"))
     << " | lowest eps-hat | section 9: both rules, pooled |\n"
     << "| Naive Bayes densities | " << to_string(ssl.naive_bayes.density)
     << (ssl.naive_bayes.density == NaiveBayesDensity::histogram
             ? " (" + std::to_string(ssl.naive_bayes.histogram_bins) + " equal bins per feature)"
             : std::string())
     << " | histogram (PRTools naivebc, 10 bins) | section 4; presets/landsight.toml has the "
        "Gaussian's and other bin counts' errors |\n";
}

std::string markdown(const EvalResults& res, const EvalOptions& options, const ReportContext& ctx,
                     const std::vector<std::string>& plots) {
  const auto& recs = res.records;
  std::ostringstream md;
  md << "# The paper's experiments, side by side\n\n"
     << "Generated by `" << ctx.command << "` (preset `" << ctx.preset << "`, seed " << ctx.seed
     << "): " << recs.size() << " rendered scenes";
  long frames = 0;
  int photo = 0, procedural = 0;
  std::map<std::string, std::string> textures;
  for (const SceneRecord& r : recs) {
    frames += static_cast<long>(r.frames.size());
    for (const auto& [name, source] : r.texture_sources) textures[name] = source;
  }
  for (const auto& [name, source] : textures) (source.rfind("photo:", 0) == 0 ? photo : procedural)++;
  md << ", " << frames << " frames at " << recs.front().scene.image.width << "x"
     << recs.front().scene.image.height << ", " << photo << " textures from photographs and "
     << procedural << " procedural; the real sequence "
     << (res.real.available ? "ris-downward" : "absent (" + res.real.reason + ")") << ". "
     << "The machine-readable numbers are in `paper-experiments.json`, the plots in "
     << "`paper-experiments/`, the times measured in this run in `paper-experiments-timing.md`.\n\n"
     << "The paper's flights are not public, so the rendered scenes stand in for them "
     << "(`scenes/`, `landsight synth`). Settings: the `" << ctx.preset << "` preset (FAST "
     << "threshold " << options.record.preset.fast.threshold << ", at most "
     << options.record.preset.select.max_corners << " corners"
     << (options.record.preset.select.grid_cols * options.record.preset.select.grid_rows > 1
             ? " shared over a " + std::to_string(options.record.preset.select.grid_cols) + "x" +
                   std::to_string(options.record.preset.select.grid_rows) + " grid"
             : std::string())
     << ", LK window "
     << options.record.preset.lk.window << ", " << options.record.preset.lk.levels
     << " pyramid levels, " << flow_model_name(options.record.preset.fit.model)
     << " fit); eq. 8 with each scene's smallest obstacle height dh, never below the scene's "
     << "floor for the rendered camera (`[detect]` in the scene files: dh, min_threshold); eps* "
     << "counts only while "
     << "moving at >= " << fmt(options.record.preset.ssl.min_speed, 1) << " m/s. Appearance: "
     << options.appearance.dictionary.textons << " textons of "
     << options.appearance.dictionary.patch_size << "x" << options.appearance.dictionary.patch_size
     << " " << pixel_format_name(options.appearance.dictionary.format) << " patches, "
     << ctx.appearance_patches << " random patches per frame for the histogram "
     << "(the preset's `ssl.texton_patches`; the paper flew 25, `--preset paper`; see the notes). Ground truth: a frame shows an obstacle when at "
     << "least " << pct(recs.front().scene.detect.min_fraction, 0)
     << " % of its pixels see one (the renderer's mask).\n\n";

  md << "## Scenes\n\n| scene | environment | frames | obstacle frames | height (m) | ground | "
        "texture sources |\n|---|---|---|---|---|---|---|\n";
  for (const SceneRecord& r : recs) {
    int obst = 0;
    for (const FrameRecord& f : r.frames) obst += f.obstacle;
    int ph = 0;
    for (const auto& [n, s] : r.texture_sources) ph += s.rfind("photo:", 0) == 0;
    md << "| " << r.name << " | " << r.environment << " | " << r.frames.size() << " | " << obst
       << " | " << fmt(r.scene.flight.start_z, 1) << " | " << r.scene.ground_texture << " | " << ph
       << " photo, " << r.texture_sources.size() - static_cast<std::size_t>(ph)
       << " procedural |\n";
  }

  // --- Table II
  md << "\n## 1. Obstacle detection from the flow's roughness eps* (paper Table II)\n\n"
     << "Frames while moving, eps* > threshold against the ground truth. The last column, over "
        "the obstacle frames: the share of the tracked corners that lie on an obstacle, and the "
        "share of the view the obstacles cover. The flow sees an obstacle only through its "
        "corners, and sees the height step only with corners on both sides of it: where the first "
        "is far below the second, the obstacles' texture has weaker corners than the ground's "
        "(scenes/README.md); where nearly all corners are on obstacles, the ground's texture is "
        "the weak one and the fit takes an obstacle's top for the ground plane. Either way eps* "
        "misses obstacle frames.\n\n"
     << "| scene | env | frames | obstacle frames | TP rate | FP rate | AUC of eps* | median "
        "threshold | median eps* clear / obstacle | obstacle corners / view |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  Range tp, fp;
  for (const DetectionRow& d : res.detection) {
    const SceneRecord& r = recs[static_cast<std::size_t>(d.scene)];
    tp.add(d.confusion.tp_rate());
    fp.add(d.confusion.fp_rate());
    md << "| " << r.name << " | " << r.environment << " | " << d.frames << " | " << d.positives
       << " | " << fmt(d.confusion.tp_rate(), 2) << " | " << fmt(d.confusion.fp_rate(), 2) << " | "
       << fmt(d.auc_eps, 2) << " | " << fmt(d.median_threshold, 3) << " | "
       << fmt(d.median_eps_clear, 3) << " / " << fmt(d.median_eps_obstacle, 3) << " | "
       << pct(d.obstacle_corner_share, 0) << " % / " << pct(d.obstacle_view_share, 0) << " % |\n";
  }
  md << "\nOurs: TP rate " << tp.text(2) << ", FP rate " << fp.text(2)
     << ". Paper (4 flights): TP rate";
  for (double v : kPaperDetectTp) md << " " << fmt(v, 2);
  md << ", FP rate";
  for (double v : kPaperDetectFp) md << " " << fmt(v, 2);
  md << ".\n";

  // eps* against the obstacle's share of the view: what the flow measures is the edge of an
  // obstacle (a height step inside the view), so eps* falls again once an obstacle's top fills
  // most of the view. That shape is what a linear map from histograms cannot follow.
  md << "\neps* against the obstacle's share of the view (moving frames, every scene of an "
        "environment):\n\n| environment | obstacle share | frames | median eps* | eps* > "
        "threshold |\n|---|---|---|---|---|\n";
  {
    const double edges[] = {0.0, 1e-9, 0.05, 0.15, 0.30, 0.50, 0.70, 1.0 + 1e-9};
    std::map<std::string, bool> envs;
    for (const SceneRecord& r : recs) envs[r.environment] = true;
    for (const auto& [env, unused] : envs) {
      (void)unused;
      for (std::size_t b = 0; b + 1 < std::size(edges); ++b) {
        std::vector<double> eps;
        int above = 0;
        for (const SceneRecord& r : recs) {
          if (r.environment != env) continue;
          for (const FrameRecord& f : r.frames) {
            if (!(f.moving && f.flow_valid)) continue;
            if (f.obstacle_fraction < edges[b] || f.obstacle_fraction >= edges[b + 1]) continue;
            eps.push_back(f.eps_star);
            above += f.eps_star > f.threshold;
          }
        }
        if (eps.empty()) continue;
        const std::string range = b == 0 ? "none" : pct(edges[b], 0) + "–" +
                                                        pct(std::min(edges[b + 1], 1.0), 0) + " %";
        md << "| " << env << " | " << range << " | " << eps.size() << " | "
           << fmt(median(eps), 3) << " | " << pct(static_cast<double>(above) / eps.size(), 0)
           << " % |\n";
      }
    }
  }

  // --- Table III
  md << "\n## 2. Appearance: trained on the first " << pct(ctx.train_fraction, 0)
     << " % of a scene, tested on the rest (paper Table III)\n\n"
     << "NRMSE of eps-hat against eps* on the moving test frames; against the ground truth on "
        "every test frame, the AUC of eps-hat and the TP/FP rates of two obstacle rules: "
        "the preset's (ssl.calibrate_threshold: eps-hat > the model's appearance threshold, at "
        "which the training samples' eps-hat flags as many of them as eps* > threshold does), and "
        "the paper's, eps-hat > the eps* threshold (the median of the training frames').\n\n"
     << "| scene | training samples | test frames | obstacle test frames | NRMSE % | TP rate | "
        "FP rate | TP / FP, eps-hat > eps* threshold | AUC |\n|---|---|---|---|---|---|---|---|---|\n";
  Range nr, atp, afp, ptp, pfp;
  for (const FoldResult& f : res.per_scene) {
    nr.add(f.result.nrmse);
    atp.add(f.result.confusion.tp_rate());
    afp.add(f.result.confusion.fp_rate());
    ptp.add(f.result.confusion_eps_threshold.tp_rate());
    pfp.add(f.result.confusion_eps_threshold.fp_rate());
    md << "| " << f.name << " | " << f.samples << " | " << f.result.frames << " | "
       << f.result.positives << " | " << pct(f.result.nrmse) << " | "
       << fmt(f.result.confusion.tp_rate(), 2) << " | " << fmt(f.result.confusion.fp_rate(), 2)
       << " | " << fmt(f.result.confusion_eps_threshold.tp_rate(), 2) << " / "
       << fmt(f.result.confusion_eps_threshold.fp_rate(), 2) << " | " << fmt(f.result.auc, 2)
       << " |\n";
  }
  md << "\nOurs: NRMSE " << nr.text(1, 100) << " %, TP rate " << atp.text(2) << ", FP rate "
     << afp.text(2) << " (with the eps* threshold: TP " << ptp.text(2) << ", FP " << pfp.text(2)
     << "). Paper (its rule): NRMSE";
  for (double v : kPaperNrmse) md << " " << fmt(v, 1);
  md << " %, TP rate";
  for (double v : kPaperAppTp) md << " " << fmt(v, 2);
  md << ", FP rate";
  for (double v : kPaperAppFp) md << " " << fmt(v, 2);
  md << ".\n";

  // --- Table IV
  md << "\n## 3. K-fold cross-validation (paper Table IV)\n\n"
     << "K-fold 1, as the paper: each scene's frames dealt at random into " << ctx.kfold
     << " folds; fold i tests its share of every scene of the environment and trains on the rest. "
        "K-fold 2: leave one scene out. Per fold: AUC of eps-hat against the ground truth (the "
        "renderer's obstacle mask, every test frame), AUC against eps* > threshold (the moving "
        "test frames; the paper's K-fold tests use eps* as their ground truth), NRMSE (%) against "
        "eps*, mean Naive Bayes entropy (bits) of the test frames. The paper does not say which "
        "AUC its table holds beyond that; both are here. A stricter K-fold 1 follows, in blocks of "
        "time.\n\n";
  const auto kfold_table = [&](const std::vector<Experiment>& exps, const std::string& kind) {
    for (const Experiment& e : exps) {
      md << "**" << e.name << "**\n\n| | ";
      for (const FoldResult& f : e.folds) md << f.name << " | ";
      md << "mean |\n|---|";
      for (std::size_t i = 0; i <= e.folds.size(); ++i) md << "---|";
      md << "\n| AUC (truth) | ";
      for (const FoldResult& f : e.folds) md << fmt(f.result.auc, 2) << " | ";
      md << fmt(e.mean_auc, 2) << " |\n| AUC (eps*) | ";
      for (const FoldResult& f : e.folds) md << fmt(f.result.auc_vs_eps, 2) << " | ";
      md << fmt(e.mean_auc_vs_eps, 2) << " |\n| NRMSE % | ";
      for (const FoldResult& f : e.folds) md << pct(f.result.nrmse) << " | ";
      md << pct(e.mean_nrmse) << " |\n| entropy | ";
      for (const FoldResult& f : e.folds) md << fmt(f.result.mean_entropy, 2) << " | ";
      md << fmt(e.mean_entropy, 2) << " |\n";
      for (const char* metric : {"auc", "nrmse"}) {
        if (kind == "kfold1-blocks") break;  // the paper has no such test
        const auto it = kPaperKfold.find(kind + "/" + e.environment + "/" + metric);
        if (it == kPaperKfold.end()) continue;
        md << "| paper " << (std::string(metric) == "auc" ? "AUC" : "NRMSE %") << " | ";
        double sum = 0;
        for (std::size_t i = 0; i < e.folds.size(); ++i) {
          md << (i < it->second.size() ? fmt(it->second[i], std::string(metric) == "auc" ? 2 : 1)
                                       : "") << " | ";
        }
        for (double v : it->second) sum += v;
        md << fmt(sum / static_cast<double>(it->second.size()), std::string(metric) == "auc" ? 2 : 1)
           << " |\n";
      }
      md << "\nPooled over the folds: AUC (truth) " << fmt(e.pooled_auc, 2) << ". ROC: "
         << "![ROC " << e.name << "](paper-experiments/roc_" << e.environment << "_" << kind
         << ".png)\n\n";
    }
  };
  kfold_table(res.kfold1, "kfold1");
  kfold_table(res.kfold2, "kfold2");
  md << "**K-fold 1 in blocks of time** (stricter than the paper's: each scene cut into "
     << ctx.kfold << " contiguous blocks, fold i tests block i of every scene, so the frames "
        "next to a test frame, nearly the same view, are not in its training set):\n\n";
  kfold_table(res.kfold1_blocks, "kfold1-blocks");
  if (res.kfold2.size() < res.kfold1.size()) {
    md << "K-fold 2 needs at least two scenes of an environment; environments with one are "
          "left out.\n\n";
  }

  // --- Two environments
  md << "## 4. Two environments: the Naive Bayes classifier outside its training environment\n\n"
     << "Trained on the first " << pct(ctx.train_fraction, 0)
     << " % of every scene of one environment (classes from eps*, self-supervised); error "
        "(FP + FN) / n against the ground truth; beside it, on the same frames, the error of the "
        "regression's own rule (eps-hat > the model's appearance threshold), and the classifier's "
        "error against its own kind of label (eps* > threshold, the moving test frames). "
        "Densities: "
     << to_string(options.record.preset.ssl.naive_bayes.density)
     << (options.record.preset.ssl.naive_bayes.density == NaiveBayesDensity::histogram
             ? " (" + std::to_string(options.record.preset.ssl.naive_bayes.histogram_bins) + " bins per feature)"
             : std::string())
     << " (`ssl.naive_bayes_density`).\n\n"
     << "| trained on | tested on | frames | Naive Bayes error % | eps-hat > threshold error % | "
        "Naive Bayes error against eps* labels % | mean entropy (bits) | AUC of "
        "eps-hat | error of the training labels % |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const TransferRow& t : res.transfer) {
    md << "| " << t.train_environment << " | " << t.test_environment
       << (t.same ? " (held-out part)" : "") << " | " << t.result.frames << " | "
       << pct(t.result.naive_bayes_error, 2) << " | " << pct(t.result.confusion.error(), 2) << " | "
       << pct(t.result.naive_bayes_label_error, 2) << " | " << fmt(t.result.mean_entropy, 3) << " | "
       << fmt(t.result.auc, 2) << " | " << pct(t.training_label_error, 1) << " |\n";
  }
  md << "\nPaper: 4.67 % on the training environment, 11.37 % on the other.\n\n";
  md << novelty_markdown(res.novelty, options.record.preset.ssl.max_novelty);

  // --- Flow accuracy
  md << "\n## 5. Flow accuracy against the renderer's ground truth\n\n"
     << "Endpoint error of every tracked corner (both de-rotated with the logged rates; occluded "
        "points left out).\n\n| scene | corners | median (px) | 95th percentile (px) | mean "
        "(px) |\n|---|---|---|---|---|\n";
  for (const FlowAccuracyRow& a : res.flow_accuracy) {
    md << "| " << recs[static_cast<std::size_t>(a.scene)].name << " | " << a.corners << " | "
       << fmt(a.median, 3) << " | " << fmt(a.p95, 3) << " | " << fmt(a.mean, 3) << " |\n";
  }

  // --- Real data
  md << "\n## 6. Real data: ris-downward (flat floor, motion capture)\n\n";
  if (res.real.available) {
    const RealSequenceResult& r = res.real;
    md << "| pairs | valid | div vs smoothed -vz/z: correlation | gain | eps* median / p95 (px) | "
          "FP rate (floor " << fmt(r.min_threshold, 2) << " px) | FP rate, eq. 8 alone |\n"
       << "|---|---|---|---|---|---|---|\n| " << r.pairs << " | " << r.valid << " | "
       << fmt(r.div_correlation, 3) << " | " << fmt(r.div_gain, 2) << " | "
       << fmt(r.eps_median, 3) << " / " << fmt(r.eps_p95, 3) << " | " << pct(r.fp_rate) << " % | "
       << pct(r.fp_rate_eq8_only) << " % |\n\n"
       << "The floor is flat, so every detection is a false positive. ![divergence]"
          "(paper-experiments/real_divergence.png)\n";
  } else {
    md << res.real.reason << ".\n";
  }

  // --- Timing: measured, so in its own file (timing_markdown); this report depends only on the
  // settings and the build, whatever the number of jobs or parts it ran in.
  md << "\n## 7. Processing time per stage\n\n"
     << "Times differ from run to run, so they are not in this report, which is the same for the "
        "same settings however the run was spread (`--jobs`, `--shard`): see "
        "`paper-experiments-timing.md` (the flow half per stage beside the paper's 14.04 / 4.01 / "
        "2.01 ms per frame on the drone) and `results/<board>/` for the benchmarks.\n";

  scored_sections(md, res, options);
  defaults_section(md, res, options, ctx);

  // --- Where and why we differ
  double tp_pool = 0, fp_pool = 0;
  {
    Confusion c;
    for (const DetectionRow& d : res.detection) {
      c.tp += d.confusion.tp;
      c.fp += d.confusion.fp;
      c.tn += d.confusion.tn;
      c.fn += d.confusion.fn;
    }
    tp_pool = c.tp_rate();
    fp_pool = c.fp_rate();
  }
  std::vector<double> k2_auc, k2_entropy;
  for (const Experiment& e : res.kfold2) {
    for (const FoldResult& f : e.folds) {
      if (std::isfinite(f.result.auc) && std::isfinite(f.result.mean_entropy)) {
        k2_auc.push_back(f.result.auc);
        k2_entropy.push_back(f.result.mean_entropy);
      }
    }
  }
  double entropy_auc_r = NAN;
  if (k2_auc.size() >= 3) {
    try {
      entropy_auc_r = pearson(k2_auc, k2_entropy);
    } catch (const Error&) {
      entropy_auc_r = NAN;
    }
  }
  md << "\n## Where our numbers differ from the paper's, and why\n\n"
     << "- **The flights are rendered, not flown.** No real camera effects beyond the noise and "
        "supersampling the scene asks for (no motion blur, exposure changes, rolling shutter or "
        "lens distortion), obstacles are boxes and cylinders, and the ground truth is exact. The "
        "paper's four flights and 18 test sequences are not public, so the per-column comparison "
        "is between different scenes; only the ranges and the trends compare.\n"
     << "- **Detection from eps*** (pooled over the scenes: TP " << fmt(tp_pool, 2) << ", FP "
     << fmt(fp_pool, 2) << "; paper TP 0.91-0.99, FP 0.00-0.24). Our label is the renderer's "
        "mask (an obstacle on at least " << pct(recs.front().scene.detect.min_fraction, 0)
     << " % of the pixels), so frames where an obstacle only enters the edge of the view count "
        "as positives; a hand labeller would likely skip some. The flow sees a height step only "
        "with corners on both sides of it. Kept as the paper states it, \"the 25 strongest FAST "
        "corners\" (`--preset paper`), the selection gives "
        "every place to whichever surface has the stronger corners: an obstacle whose texture "
        "has weaker corners than the ground's gets none, and where the obstacles' tops have the "
        "stronger ones the fit takes a top for the ground plane. The `landsight` preset "
        "therefore shares the places out over a grid of cells (presets/landsight.toml has the "
        "measured difference; the flown code spread its corners too, keeping every k-th in raster "
        "order), and the scenes still pair textures by corner strength (scenes/README.md). The "
        "last column of Table II shows what is left of the effect. False positives come from tracking outliers "
        "on flat ground (eps* sums every point's residual, the paper's definition, so one bad "
        "track shows), and the floor of the threshold is the 90th percentile of flat-ground eps*, "
        "so about 10 % of flat frames exceed it by construction.\n"
     << "- **Appearance** (Tables III and IV). Histograms count " << ctx.appearance_patches
     << " random patches per frame (`ssl.texton_patches`); the paper flew 25. On such scenes 25 "
        "patches barely separate obstacle frames from flat ones (METHOD.md: AUC about 0.55; "
        "section 10 measures it), so the K-fold AUCs with the flown setting are far lower; "
        "`--preset paper` reproduces it. "
     << (options.appearance.judge_every_position
             ? std::string("These tables judge every test frame from its recorded random patches; the preset "
                           "judges a still image from every patch position (`ssl.judge`), which section 10 "
                           "scores on the keyframes, the frames the recording keeps whole. ")
             : std::string())
     << "Our K-fold 1 mean AUC (random folds, as the paper; against the ground truth) is";
  for (const Experiment& e : res.kfold1) {
    const auto it = kPaperKfold.find("kfold1/" + e.environment + "/auc");
    double paper = NAN;
    if (it != kPaperKfold.end()) {
      paper = 0;
      for (double v : it->second) paper += v;
      paper /= static_cast<double>(it->second.size());
    }
    md << " " << fmt(e.mean_auc, 3) << " " << e.environment << " (paper " << fmt(paper, 2) << ")";
  }
  md << "; in blocks of time, where a test frame's neighbours are not in training,";
  for (const Experiment& e : res.kfold1_blocks) md << " " << fmt(e.mean_auc, 2) << " " << e.environment;
  md << ". The regression is linear in the histogram (eq. 7) and learns "
     << (options.record.preset.ssl.regression.target == RegressionTarget::log
             ? "log(eps* + c) (`ssl.target`: eps* is heavy-tailed, and a fit of eps* itself spends "
               "its weights on the few largest values; against eps*, `defaults-experiments.md` has "
               "the row; exp() of the prediction magnifies the error of the largest ones, so the "
               "NRMSE against eps* is higher than a fit of eps* gives)"
             : "eps*")
     << ", and eps* is not "
        "monotonic in what the histogram sees: it measures an obstacle's edge, a height step in "
        "the view, and falls again once an obstacle's top fills most of the view (the table "
        "after Table II: indoors, where the camera flies 1-4 m above tables and shelves, the "
        "frames with the largest obstacle share have a far lower median eps* than those with a "
        "medium share). A linear map from texton shares cannot follow that rise and fall. "
        "Most of the gap between the environments came from the corners, not the map: with "
        "the paper's plain \"25 strongest\" selection, indoor eps* missed a fifth of the "
        "obstacle frames, and the model learned those misses as flat ground. eps* is also a noisy target (the self-supervised labels err by the amounts in "
        "section 4; eps* spikes on tracking outliers), and histograms of raw 6x6 colour patches "
        "also respond to the ground's own texture changes. "
        "NRMSE normalises by the range of eps* in the test part, so a test part with little "
        "variation (the hover, or no obstacle) gives a large NRMSE for a small error.\n"
     << "- **Entropy.** The Naive Bayes classifier is over-confident on texton histograms (its "
        "correlated bins are treated as independent, each adding its evidence): its entropy "
        "stays low on frames it classifies wrongly, also in the other environment. Across the "
        "K-fold 2 folds the correlation of mean entropy with AUC is " << fmt(entropy_auc_r, 2)
     << " (the paper reports higher entropy where the AUC is poor, i.e. a negative "
        "correlation). The classifier is the paper's, PRTools' naivebc (each feature's training "
        "range in equal bins, add-one counts: `ssl.naive_bayes_density`, `ssl.naive_bayes_bins`); "
        "Gaussian densities are the other choice, where a variance floor "
        "(`ssl.variance_floor_fraction`) trades confidence for calibration.\n"
     << "- **Two environments.** The classifier learns the self-supervised labels (eps* above "
        "the threshold), not the truth; their own error on the training frames is";
  for (const TransferRow& t : res.transfer) {
    if (t.same) md << " " << pct(t.training_label_error, 1) << " % (" << t.train_environment << ")";
  }
  md << ", which bounds how well it can match the ground truth. The paper's numbers are against "
        "its own labels. The columns of section 4 separate the reasons for the rest: the "
        "regression's own rule on the same frames (the appearance carries the information where "
        "it errs less than the classifier), and the classifier against its own kind of label "
        "(where that error is high too, the per-feature densities, pooled over the environment's "
        "grounds and each feature taken alone, do not capture the labels: a model of the "
        "features' joint distribution would be needed, which Naive Bayes is not).\n"
     << "- **Timing.** Ours ran on a desktop x86 core with the scalar reference, the paper's on "
        "the drone's ARM Cortex-A8; `results/<board>/` has the benchmarks of every backend.\n";

  md << "\n## Plots\n\n";
  for (const std::string& p : plots) md << "![" << p << "](paper-experiments/" << p << ")\n";
  return md.str();
}

// The measured times of this run: paper-experiments-timing.md and .json.
void write_timing(const std::filesystem::path& outdir, const EvalResults& res,
                  const EvalOptions& options, const ReportContext& ctx) {
  long frames = 0;
  for (const SceneRecord& r : res.records) frames += static_cast<long>(r.frames.size());
  const StageTimes& t = res.times;
  const std::string spread =
      (ctx.parts > 1 ? "recorded in " + std::to_string(ctx.parts) + " parts (`--shard`), merged with "
                     : std::string()) +
      std::to_string(options.jobs) + (options.jobs == 1 ? " job" : " jobs");
  std::ostringstream md;
  md << "# Processing time of `" << ctx.command << "`\n\n"
     << "Measured during this evaluation (scalar backends, " << spread
     << ", so not a benchmark: see `results/<board>/` for those). The numbers change from run "
        "to run; everything else is in `paper-experiments.md`.\n\n"
     << "| | corner detection | tracking | flow fitting | total |\n|---|---|---|---|---|\n"
     << "| ours (ms/frame) | " << fmt(per_frame_ms(t.corner_detection, t.flow_frames), 2) << " | "
     << fmt(per_frame_ms(t.tracking, t.flow_frames), 2) << " | "
     << fmt(per_frame_ms(t.flow_fitting, t.flow_frames), 3) << " | "
     << fmt(per_frame_ms(t.corner_detection + t.tracking + t.flow_fitting, t.flow_frames), 2)
     << " |\n| paper, on the drone (ms/frame) | 14.04 | 4.01 | 2.01 | 20.06 |\n\n"
     << "Rendering took " << fmt(per_frame_ms(res.render_seconds, frames), 1)
     << " ms per frame. Everything ran in " << fmt(res.total_seconds, 0) << " s"
     << (ctx.parts > 1 ? " (the parts' times and the merge's, summed)" : "") << ".\n";
  md << "\nThe exact segmentation map per position stride (section 8 of the report), ms per "
        "frame of one keyframe, fastest CPU backend: stride 1 the segment stage (every position, "
        "exact labels: pruned by bounds, or avx512's dense byte products), strides 2 and 3 the texton stage on the grid positions plus the "
        "box sums.\n\n| position stride |";
  for (int st : kPositionStrides) md << " " << st << " |";
  md << "\n|---|";
  for (std::size_t k = 0; k < kPositionStrides.size(); ++k) md << "---|";
  md << "\n| ms per frame |";
  for (double v : res.position_stride_ms) md << " " << fmt(v, 2) << " |";
  md << "\n";
  md << "\nLabelling 10 K random patches (a frame and its 3x3 cells, K per group) in one texton "
        "run, fastest CPU backend, ms per frame (section 10 of the report):\n\n| K |";
  for (int k : kPatchSweep) md << " " << k << " |";
  md << "\n|---|";
  for (std::size_t k = 0; k < kPatchSweep.size(); ++k) md << "---|";
  md << "\n| ms per frame |";
  for (double v : res.patch_sweep_ms) md << " " << fmt(v, 3) << " |";
  md << "\n";
  json j;
  j["command"] = ctx.command;
  j["jobs"] = options.jobs;
  j["parts"] = ctx.parts;
  j["total_seconds"] = res.total_seconds;
  j["render_ms_per_frame"] = number(per_frame_ms(res.render_seconds, frames));
  j["times_ms_per_frame"] = {
      {"corner_detection", number(per_frame_ms(t.corner_detection, t.flow_frames))},
      {"tracking", number(per_frame_ms(t.tracking, t.flow_frames))},
      {"flow_fitting", number(per_frame_ms(t.flow_fitting, t.flow_frames))}};
  json stride_ms = json::array();
  for (double v : res.position_stride_ms) stride_ms.push_back(number(v));
  j["segment_position_stride_ms"] = stride_ms;
  json sweep_ms = json::array();
  for (double v : res.patch_sweep_ms) sweep_ms.push_back(number(v));
  j["texton_10k_patches_ms"] = {{"k", kPatchSweep}, {"ms", sweep_ms}};
  io::write_file_atomic(outdir / "paper-experiments-timing.json", j.dump(1) + "\n");
  io::write_file_atomic(outdir / "paper-experiments-timing.md", md.str());
}

}  // namespace

void write_report(const std::filesystem::path& outdir, const EvalResults& res,
                  const EvalOptions& options, const ReportContext& ctx) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(outdir / "paper-experiments", ec);
  if (ec || !fs::is_directory(outdir / "paper-experiments")) {
    throw Error("cannot create folder '" + (outdir / "paper-experiments").string() + "'" +
                (ec ? ": " + ec.message() : std::string()));
  }
  std::vector<std::string> plots;
  for (std::size_t i = 0; i < res.records.size(); ++i) {
    const SceneRecord& rec = res.records[i];
    const std::string trace = "trace_" + rec.environment + "_" + rec.name + ".png";
    write_png(outdir / "paper-experiments" / trace,
              trace_plot(rec, res.per_scene[i], ctx.train_fraction));
    plots.push_back(trace);
    // One segmentation map per scene: the keyframe with the most obstacle pixels.
    const KeyFrame* best = nullptr;
    for (const KeyFrame& k : rec.keyframes) {
      if (!best || rec.frames[static_cast<std::size_t>(k.index)].obstacle_fraction >
                       rec.frames[static_cast<std::size_t>(best->index)].obstacle_fraction) {
        best = &k;
      }
    }
    if (best) {
      const std::string seg = "segment_" + rec.environment + "_" + rec.name + ".png";
      write_png(outdir / "paper-experiments" / seg,
                segmentation_plot(*best, res.per_scene_models[i],
                                  options.record.preset.segment,
                                  res.per_scene_models[i].appearance_threshold));
      plots.push_back(seg);
    }
  }
  for (const auto* exps : {&res.kfold1, &res.kfold2, &res.kfold1_blocks}) {
    for (const Experiment& e : *exps) {
      const std::string kind = e.name.substr(0, e.name.find('/'));
      write_png(outdir / "paper-experiments" / ("roc_" + e.environment + "_" + kind + ".png"),
                roc_plot(e));
    }
  }
  if (res.real.available && !res.real.div.empty()) {
    Chart c;
    c.title = "ris-downward: flow divergence against motion capture";
    c.x_label = "frame pair";
    c.y_label = "1/s";
    Series a{{}, res.real.expected_div, cv::Scalar(40, 39, 214), 2, false, "-vz/z (mocap, smoothed)"};
    Series b{{}, res.real.div, cv::Scalar(180, 119, 31), 1, false, "div (flow fit)"};
    for (std::size_t i = 0; i < res.real.div.size(); ++i) {
      a.x.push_back(static_cast<double>(i));
      b.x.push_back(static_cast<double>(i));
    }
    double lo = 0, hi = 0;
    for (double v : a.y) { lo = std::min(lo, v); hi = std::max(hi, v); }
    c.y_min = lo * 1.6;
    c.y_max = hi * 1.6;
    c.series = {b, a};
    write_png(outdir / "paper-experiments" / "real_divergence.png", draw_chart(c, 900, 380));
  }

  json j;
  j["command"] = ctx.command;
  j["preset"] = ctx.preset;
  j["seed"] = ctx.seed;
  j["appearance_patches"] = ctx.appearance_patches;
  j["kfold"] = ctx.kfold;
  j["train_fraction"] = ctx.train_fraction;
  json scenes = json::array();
  for (std::size_t i = 0; i < res.records.size(); ++i) {
    const SceneRecord& r = res.records[i];
    const DetectionRow& d = res.detection[i];
    const FlowAccuracyRow& a = res.flow_accuracy[i];
    json frames = json::array();
    for (const FrameRecord& f : r.frames) {
      frames.push_back({f.index, f.moving, f.flow_valid, number(f.eps_star), number(f.threshold),
                        number(f.obstacle_fraction), f.obstacle});
    }
    json scored = json::object();
    if (i < res.scores.size()) {
      const SceneScores& sc = res.scores[i];
      auto landing_json = [](const LandingScore& l) {
        return json{{"decisions", l.decisions}, {"chosen", l.chosen}, {"free", l.free},
                    {"no_free_place", l.no_free_place}, {"rate", number(l.rate())}};
      };
      json strides = json::array();
      for (double v : sc.kfold1_stride_auc) strides.push_back(number(v));
      scored = {{"segmentation",
                 {{"keyframes", sc.keyframes},
                  {"kfold1", {{"auc", number(sc.kfold1_auc)}, {"obstacle_windows", sc.kfold1.positive.size()},
                              {"clear_windows", sc.kfold1.negative.size()}}},
                  {"kfold2", {{"auc", number(sc.kfold2_auc)}, {"obstacle_windows", sc.kfold2.positive.size()},
                              {"clear_windows", sc.kfold2.negative.size()}}},
                  {"position_strides", kPositionStrides},
                  {"kfold1_auc_per_position_stride", strides}}},
                {"landing",
                 {{"eps_waypoint_stretches", landing_json(sc.flying.stretches)},
                  {"eps_waypoint_flight", landing_json(sc.flying.flight)},
                  {"grid_kfold1", landing_json(sc.grid_kfold1)},
                  {"grid_kfold2", landing_json(sc.grid_kfold2)},
                  {"grid_kfold1_lowest_cell", landing_json(sc.grid_kfold1_lowest)},
                  {"grid_kfold2_lowest_cell", landing_json(sc.grid_kfold2_lowest)}}}};
    }
    scenes.push_back(
        {{"name", r.name},
         {"scored", scored},
         {"environment", r.environment},
         {"file", r.file},
         {"textures", r.texture_sources},
         {"detection",
          {{"frames", d.frames}, {"positives", d.positives}, {"confusion", confusion_json(d.confusion)},
           {"auc_eps", number(d.auc_eps)}, {"median_threshold", number(d.median_threshold)},
           {"median_eps_clear", number(d.median_eps_clear)},
           {"median_eps_obstacle", number(d.median_eps_obstacle)},
           {"obstacle_corner_share", number(d.obstacle_corner_share)},
           {"obstacle_view_share", number(d.obstacle_view_share)}}},
         {"appearance_80_20", fold_json(res.per_scene[i])},
         {"flow_endpoint_error",
          {{"corners", a.corners}, {"median", number(a.median)}, {"p95", number(a.p95)},
           {"mean", number(a.mean)}}},
         {"frame_columns", {"frame", "moving", "flow_valid", "eps_star", "threshold",
                            "obstacle_fraction", "obstacle"}},
         {"frames", frames}});
  }
  j["scenes"] = scenes;
  json k1 = json::array(), k1b = json::array(), k2 = json::array(), tr = json::array();
  for (const Experiment& e : res.kfold1) k1.push_back(experiment_json(e));
  for (const Experiment& e : res.kfold1_blocks) k1b.push_back(experiment_json(e));
  for (const Experiment& e : res.kfold2) k2.push_back(experiment_json(e));
  for (const TransferRow& t : res.transfer) {
    tr.push_back({{"train", t.train_environment}, {"test", t.test_environment},
                  {"held_out_part", t.same}, {"result", appearance_json(t.result)},
                  {"training_label_error", number(t.training_label_error)}});
  }
  j["kfold1"] = k1;
  j["kfold1_blocks"] = k1b;
  j["kfold_seed"] = options.kfold_seed;
  j["kfold2"] = k2;
  j["two_environments"] = tr;
  j["novelty"] = novelty_json(res.novelty, options.record.preset.ssl.max_novelty);
  const RealSequenceResult& r = res.real;
  j["real"] = {{"available", r.available}, {"reason", r.reason}, {"pairs", r.pairs},
               {"valid", r.valid}, {"compared", r.compared},
               {"div_correlation", number(r.div_correlation)}, {"div_gain", number(r.div_gain)},
               {"eps_median", number(r.eps_median)}, {"eps_p95", number(r.eps_p95)},
               {"fp_rate", number(r.fp_rate)}, {"fp_rate_eq8_only", number(r.fp_rate_eq8_only)},
               {"min_threshold", r.min_threshold}};
  io::write_file_atomic(outdir / "paper-experiments.json", j.dump(1) + "\n");
  io::write_file_atomic(outdir / "paper-experiments.md", markdown(res, options, ctx, plots));
  write_timing(outdir, res, options, ctx);
}

}  // namespace landsight::eval
