// The height experiment (see height_eval.h).
#include "eval/height_eval.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eval/format.h"
#include "eval/novelty_eval.h"
#include "eval/parallel.h"
#include "eval/statistics.h"
#include "io/atomic_file.h"
#include "landsight/error.h"
#include "landsight/metrics.h"

namespace landsight::eval {
namespace {

// 1.5 -> "1.5", 2 -> "2", 0.75 -> "0.75".
std::string factor_text(double factor) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", factor);
  return buf;
}

// The scenes of one environment flown at one factor, in record order.
std::vector<int> scenes_at(const std::vector<SceneRecord>& records, const std::vector<double>& factor_of,
                           const std::string& env, double factor) {
  std::vector<int> out;
  for (std::size_t i = 0; i < records.size(); ++i)
    if (records[i].environment == env && factor_of[i] == factor) out.push_back(static_cast<int>(i));
  return out;
}

// An environment's models trained at 1x (the first train_fraction of every scene), shared by its
// rows: eps* as the target, and eps* relative to eq. 8.
struct BaseModels {
  Fold split;
  AppearanceModel plain, relative;
};

BaseModels train_base(const std::vector<SceneRecord>& records, const std::vector<int>& base,
                      const std::string& env, const EvalOptions& options) {
  BaseModels m;
  m.split = time_split(records, base, options.train_fraction, env);
  m.plain = train_appearance(records, m.split.train, options.appearance);
  AppearanceOptions relative = options.appearance;
  relative.relative_target = true;
  m.relative = train_appearance(records, m.split.train, relative);
  return m;
}

HeightRow height_row(const std::vector<SceneRecord>& records, const std::vector<SceneRecord>& rescaled,
                     const BaseModels& base,
                     const std::vector<int>& here, const std::string& env, double factor,
                     const EvalOptions& options) {
  HeightRow row;
  row.environment = env;
  row.factor = factor;
  const Fold at_factor = time_split(records, here, options.train_fraction, env);
  std::vector<double> heights;
  for (const FrameRef& ref : at_factor.test)
    heights.push_back(records[static_cast<std::size_t>(ref.scene)].frames[static_cast<std::size_t>(ref.frame)].height);
  row.median_height = median(heights);
  for (int s : here) row.flow.add(flow_detection(records[static_cast<std::size_t>(s)]));
  // At 1x the flights are the base's: the model trained here is the base's plain model.
  row.trained_here =
      factor == 1.0 ? test_appearance(base.plain, records, at_factor.test)
                    : test_appearance(train_appearance(records, at_factor.train, options.appearance),
                                      records, at_factor.test);
  row.plain = test_appearance(base.plain, records, at_factor.test);
  row.relative = test_appearance(base.relative, records, at_factor.test);
  row.rescaled = factor == 1.0 ? row.plain : test_appearance(base.plain, rescaled, at_factor.test);
  const NoveltyScores n =
      novelty_scores(records, base.plain, base.split.train, base.split.test, at_factor.test, options);
  row.novelty_auc = factor == 1.0 ? std::nan("") : separation_auc(n.novelty_own, n.novelty_novel);
  row.novelty_above = share_above(n.novelty_novel, options.record.preset.ssl.max_novelty);
  return row;
}

std::string tp_fp(const AppearanceResult& r) {
  return report_fixed(r.confusion.tp_rate(), 2) + " / " + report_fixed(r.confusion.fp_rate(), 2);
}

nlohmann::json result_json(const AppearanceResult& r) {
  return {{"auc", report_number(r.auc)},
          {"nrmse", report_number(r.nrmse)},
          {"tp_rate", report_number(r.confusion.tp_rate())},
          {"fp_rate", report_number(r.confusion.fp_rate())}};
}

}  // namespace

synth::Scene scale_flight_height(const synth::Scene& scene, double factor) {
  require(std::isfinite(factor) && factor > 0, [&] {
    return "scene '" + scene.name + "': height factor " + std::to_string(factor) + " must be > 0";
  });
  synth::Scene out = scene;
  out.flight.start_z *= factor;
  double lowest = out.flight.start_z;
  for (synth::FlightSegment& seg : out.flight.segments) {
    if (seg.kind == synth::SegmentKind::vertical || seg.kind == synth::SegmentKind::move) {
      seg.to_z *= factor;
      lowest = std::min(lowest, seg.to_z);
    }
  }
  double tallest = 0.0;
  for (const synth::Obstacle& o : scene.obstacles) tallest = std::max(tallest, o.height);
  require(lowest >= tallest + kHeightClearance, [&] {
    return "scene '" + scene.name + "': at height factor " + factor_text(factor) +
           " the flight's lowest point (" + report_fixed(lowest, 2) + " m) comes within " +
           report_fixed(kHeightClearance, 1) + " m of its tallest obstacle (" +
           report_fixed(tallest, 2) + " m); use a larger factor";
  });
  out.name = scene.name + "@" + factor_text(factor) + "x";
  return out;
}

std::pair<std::vector<SceneRecord>, std::vector<SceneRecord>> record_height_flights(
    const std::vector<SceneInput>& scenes, const std::vector<double>& factor_of,
    const EvalOptions& options, const Progress& progress) {
  require(scenes.size() == factor_of.size(), "eval: one height factor per scene");
  std::pair<std::vector<SceneRecord>, std::vector<SceneRecord>> out;
  out.first.resize(scenes.size());
  out.second.resize(scenes.size());
  ProgressCounter counter(progress, static_cast<int>(scenes.size()));
  parallel_for(static_cast<int>(scenes.size()), options.jobs, [&](int i) {
    const auto k = static_cast<std::size_t>(i);
    std::vector<RecordOptions> variants = {options.record};
    if (factor_of[k] != 1.0) {
      variants.push_back(options.record);
      variants.back().appearance_scale = factor_of[k];
    }
    std::vector<SceneRecord> recs =
        record_scene_variants(scenes[k].scene, scenes[k].file, options.textures, variants);
    out.first[k] = std::move(recs[0]);
    if (recs.size() > 1) out.second[k] = std::move(recs[1]);
    counter.tick("render and flow");
  });
  return out;
}

std::vector<HeightRow> height_experiment(const std::vector<SceneRecord>& records,
                                         const std::vector<SceneRecord>& rescaled,
                                         const std::vector<double>& factor_of,
                                         const std::vector<double>& factors,
                                         const EvalOptions& options) {
  require(records.size() == factor_of.size() && rescaled.size() == records.size(),
          "eval: one height factor and one rescaled recording per record");
  std::vector<std::string> envs;
  for (const SceneRecord& r : records)
    if (std::find(envs.begin(), envs.end(), r.environment) == envs.end()) envs.push_back(r.environment);
  std::sort(envs.begin(), envs.end());
  std::vector<double> all = {1.0};
  for (double f : factors)
    if (std::find(all.begin(), all.end(), f) == all.end()) all.push_back(f);
  struct Item {
    std::size_t env;
    double factor;
    std::vector<int> here;
  };
  std::vector<std::vector<int>> bases;
  std::vector<Item> items;
  for (std::size_t e = 0; e < envs.size(); ++e) {
    const std::string& env = envs[e];
    bases.push_back(scenes_at(records, factor_of, env, 1.0));
    const std::vector<int>& base = bases.back();
    require(!base.empty(), "eval: the height experiment has no " + env + " scene at factor 1");
    for (double f : all) {
      std::vector<int> here = scenes_at(records, factor_of, env, f);
      require(here.size() == base.size(), [&] {
        return "eval: " + std::to_string(here.size()) + " " + env + " scenes at height factor " +
               factor_text(f) + ", " + std::to_string(base.size()) + " at factor 1";
      });
      items.push_back({e, f, std::move(here)});
    }
  }
  std::vector<BaseModels> models(envs.size());
  parallel_for(static_cast<int>(envs.size()), options.jobs, [&](int e) {
    models[static_cast<std::size_t>(e)] =
        train_base(records, bases[static_cast<std::size_t>(e)], envs[static_cast<std::size_t>(e)], options);
  });
  std::vector<HeightRow> rows(items.size());
  parallel_for(static_cast<int>(items.size()), options.jobs, [&](int i) {
    const Item& it = items[static_cast<std::size_t>(i)];
    rows[static_cast<std::size_t>(i)] =
        height_row(records, rescaled, models[it.env], it.here, envs[it.env], it.factor, options);
  });
  return rows;
}

void write_height_report(const std::filesystem::path& outdir, const std::vector<HeightRow>& rows,
                         const std::vector<SceneRecord>& records,
                         const std::vector<double>& factor_of, const std::string& command,
                         double max_novelty) {
  std::ostringstream md;
  md << "# Height: a model trained at one height, judging frames at another\n\n"
        "Produced by `" << command << "`.\n\n"
        "Every scene is flown again with its flight's heights multiplied by the factor (same "
        "path, speed, obstacles, textures and render seed). Per environment, a model trained on "
        "the first part of every scene at 1x judges the rest of every scene flown at the factor "
        "(`src/eval/height_eval.h`). eps* scales with the height (eq. 8: about V f H / h^2 for an "
        "obstacle of height H), and the ground's texture shrinks in the image as the camera "
        "climbs. AUC: eps-hat against the renderer's truth (threshold-free: it measures the "
        "histograms); TP / FP: eps-hat above the model's obstacle threshold (what the loop "
        "decides: with `ssl.calibrate_threshold` the one at which the training samples' eps-hat "
        "flags as many of them as eps* > threshold does, else the training eps* threshold); "
        "NRMSE against that flight's eps*. \"Relative\" learns eps* / du (eq. 8 without its floor, "
        "about H / dh at any height and speed) and decides the same way in du. "
        "\"Rescaled\": the model trained at 1x judging the frames at the factor resampled by it before "
        "the patches are cut (the 1x flight's ground scale: what `ssl.ground_scale` and `landsight "
        "predict --height` do with the model's reference height on a flight at constant height). "
        "\"Trained here\": a model trained on the first part of the flights at that factor, the "
        "reference for what the height itself allows. Novelty: the loop's \"learn again\" signal "
        "under the 1x model, the AUC of telling the frames at the factor from the held-out 1x "
        "frames, and the share above `ssl.max_novelty` (at 1x: of the held-out frames).\n\n"
        "| environment | height factor | median height (m) | test frames (obstacle) | flow TP / FP "
        "| AUC trained here | AUC trained at 1x | TP / FP trained at 1x | NRMSE % trained at 1x "
        "| AUC relative | TP / FP relative | AUC rescaled | TP / FP rescaled | novelty AUC "
        "| novelty > " << report_fixed(max_novelty, 2) << " |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json jrows = nlohmann::json::array();
  for (const HeightRow& r : rows) {
    md << "| " << r.environment << " | " << factor_text(r.factor) << " | "
       << report_fixed(r.median_height, 1) << " | " << r.plain.frames << " (" << r.plain.positives
       << ") | " << report_fixed(r.flow.tp_rate(), 2) << " / " << report_fixed(r.flow.fp_rate(), 2)
       << " | " << report_fixed(r.trained_here.auc, 2) << " | " << report_fixed(r.plain.auc, 2)
       << " | " << tp_fp(r.plain) << " | " << report_fixed(100 * r.plain.nrmse, 1) << " | "
       << report_fixed(r.relative.auc, 2) << " | " << tp_fp(r.relative) << " | "
       << report_fixed(r.rescaled.auc, 2) << " | " << tp_fp(r.rescaled) << " | "
       << report_fixed(r.novelty_auc, 2) << " | " << report_fixed(100 * r.novelty_above, 1) << " % |\n";
    jrows.push_back({{"environment", r.environment},
                     {"factor", r.factor},
                     {"median_height_m", report_number(r.median_height)},
                     {"frames", r.plain.frames},
                     {"positives", r.plain.positives},
                     {"flow_tp_rate", report_number(r.flow.tp_rate())},
                     {"flow_fp_rate", report_number(r.flow.fp_rate())},
                     {"trained_here", result_json(r.trained_here)},
                     {"trained_1x", result_json(r.plain)},
                     {"trained_1x_relative", result_json(r.relative)},
                     {"trained_1x_rescaled", result_json(r.rescaled)},
                     {"novelty_auc", report_number(r.novelty_auc)},
                     {"novelty_above", report_number(r.novelty_above)}});
  }
  md << "\nScenes:";
  nlohmann::json jscenes = nlohmann::json::array();
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (factor_of[i] != 1.0) continue;
    md << (jscenes.empty() ? " " : ", ") << records[i].name;
    jscenes.push_back(records[i].name);
  }
  md << ".\n";
  const nlohmann::json j = {{"command", command}, {"scenes", jscenes}, {"max_novelty", max_novelty}, {"rows", jrows}};
  io::write_file_atomic(outdir / "height-experiments.json", j.dump(1) + "\n");
  io::write_file_atomic(outdir / "height-experiments.md", md.str());
}

}  // namespace landsight::eval
