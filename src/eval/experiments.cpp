// The evaluation's experiments (see experiments.h).
#include "eval/experiments.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "eval/statistics.h"
#include "landsight/error.h"

namespace landsight::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();




std::vector<SceneRecord> record_all(const std::vector<SceneInput>& scenes,
                                    const EvalOptions& options,
                                    const std::function<void(const std::string&, int, int)>& progress) {
  std::vector<SceneRecord> records(scenes.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mutex;
  std::exception_ptr failure;
  const auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= scenes.size()) return;
      try {
        records[i] = record_scene(scenes[i].scene, scenes[i].file, options.textures, options.record);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = scenes.size();
        return;
      }
      const int d = ++done;
      std::lock_guard<std::mutex> lock(mutex);
      if (progress) progress("render and flow", d, static_cast<int>(scenes.size()));
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(scenes.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return records;
}

DetectionRow detection_row(const SceneRecord& rec, int scene) {
  DetectionRow row;
  row.scene = scene;
  std::vector<double> eps, clear, obstacle, thresholds;
  std::vector<bool> truth, decided;
  long on_obstacles = 0, tracked = 0;
  double view_share = 0.0;
  for (const FrameRecord& r : rec.frames) {
    if (!(r.flow_valid && r.moving)) continue;
    eps.push_back(r.eps_star);
    truth.push_back(r.obstacle);
    decided.push_back(r.eps_star > r.threshold);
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
  row.confusion = confusion(decided, truth);
  row.auc_eps = (!clear.empty() && !obstacle.empty()) ? auc(eps, truth) : kNaN;
  row.median_threshold = median(thresholds);
  row.median_eps_clear = median(clear);
  row.median_eps_obstacle = median(obstacle);
  return row;
}

FoldResult run_fold(const std::vector<SceneRecord>& records, const Fold& fold,
                    const AppearanceOptions& options, AppearanceModel* keep = nullptr) {
  FoldResult out;
  out.name = fold.name;
  out.train_frames = static_cast<int>(fold.train.size());
  AppearanceModel model = train_appearance(records, fold.train, options);
  out.samples = model.samples;
  out.result = test_appearance(model, records, fold.test);
  if (keep) *keep = std::move(model);
  return out;
}

Experiment run_experiment(const std::string& name, const std::string& environment,
                          const std::vector<SceneRecord>& records, const std::vector<Fold>& folds,
                          const AppearanceOptions& options) {
  Experiment e;
  e.name = name;
  e.environment = environment;
  std::vector<double> aucs, aucs_vs_eps, nrmses, entropies, pooled_scores;
  std::vector<bool> pooled_truth;
  for (const Fold& fold : folds) {
    FoldResult r = run_fold(records, fold, options);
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
  e.mean_auc = mean_of_finite(aucs);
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

}  // namespace

EvalResults run_evaluation(const std::vector<SceneInput>& scenes, const EvalOptions& options,
                           const std::function<void(const std::string&, int, int)>& progress) {
  require(!scenes.empty(), "eval: no scenes");
  require(options.kfold >= 2, "eval: --kfold must be >= 2");
  require(options.train_fraction > 0 && options.train_fraction < 1,
          "eval: the train fraction must be in (0, 1)");
  const auto start = std::chrono::steady_clock::now();
  EvalResults out;
  out.records = record_all(scenes, options, progress);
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

  const int total_steps = static_cast<int>(records.size()) + 2 * static_cast<int>(by_env.size()) + 1;
  int step = 0;
  const auto tick = [&](const std::string& what) {
    if (progress) progress(what, ++step, total_steps);
  };
  for (std::size_t i = 0; i < records.size(); ++i) {
    const Fold fold = time_split(records, {static_cast<int>(i)}, options.train_fraction,
                                 records[i].name);
    AppearanceModel model;
    out.per_scene.push_back(run_fold(records, fold, options.appearance, &model));
    out.per_scene_models.push_back(std::move(model));
    tick("appearance per scene");
  }
  for (const auto& [env, idx] : by_env) {
    out.kfold1.push_back(run_experiment("kfold1/" + env, env, records,
                                        kfold_random(records, idx, options.kfold, options.kfold_seed),
                                        options.appearance));
    out.kfold1_blocks.push_back(run_experiment("kfold1-blocks/" + env, env, records,
                                               kfold_blocks(records, idx, options.kfold),
                                               options.appearance));
    tick("K-fold 1");
    if (idx.size() >= 2) {
      out.kfold2.push_back(run_experiment("kfold2/" + env, env, records,
                                          leave_one_scene_out(records, idx), options.appearance));
    }
    tick("K-fold 2");
  }
  // Two environments: each environment's model on its own held-out part and on the others.
  for (const auto& [env, idx] : by_env) {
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
    out.transfer.push_back(std::move(same));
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
      out.transfer.push_back(std::move(row));
    }
  }
  out.real = evaluate_real_sequence(options.real, options.record.preset);
  tick("real sequence");
  out.total_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace landsight::eval
