// The evaluation's experiments (see experiments.h).
#include "eval/experiments.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "eval/parallel.h"
#include "eval/statistics.h"
#include "landsight/error.h"

namespace landsight::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


DetectionRow detection_row(const SceneRecord& rec, int scene) {
  DetectionRow row;
  row.scene = scene;
  std::vector<double> eps, clear, obstacle, thresholds;
  std::vector<bool> truth;
  long on_obstacles = 0, tracked = 0;
  double view_share = 0.0;
  for (const FrameRecord& r : rec.frames) {
    if (!(r.flow_valid && r.moving)) continue;
    eps.push_back(r.eps_star);
    truth.push_back(r.obstacle);
    thresholds.push_back(r.threshold);
    (r.obstacle ? obstacle : clear).push_back(r.eps_star);
    if (r.obstacle) {
      on_obstacles += r.tracked_on_obstacles;
      tracked += r.tracked;
      view_share += r.obstacle_fraction;
    }
  }
  row.obstacle_corner_share = tracked > 0 ? static_cast<double>(on_obstacles) / tracked : kNaN;
  row.obstacle_view_share = obstacle.empty() ? kNaN : view_share / static_cast<double>(obstacle.size());
  row.frames = static_cast<int>(eps.size());
  row.positives = static_cast<int>(obstacle.size());
  row.confusion = flow_detection(rec);
  row.auc_eps = (!clear.empty() && !obstacle.empty()) ? auc(eps, truth) : kNaN;
  row.median_threshold = median(thresholds);
  row.median_eps_clear = median(clear);
  row.median_eps_obstacle = median(obstacle);
  return row;
}

// What a fold scores beyond its appearance result (scoring.h).
enum class Scoring { none, stride_one, all_strides };

FoldResult run_fold(const std::vector<SceneRecord>& records, const Fold& fold,
                    const EvalOptions& eval, Scoring scoring, AppearanceModel* keep = nullptr) {
  const AppearanceOptions& options = eval.appearance;
  FoldResult out;
  out.name = fold.name;
  out.train_frames = static_cast<int>(fold.train.size());
  AppearanceModel model = train_appearance(records, fold.train, options);
  out.samples = model.samples;
  out.result = test_appearance(model, records, fold.test);
  if (scoring != Scoring::none) {
    out.segmented = segment_keyframes(model, records, fold.test, eval.record.preset.segment,
                                      scoring == Scoring::all_strides);
    out.grid_landing = grid_landing(model, records, fold.test, &out.keyframes, &out.grid_landing_lowest);
    if (model.judge_every_position) {
      AppearanceModel sampled = model;  // the same keyframes judged from K random patches
      sampled.judge_every_position = false;
      out.grid_landing_sampled = grid_landing(sampled, records, fold.test, &out.keyframes_sampled);
    } else {
      out.keyframes_sampled = out.keyframes;
      out.grid_landing_sampled = out.grid_landing;
    }
  }
  if (scoring == Scoring::stride_one) {
    auto point = [&](const AppearanceModel& m, int train_k) {
      PatchSweepPoint p;
      p.train_patches = train_k;
      p.test_patches = m.test_patches;
      p.auc = test_appearance(m, records, fold.test).auc;
      for (const LandingScore& l : grid_landing(m, records, fold.test)) p.grid_landing.add(l);
      out.patch_sweep.push_back(p);
    };
    const int atlas = records[static_cast<std::size_t>(fold.test.front().scene)].patches_per_frame;
    const int trained = options.train_patches > 0 ? std::min(options.train_patches, atlas) : atlas;
    for (int k : kPatchSweep) {
      if (k > atlas) continue;
      AppearanceModel m = model;
      m.test_patches = k;
      m.judge_every_position = false;  // the sweep measures K
      point(m, trained);
    }
    // The paper's: 25 patches when training too.
    AppearanceOptions paper = options;
    paper.train_patches = paper.test_patches = std::min(25, atlas);
    paper.judge_every_position = false;
    point(train_appearance(records, fold.train, paper), paper.train_patches);
  }
  if (keep) *keep = std::move(model);
  return out;
}

// An experiment's numbers from its folds' results (in fold order).
Experiment aggregate(const std::string& name, const std::string& environment,
                     const std::vector<SceneRecord>& records, const std::vector<Fold>& folds,
                     std::vector<FoldResult> results) {
  Experiment e;
  e.name = name;
  e.environment = environment;
  std::vector<double> aucs, aucs_vs_eps, nrmses, entropies, pooled_scores;
  std::vector<bool> pooled_truth;
  for (std::size_t k = 0; k < folds.size(); ++k) {
    const Fold& fold = folds[k];
    FoldResult& r = results[k];
    aucs.push_back(r.result.auc);
    aucs_vs_eps.push_back(r.result.auc_vs_eps);
    nrmses.push_back(r.result.nrmse);
    entropies.push_back(r.result.mean_entropy);
    for (std::size_t i = 0; i < fold.test.size(); ++i) {
      const FrameRef& ref = fold.test[i];
      pooled_scores.push_back(r.result.eps_hat[i]);
      pooled_truth.push_back(records[static_cast<std::size_t>(ref.scene)]
                                 .frames[static_cast<std::size_t>(ref.frame)]
                                 .obstacle);
    }
    e.folds.push_back(std::move(r));
  }
  if (!e.folds.empty()) {
    for (std::size_t p = 0; p < e.folds.front().patch_sweep.size(); ++p) {
      PatchSweepPoint sum = e.folds.front().patch_sweep[p];
      sum.grid_landing = {};
      std::vector<double> v;
      for (const FoldResult& f : e.folds) {
        if (p >= f.patch_sweep.size()) continue;
        v.push_back(f.patch_sweep[p].auc);
        sum.grid_landing.add(f.patch_sweep[p].grid_landing);
      }
      sum.auc = mean_of_finite(v);
      e.patch_sweep.push_back(sum);
    }
  }
  e.mean_auc = mean_of_finite(aucs);
  {
    std::vector<double> judged, sampled;
    for (const FoldResult& f : e.folds) {
      judged.push_back(f.keyframes.auc());
      sampled.push_back(f.keyframes_sampled.auc());
      e.keyframes += static_cast<int>(f.keyframes.eps_hat.size());
    }
    e.keyframe_auc = mean_of_finite(judged);
    e.keyframe_auc_sampled = mean_of_finite(sampled);
  }
  e.mean_auc_vs_eps = mean_of_finite(aucs_vs_eps);
  e.mean_nrmse = mean_of_finite(nrmses);
  e.mean_entropy = mean_of_finite(entropies);
  const long pos = std::count(pooled_truth.begin(), pooled_truth.end(), true);
  if (pos > 0 && pos < static_cast<long>(pooled_truth.size())) {
    e.pooled_roc = roc_curve(pooled_scores, pooled_truth);
    e.pooled_auc = auc(pooled_scores, pooled_truth);
  } else {
    e.pooled_auc = kNaN;
  }
  return e;
}

// One environment's "two environments" rows: its model on its own held-out part, then on each
// other environment (in map order).
std::vector<TransferRow> transfer_rows(const std::vector<SceneRecord>& records,
                                       const std::map<std::string, std::vector<int>>& by_env,
                                       const std::string& env, const std::vector<int>& idx,
                                       const EvalOptions& options) {
  std::vector<TransferRow> out;
  const Fold own = time_split(records, idx, options.train_fraction, env);
  const AppearanceModel model = train_appearance(records, own.train, options.appearance);
  std::vector<bool> label, truth;
  for (const FrameRef& ref : own.train) {
    const FrameRecord& fr = records[static_cast<std::size_t>(ref.scene)].frames[static_cast<std::size_t>(ref.frame)];
    if (!(fr.flow_valid && fr.moving)) continue;
    label.push_back(fr.eps_star > fr.threshold);
    truth.push_back(fr.obstacle);
  }
  const double label_error = confusion(label, truth).error();
  TransferRow same;
  same.training_label_error = label_error;
  same.train_environment = env;
  same.test_environment = env;
  same.same = true;
  same.result = test_appearance(model, records, own.test);
  out.push_back(std::move(same));
  for (const auto& [other, other_idx] : by_env) {
    if (other == env) continue;
    std::vector<FrameRef> test;
    for (int s : other_idx) {
      const std::vector<FrameRef> f = all_frames(records, s);
      test.insert(test.end(), f.begin(), f.end());
    }
    TransferRow row;
    row.training_label_error = label_error;
    row.train_environment = env;
    row.test_environment = other;
    row.result = test_appearance(model, records, test);
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace

void validate_options(const EvalOptions& options) {
  require(options.kfold >= 2, "eval: --kfold must be >= 2");
  require(options.train_fraction > 0 && options.train_fraction < 1,
          "eval: the train fraction must be in (0, 1)");
  require(options.jobs >= 1, "eval: jobs must be >= 1");
}

std::vector<SceneRecord> record_scenes(const std::vector<SceneInput>& scenes,
                                       const std::vector<int>& indices, const EvalOptions& options,
                                       const Progress& progress) {
  std::vector<SceneRecord> records(indices.size());
  ProgressCounter counter(progress, static_cast<int>(indices.size()));
  // Each scene has its own renderer, texture library and flow pipeline (record_scene), so
  // scenes share nothing but their read-only inputs.
  parallel_for(static_cast<int>(indices.size()), options.jobs, [&](int k) {
    const SceneInput& in = scenes.at(static_cast<std::size_t>(indices[static_cast<std::size_t>(k)]));
    records[static_cast<std::size_t>(k)] = record_scene(in.scene, in.file, options.textures, options.record);
    counter.tick("render and flow");
  });
  return records;
}

EvalResults analyse(std::vector<SceneRecord> records_in, RealSequenceResult real,
                    const EvalOptions& options, const Progress& progress) {
  require(!records_in.empty(), "eval: no scenes");
  validate_options(options);
  EvalResults out;
  out.records = std::move(records_in);
  out.real = std::move(real);
  const std::vector<SceneRecord>& records = out.records;

  std::map<std::string, std::vector<int>> by_env;
  for (std::size_t i = 0; i < records.size(); ++i) {
    by_env[records[i].environment].push_back(static_cast<int>(i));
    out.detection.push_back(detection_row(records[i], static_cast<int>(i)));
    FlowAccuracyRow fa;
    fa.scene = static_cast<int>(i);
    fa.corners = static_cast<long>(records[i].endpoint_errors.size());
    fa.median = percentile(records[i].endpoint_errors, 50);
    fa.p95 = percentile(records[i].endpoint_errors, 95);
    fa.mean = mean_of_finite(records[i].endpoint_errors);
    out.flow_accuracy.push_back(fa);
    const StageTimes& t = records[i].times;
    out.times.corner_detection += t.corner_detection;
    out.times.tracking += t.tracking;
    out.times.flow_fitting += t.flow_fitting;
    out.times.flow_frames += t.flow_frames;
    out.render_seconds += records[i].render_seconds;
  }

  // Every fold of every experiment is one independent task; the experiments are assembled
  // from their folds' results afterwards, in the order a single thread would run them.
  struct Group {
    std::string name, environment;
    std::vector<Fold> folds;
    std::vector<Experiment>* into = nullptr;  // nullptr: the per-scene folds (Table III)
    Scoring scoring = Scoring::none;
  };
  std::vector<Group> groups;
  {
    Group per_scene;
    for (std::size_t i = 0; i < records.size(); ++i) {
      per_scene.folds.push_back(time_split(records, {static_cast<int>(i)}, options.train_fraction,
                                           records[i].name));
    }
    groups.push_back(std::move(per_scene));
  }
  for (const auto& [env, idx] : by_env) {
    groups.push_back({"kfold1/" + env, env,
                      kfold_random(records, idx, options.kfold, options.kfold_seed), &out.kfold1,
                      Scoring::all_strides});
    groups.push_back({"kfold1-blocks/" + env, env, kfold_blocks(records, idx, options.kfold),
                      &out.kfold1_blocks});
    if (idx.size() >= 2) {
      groups.push_back({"kfold2/" + env, env, leave_one_scene_out(records, idx), &out.kfold2,
                        Scoring::stride_one});
    }
  }
  struct Task {
    std::size_t group, fold;
  };
  std::vector<Task> tasks;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (std::size_t f = 0; f < groups[g].folds.size(); ++f) tasks.push_back({g, f});
  std::vector<std::vector<FoldResult>> results(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) results[g].resize(groups[g].folds.size());
  out.per_scene_models.resize(records.size());
  std::vector<std::string> envs;
  for (const auto& [env, idx] : by_env) envs.push_back(env);
  std::vector<std::vector<TransferRow>> transfer(envs.size());

  const int fold_tasks = static_cast<int>(tasks.size());
  ProgressCounter counter(progress, fold_tasks + static_cast<int>(envs.size()));
  parallel_for(fold_tasks + static_cast<int>(envs.size()), options.jobs, [&](int i) {
    if (i >= fold_tasks) {
      const std::string& env = envs[static_cast<std::size_t>(i - fold_tasks)];
      transfer[static_cast<std::size_t>(i - fold_tasks)] =
          transfer_rows(records, by_env, env, by_env.at(env), options);
      counter.tick("appearance");
      return;
    }
    const Task& t = tasks[static_cast<std::size_t>(i)];
    AppearanceModel* keep = t.group == 0 ? &out.per_scene_models[t.fold] : nullptr;
    results[t.group][t.fold] =
        run_fold(records, groups[t.group].folds[t.fold], options, groups[t.group].scoring, keep);
    counter.tick("appearance");
  });

  out.per_scene = std::move(results[0]);
  // Segmentation and landing per scene, from the K-fold 1 and 2 folds (each keyframe and each
  // frame is tested in exactly one fold of each).
  out.scores.resize(records.size());
  std::vector<std::array<WindowScores, kPositionStrides.size()>> strided(records.size());
  for (std::size_t g = 1; g < groups.size(); ++g) {
    if (groups[g].scoring == Scoring::none) continue;
    const bool first = groups[g].scoring == Scoring::all_strides;
    for (const FoldResult& f : results[g]) {
      for (const SegmentedScene& seg : f.segmented) {
        SceneScores& sc = out.scores[static_cast<std::size_t>(seg.scene)];
        if (first) {
          sc.keyframes += seg.keyframes;
          sc.kfold1.append(seg.strides[0]);
          for (std::size_t i = 0; i < kPositionStrides.size(); ++i)
            strided[static_cast<std::size_t>(seg.scene)][i].append(seg.strides[i]);
        } else {
          sc.kfold2.append(seg.strides[0]);
        }
      }
      for (std::size_t s = 0; s < f.grid_landing.size(); ++s) {
        (first ? out.scores[s].grid_kfold1 : out.scores[s].grid_kfold2).add(f.grid_landing[s]);
        (first ? out.scores[s].grid_kfold1_lowest : out.scores[s].grid_kfold2_lowest)
            .add(f.grid_landing_lowest[s]);
      }
    }
  }
  for (std::size_t s = 0; s < records.size(); ++s) {
    SceneScores& sc = out.scores[s];
    sc.kfold1_auc = sc.kfold1.auc();
    sc.kfold2_auc = sc.kfold2.auc();
    for (std::size_t i = 0; i < kPositionStrides.size(); ++i) sc.kfold1_stride_auc[i] = strided[s][i].auc();
    sc.flying = flying_landing(records[s], options.record.preset.ssl_params().min_speed);
  }
  for (std::size_t g = 1; g < groups.size(); ++g) {
    groups[g].into->push_back(aggregate(groups[g].name, groups[g].environment, records,
                                        groups[g].folds, std::move(results[g])));
  }
  out.position_stride_ms.fill(kNaN);
  out.patch_sweep_ms.fill(kNaN);
  if (!records.front().keyframes.empty()) {
    for (std::size_t k = 0; k < kPatchSweep.size(); ++k) {
      out.patch_sweep_ms[k] = time_texton_patches(out.per_scene_models.front().dictionary,
                                                  records.front().keyframes.back().bgr,
                                                  10 * kPatchSweep[k], 20);
    }
    out.position_stride_ms = time_position_strides(
        out.per_scene_models.front(), records.front().keyframes.back().bgr,
        options.record.preset.segment, 5);
  }
  for (std::vector<TransferRow>& rows : transfer)
    for (TransferRow& r : rows) out.transfer.push_back(std::move(r));
  out.novelty = novelty_experiments(records, options, options.record.preset.ssl.max_novelty);
  return out;
}

EvalResults run_evaluation(const std::vector<SceneInput>& scenes, const EvalOptions& options,
                           const Progress& progress) {
  require(!scenes.empty(), "eval: no scenes");
  validate_options(options);
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> all(scenes.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<SceneRecord> records = record_scenes(scenes, all, options, progress);
  RealSequenceResult real = evaluate_real_sequence(options.real, options.record.preset);
  EvalResults out = analyse(std::move(records), std::move(real), options, progress);
  out.total_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace landsight::eval
