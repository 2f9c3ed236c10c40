// The defaults experiment (see defaults_eval.h).
#include "eval/defaults_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eval/format.h"
#include "eval/parallel.h"
#include "pipeline/grid_histograms.h"
#include "eval/statistics.h"
#include "io/atomic_file.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"
#include "synth/flight.h"

namespace landsight::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The largest K of the patch rows: the base recording keeps this many patches per frame.
constexpr int kMostPatches = 1000;

// The fields the settings change: a row whose preset equals the base's in all of them is the
// base's own value (and shares its recording and models).
bool same_settings(const io::Preset& a, const io::Preset& b) {
  return a.select.max_corners == b.select.max_corners && a.select.grid_cols == b.select.grid_cols &&
         a.select.grid_rows == b.select.grid_rows && a.ssl.texton_patches == b.ssl.texton_patches &&
         a.ssl.dictionary.textons == b.ssl.dictionary.textons &&
         a.ssl.dictionary.patch_size == b.ssl.dictionary.patch_size &&
         a.segment.window == b.segment.window && a.segment.stride == b.segment.stride &&
         a.ssl.regression.features == b.ssl.regression.features &&
         a.ssl.regression.target == b.ssl.regression.target;
}

bool same_recording(const io::Preset& a, const io::Preset& b) {
  return a.select.max_corners == b.select.max_corners && a.select.grid_cols == b.select.grid_cols &&
         a.select.grid_rows == b.select.grid_rows &&
         a.ssl.dictionary.patch_size == b.ssl.dictionary.patch_size;
}

bool same_appearance(const io::Preset& a, const io::Preset& b) {
  return same_recording(a, b) && a.ssl.texton_patches == b.ssl.texton_patches &&
         a.ssl.dictionary.textons == b.ssl.dictionary.textons &&
         a.ssl.regression.features == b.ssl.regression.features &&
         a.ssl.regression.target == b.ssl.regression.target;
}

// The dictionary samples of the noise-floor rows: patches_per_image atlas patches per frame from
// each offset (the base recording keeps kMostPatches, so up to kMostPatches / 50 samples).
constexpr int kDictionarySamples = 3;

// Median of `blocks` timings of `repeats` calls each, ms per call.
template <typename F>
double median_ms(int blocks, int repeats, F&& once) {
  using Clock = std::chrono::steady_clock;
  once();  // warm
  std::vector<double> t;
  for (int b = 0; b < blocks; ++b) {
    const auto t0 = Clock::now();
    for (int r = 0; r < repeats; ++r) once();
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / repeats);
  }
  return median(t);
}

// Median of `n` measurements.
template <typename F>
double median_of(int n, F&& measure) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(measure());
  return median(t);
}

// Two consecutive rendered frames of `scene` (frames 30 and 31: moving in every built-in
// flight), grey, for timing the flow half.
struct TimingPair {
  Image first, second;
  Intrinsics camera;
  double dt = 1.0 / 60.0;
};

TimingPair render_timing_pair(const synth::Scene& scene_in, const EvalOptions& options) {
  synth::Scene scene = scene_in;
  scene.seed += options.record.seed - 1;
  synth::TextureLibrary library(options.textures, scene.seed);
  synth::FlightRenderer renderer(scene, library, options.record.frames);
  TimingPair pair;
  pair.camera = renderer.camera();
  pair.dt = 1.0 / scene.fps;
  synth::SynthFrame frame;
  const int wanted = std::min(31, renderer.frame_count() - 1);
  require(wanted >= 1, "eval: the defaults experiment needs scenes of at least two frames");
  for (int f = 0; f <= wanted; ++f) {
    require(renderer.next(frame), "eval: the renderer ended early");
    if (f == wanted - 1) pair.first = frame.grey;
    if (f == wanted) pair.second = frame.grey;
  }
  return pair;
}

double time_flow_half(const io::Preset& preset, const TimingPair& pair) {
  FlowConfig c = io::flow_config(preset);
  c.fast_backend = fastest_cpu("fast");
  c.lk_backend = fastest_cpu("lk");
  c.fit_backend = fastest_cpu("fit");
  c.camera = pair.camera;
  FlowPipeline flow;
  flow.configure(pair.first.shape(), c);
  std::uint64_t frame = 0;
  return median_ms(5, 40, [&] {
    flow.process(pair.first.view(), pair.second.view(), pair.dt, std::nullopt, ++frame);
  });
}

// An appearance configuration: one recording and one set of appearance options, shared by every
// row that differs from it only in the segmentation.
struct Group {
  std::size_t recording = 0;
  io::Preset preset;
  int dictionary_offset = 0;
  std::vector<std::size_t> rows;  // rows scored with this group's models
  std::vector<SegmentParams> maps;     // the distinct segmentations of those rows
  std::vector<std::size_t> map_of;     // per entry of rows, its index into maps
};

// What one model (a K-fold 2 fold, or a hard scene's) gives.
struct TaskResult {
  double auc = kNaN;
  std::vector<WindowScores> windows;  // per entry of the group's maps
  LandingScore grid;
  AppearanceModel model;  // the group's first is timed
};

std::string tp_fp(const Confusion& c) {
  return report_fixed(c.tp_rate(), 2) + " / " + report_fixed(c.fp_rate(), 2);
}

std::string rate(const LandingScore& s) {
  return s.chosen > 0 ? report_fixed(100.0 * s.rate(), 0) + " %" : "–";
}

}  // namespace

std::vector<DefaultsSetting> defaults_settings() {
  std::vector<DefaultsSetting> out;
  auto corners = [&](int n, int grid, bool paper) {
    const std::string g = std::to_string(grid);
    out.push_back({"corners",
                   grid == 1 ? std::to_string(n) + " strongest" : std::to_string(n) + " over " + g + "x" + g,
                   {"select.max_corners=" + std::to_string(n), "select.grid_cols=" + g, "select.grid_rows=" + g},
                   paper});
  };
  corners(25, 1, true);
  corners(25, 3, false);
  corners(25, 5, false);
  corners(50, 5, false);
  corners(100, 5, false);
  for (int k : {25, 100, 250, 1000}) {
    out.push_back({"appearance patches per frame", std::to_string(k),
                   {"ssl.texton_patches=" + std::to_string(k)}, k == 25});
  }
  for (int t : {15, 30, 50, 80}) {
    out.push_back({"textons", std::to_string(t), {"ssl.textons=" + std::to_string(t)}, t == 30});
  }
  for (const char* f : {"histogram", "sqrt"}) {
    out.push_back({"regression features", std::string(f) == "sqrt" ? "sqrt(q)" : "q",
                   {std::string("ssl.features=") + f}, std::string(f) == "histogram"});
  }
  for (const char* t : {"linear", "log"}) {
    out.push_back({"regression target", std::string(t) == "log" ? "log(eps* + c)" : "eps*",
                   {std::string("ssl.target=") + t}, std::string(t) == "linear"});
  }
  for (int p : {4, 6, 8, 10}) {
    out.push_back({"patch size", std::to_string(p) + " px", {"ssl.patch_size=" + std::to_string(p)},
                   p == 6});
  }
  for (int w : {30, 50, 70, 90}) {
    out.push_back({"segmentation window", std::to_string(w) + " px",
                   {"segment.window=" + std::to_string(w)}, w == 50});
  }
  for (int s : {2, 4, 8}) {
    out.push_back({"segmentation stride", std::to_string(s) + " px",
                   {"segment.stride=" + std::to_string(s)}, s == 4});
  }
  for (int k = 1; k < kDictionarySamples; ++k) {
    DefaultsSetting d{"dictionary sample (noise floor)", "sample " + std::to_string(k + 1), {}, false};
    d.dictionary_offset = k;  // in units of patches_per_image, see defaults_experiment
    out.push_back(d);
  }
  return out;
}

DefaultsResult defaults_experiment(const std::vector<SceneInput>& scenes,
                                   const std::vector<SceneInput>& hard, const EvalOptions& options,
                                   const Progress& progress) {
  require(!scenes.empty(), "eval: no scenes");
  validate_options(options);
  const auto start = std::chrono::steady_clock::now();
  const io::Preset& base = options.record.preset;
  DefaultsResult out;

  // Every row's preset; the recordings they need (0 = the base's).
  const std::vector<DefaultsSetting> settings = defaults_settings();
  std::vector<io::Preset> presets;
  std::vector<io::Preset> recordings = {base};
  std::vector<std::size_t> recording_of;
  for (const DefaultsSetting& s : settings) {
    io::Preset p = base;
    for (const std::string& o : s.overrides) io::apply_override(p, o);
    p.validate();
    std::size_t r = 0;
    while (r < recordings.size() && !same_recording(recordings[r], p)) ++r;
    if (r == recordings.size()) recordings.push_back(p);
    presets.push_back(p);
    recording_of.push_back(r);
  }
  // Appearance groups: rows with the same recording and appearance share their models.
  std::vector<Group> groups;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    std::size_t g = 0;
    const int offset = settings[i].dictionary_offset * presets[i].ssl.dictionary.patches_per_image;
    while (g < groups.size() && !(groups[g].recording == recording_of[i] &&
                                  same_appearance(groups[g].preset, presets[i]) &&
                                  groups[g].dictionary_offset == offset))
      ++g;
    if (g == groups.size()) groups.push_back({recording_of[i], presets[i], offset, {}, {}, {}});
    Group& group = groups[g];
    group.rows.push_back(i);
    const SegmentParams& seg = presets[i].segment;
    std::size_t m = 0;
    while (m < group.maps.size() &&
           !(group.maps[m].window == seg.window && group.maps[m].stride == seg.stride))
      ++m;
    if (m == group.maps.size()) group.maps.push_back(seg);
    group.map_of.push_back(m);
  }

  // Record: every scene (the evaluation's, then the hard ones) rendered once, under every
  // recording. The base keeps kMostPatches per frame for the patch rows, the others their K.
  std::vector<SceneInput> all = scenes;
  all.insert(all.end(), hard.begin(), hard.end());
  std::vector<RecordOptions> variants;
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    RecordOptions v = options.record;
    v.preset = recordings[r];
    v.appearance_patches = r == 0 ? std::max(kMostPatches, options.record.appearance_patches)
                                  : recordings[r].ssl.texton_patches;
    variants.push_back(v);
  }
  std::vector<std::vector<SceneRecord>> records(recordings.size(), std::vector<SceneRecord>(all.size()));
  {
    ProgressCounter counter(progress, static_cast<int>(all.size()));
    parallel_for(static_cast<int>(all.size()), options.jobs, [&](int k) {
      const SceneInput& in = all[static_cast<std::size_t>(k)];
      std::vector<SceneRecord> v = record_scene_variants(in.scene, in.file, options.textures, variants);
      for (std::size_t r = 0; r < v.size(); ++r) records[r][static_cast<std::size_t>(k)] = std::move(v[r]);
      counter.tick("render and flow");
    });
  }
  for (const SceneRecord& rec : records[0]) out.frames += static_cast<int>(rec.frames.size());
  const int evaluated = static_cast<int>(scenes.size());
  std::map<std::string, std::vector<int>> by_env;
  for (int i = 0; i < evaluated; ++i) by_env[records[0][static_cast<std::size_t>(i)].environment].push_back(i);
  for (int i = 0; i < evaluated; ++i) out.scenes.push_back(records[0][static_cast<std::size_t>(i)].name);
  for (std::size_t h = 0; h < hard.size(); ++h) {
    const SceneRecord& rec = records[0][static_cast<std::size_t>(evaluated) + h];
    require(by_env.count(rec.environment) > 0, [&] {
      return "eval: hard scene '" + rec.name + "' is " + rec.environment +
             ", and no evaluation scene is: nothing to train its model on";
    });
    out.hard_scenes.push_back(rec.name);
  }

  // The models: per group, every K-fold 2 fold of every environment and one per hard scene.
  struct Task {
    std::size_t group;
    std::string env;
    Fold fold;
    int hard = -1;  // index into `hard`, or -1 for a K-fold 2 fold
  };
  std::vector<Task> tasks;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::vector<SceneRecord>& recs = records[groups[g].recording];
    for (const auto& [env, idx] : by_env) {
      if (idx.size() < 2) continue;
      for (Fold& f : leave_one_scene_out(recs, idx)) tasks.push_back({g, env, std::move(f), -1});
    }
    for (std::size_t h = 0; h < hard.size(); ++h) {
      const int scene = evaluated + static_cast<int>(h);
      const std::string& env = recs[static_cast<std::size_t>(scene)].environment;
      Fold f;
      f.name = recs[static_cast<std::size_t>(scene)].name;
      for (int s : by_env.at(env)) {
        const std::vector<FrameRef> frames = all_frames(recs, s);
        f.train.insert(f.train.end(), frames.begin(), frames.end());
      }
      f.test = all_frames(recs, scene);
      tasks.push_back({g, env, std::move(f), static_cast<int>(h)});
    }
  }
  std::vector<TaskResult> results(tasks.size());
  {
    ProgressCounter counter(progress, static_cast<int>(tasks.size()));
    parallel_for(static_cast<int>(tasks.size()), options.jobs, [&](int i) {
      const Task& t = tasks[static_cast<std::size_t>(i)];
      const Group& g = groups[t.group];
      const std::vector<SceneRecord>& recs = records[g.recording];
      TaskResult& r = results[static_cast<std::size_t>(i)];
      AppearanceOptions ao = appearance_options(g.preset.ssl_params());
      ao.dictionary_offset = g.dictionary_offset;
      AppearanceModel model = train_appearance(recs, t.fold.train, ao);
      r.auc = test_appearance(model, recs, t.fold.test).auc;
      for (const LandingScore& l : grid_landing(model, recs, t.fold.test)) r.grid.add(l);
      for (const SegmentParams& seg : g.maps) {
        WindowScores w;
        for (const SegmentedScene& s : segment_keyframes(model, recs, t.fold.test, seg, false))
          w.append(s.strides[0]);
        r.windows.push_back(std::move(w));
      }
      r.model = std::move(model);
      counter.tick("appearance");
    });
  }

  // The rows.
  std::vector<std::string> envs;
  for (const auto& [env, idx] : by_env) envs.push_back(env);
  out.rows.resize(settings.size());
  for (std::size_t i = 0; i < settings.size(); ++i) {
    DefaultsRow& row = out.rows[i];
    row.setting = settings[i];
    row.preset_value = same_settings(presets[i], base) && settings[i].dictionary_offset == 0;
    const std::vector<SceneRecord>& recs = records[recording_of[i]];
    for (const std::string& env : envs) {
      DefaultsEnvironment e;
      e.environment = env;
      for (int s : by_env.at(env)) e.flow.add(flow_detection(recs[static_cast<std::size_t>(s)]));
      row.environments.push_back(e);
    }
    for (std::size_t h = 0; h < hard.size(); ++h) {
      DefaultsHard d;
      d.scene = out.hard_scenes[h];
      d.flow = flow_detection(recs[static_cast<std::size_t>(evaluated) + h]);
      row.hard.push_back(d);
    }
  }
  std::vector<std::map<std::string, std::vector<double>>> fold_aucs(settings.size());
  std::vector<std::map<std::string, WindowScores>> env_windows(settings.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const Task& t = tasks[k];
    const Group& g = groups[t.group];
    for (std::size_t j = 0; j < g.rows.size(); ++j) {
      const std::size_t i = g.rows[j];
      DefaultsRow& row = out.rows[i];
      if (t.hard >= 0) {
        DefaultsHard& d = row.hard[static_cast<std::size_t>(t.hard)];
        d.auc = results[k].auc;
        d.window_auc = results[k].windows[g.map_of[j]].auc();
        continue;
      }
      fold_aucs[i][t.env].push_back(results[k].auc);
      env_windows[i][t.env].append(results[k].windows[g.map_of[j]]);
      for (DefaultsEnvironment& e : row.environments)
        if (e.environment == t.env) e.grid.add(results[k].grid);
    }
  }
  for (std::size_t i = 0; i < settings.size(); ++i) {
    for (DefaultsEnvironment& e : out.rows[i].environments) {
      e.auc = mean_of_finite(fold_aucs[i][e.environment]);
      e.window_auc = env_windows[i][e.environment].auc();
    }
  }

  // The costs, one at a time after the parallel work: the flow half per recording, the texton
  // work and the exact map per row, each with the row's own dictionary (its textons and patch
  // size) from its group's first model.
  if (progress) progress("timing", 0, 1);
  const TimingPair pair = render_timing_pair(scenes.front().scene, options);
  const Image* keyframe = nullptr;
  for (const SceneRecord& rec : records[0])
    if (!rec.keyframes.empty()) {
      keyframe = &rec.keyframes.back().bgr;
      break;
    }
  std::vector<double> flow_ms(recordings.size());
  for (std::size_t r = 0; r < recordings.size(); ++r) flow_ms[r] = time_flow_half(recordings[r], pair);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::size_t first = 0;
    while (first < tasks.size() && tasks[first].group != g) ++first;
    require(first < tasks.size(), "eval: a settings group without a model");
    const AppearanceModel& model = results[first].model;
    // The texton work of the loop's judge: 10 K random patches, or, judging every position, the
    // segment stage's label grid of the frame (its one-window map a by-product), the frame's K
    // patches read off it.
    double texton_ms = kNaN;
    if (keyframe && groups[g].preset.ssl.judge_every_position) {
      const SegmentParams grid = grid_histograms::label_grid_params(model.dictionary.patch_size, keyframe->shape());
      texton_ms = median_of(5, [&] { return time_exact_map(model, *keyframe, grid, 5); });
    } else if (keyframe) {
      texton_ms = median_of(5, [&] {
        return time_texton_patches(model.dictionary, *keyframe, 10 * groups[g].preset.ssl.texton_patches, 20);
      });
    }
    std::vector<double> map_ms;
    for (const SegmentParams& seg : groups[g].maps)
      map_ms.push_back(keyframe ? median_of(3, [&] { return time_exact_map(model, *keyframe, seg, 3); }) : kNaN);
    for (std::size_t j = 0; j < groups[g].rows.size(); ++j) {
      DefaultsRow& row = out.rows[groups[g].rows[j]];
      row.flow_ms = flow_ms[recording_of[groups[g].rows[j]]];
      row.texton_ms = texton_ms;
      row.frame_ms = row.flow_ms + row.texton_ms;
      row.map_ms = map_ms[groups[g].map_of[j]];
    }
  }
  if (progress) progress("timing", 1, 1);
  out.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

void write_defaults_report(const std::filesystem::path& outdir, const DefaultsResult& res,
                           const std::string& preset, const std::string& command,
                           double budget_ms) {
  std::ostringstream md;
  md << "# Defaults: each setting against its alternatives\n\n"
        "Produced by `" << command << "` (preset `" << preset << "`, " << res.scenes.size()
     << " evaluation scenes and " << res.hard_scenes.size() << " hard ones, " << res.frames
     << " frames; " << report_fixed(res.total_seconds, 0) << " s). One row per value of one "
        "setting, every other setting at the preset's (`src/eval/defaults_eval.h`):\n\n"
        "- **flow TP / FP**: the flow detector, eps* > the eq. 8 threshold against the renderer's "
        "truth, the moving frames of every evaluation scene of the environment pooled;\n"
        "- **AUC, unseen scenes**: eps-hat on still frames against the truth, K-fold 2 (leave one "
        "scene out), the mean over the folds; every frame from its K recorded random patches "
        "(judging every position, `ssl.judge`, is scored on the keyframes in "
        "`paper-experiments.md`, section 10);\n"
        "- **window AUC**: the exact segmentation map's windows (>= 20 % obstacle against none) "
        "on the held-out scene's keyframes, K-fold 2, pooled;\n"
        "- **grid landing**: the hovering strategy's 3x3 cell from appearance, the share of "
        "decisions whose cell is obstacle-free (where a free cell exists), K-fold 2;\n"
        "- **hard scenes** (`scenes/hard/`: weakly textured obstacles on a strongly textured "
        "ground): each judged by a model trained on every evaluation scene of its environment;\n"
        "- **cost**, ms per frame at the scenes' size on this machine's fastest CPU backend "
        "(medians of repeated runs in this run, so noisy): the flow half (FAST, LK, fit), the "
        "texton work of the loop's judge (10 K patches: K for the frame and K per cell of its "
        "3x3 grid; with `ssl.judge` = every_position, the preset's, the exact label grid of "
        "every position of the frame instead, the K patches read off it), the per-frame pipeline (flow half + texton work; the budget is "
     << report_fixed(budget_ms, 1)
     << " ms), and the exact segmentation map (on demand, not per frame).\n\n"
        "- **dictionary sample (noise floor)**: the preset itself, its dictionaries learnt "
        "from another 50 random patches per frame of the same frames (the first rows of a "
        "setting use the first 50): how far every number moves with nothing changed but the "
        "patches the dictionary happened to see. A difference between two rows smaller than "
        "this spread is not a measured difference.\n\n"
        "**bold**: this preset's value; (paper): the paper's.\n\n";
  const std::vector<std::string> envs = [&] {
    std::vector<std::string> e;
    if (!res.rows.empty())
      for (const DefaultsEnvironment& x : res.rows.front().environments) e.push_back(x.environment);
    return e;
  }();
  auto env_list = [&] {
    std::string s;
    for (std::size_t i = 0; i < envs.size(); ++i) s += (i ? " / " : "") + envs[i];
    return s;
  };
  auto hard_list = [&] {
    std::string s;
    for (std::size_t i = 0; i < res.hard_scenes.size(); ++i) s += (i ? " / " : "") + res.hard_scenes[i];
    return s;
  };
  md << "| setting | value | flow TP / FP, " << env_list() << " | AUC unseen scenes, " << env_list()
     << " | window AUC, " << env_list() << " | grid landing free, " << env_list();
  if (!res.hard_scenes.empty())
    md << " | hard: flow TP / FP, " << hard_list() << " | hard: AUC, " << hard_list()
       << " | hard: window AUC, " << hard_list();
  md << " | flow half ms | texton work ms | per frame ms | exact map ms |\n|---|---|---|---|---|---|";
  if (!res.hard_scenes.empty()) md << "---|---|---|";
  md << "---|---|---|---|\n";
  nlohmann::json jrows = nlohmann::json::array();
  std::string last;
  for (const DefaultsRow& r : res.rows) {
    const std::string value =
        (r.preset_value ? "**" + r.setting.value + "**" : r.setting.value) + (r.setting.paper ? " (paper)" : "");
    md << "| " << (r.setting.setting == last ? "" : r.setting.setting) << " | " << value << " | ";
    last = r.setting.setting;
    auto per_env = [&](auto&& f) {
      std::string s;
      for (std::size_t i = 0; i < r.environments.size(); ++i) s += (i ? " · " : "") + f(r.environments[i]);
      return s;
    };
    auto per_hard = [&](auto&& f) {
      std::string s;
      for (std::size_t i = 0; i < r.hard.size(); ++i) s += (i ? " · " : "") + f(r.hard[i]);
      return s;
    };
    md << per_env([](const DefaultsEnvironment& e) { return tp_fp(e.flow); }) << " | "
       << per_env([](const DefaultsEnvironment& e) { return report_fixed(e.auc, 3); }) << " | "
       << per_env([](const DefaultsEnvironment& e) { return report_fixed(e.window_auc, 3); }) << " | "
       << per_env([](const DefaultsEnvironment& e) { return rate(e.grid); });
    if (!res.hard_scenes.empty())
      md << " | " << per_hard([](const DefaultsHard& h) { return tp_fp(h.flow); }) << " | "
         << per_hard([](const DefaultsHard& h) { return report_fixed(h.auc, 3); }) << " | "
         << per_hard([](const DefaultsHard& h) { return report_fixed(h.window_auc, 3); });
    md << " | " << report_fixed(r.flow_ms, 2) << " | " << report_fixed(r.texton_ms, 2) << " | "
       << report_fixed(r.frame_ms, 2) << (r.frame_ms > budget_ms ? " (over)" : "") << " | "
       << report_fixed(r.map_ms, 2) << " |\n";

    nlohmann::json je = nlohmann::json::array(), jh = nlohmann::json::array();
    for (const DefaultsEnvironment& e : r.environments)
      je.push_back({{"environment", e.environment},
                    {"flow_tp_rate", report_number(e.flow.tp_rate())},
                    {"flow_fp_rate", report_number(e.flow.fp_rate())},
                    {"auc", report_number(e.auc)},
                    {"window_auc", report_number(e.window_auc)},
                    {"grid_landing_free", report_number(e.grid.rate())},
                    {"grid_landing_decisions", e.grid.decisions}});
    for (const DefaultsHard& h : r.hard)
      jh.push_back({{"scene", h.scene},
                    {"flow_tp_rate", report_number(h.flow.tp_rate())},
                    {"flow_fp_rate", report_number(h.flow.fp_rate())},
                    {"auc", report_number(h.auc)},
                    {"window_auc", report_number(h.window_auc)}});
    jrows.push_back({{"setting", r.setting.setting},
                     {"value", r.setting.value},
                     {"overrides", r.setting.overrides},
                     {"preset_value", r.preset_value},
                     {"paper", r.setting.paper},
                     {"environments", je},
                     {"hard", jh}});
  }
  md << "\nEvaluation scenes:";
  for (std::size_t i = 0; i < res.scenes.size(); ++i) md << (i ? ", " : " ") << res.scenes[i];
  md << ".";
  if (!res.hard_scenes.empty()) {
    md << " Hard scenes:";
    for (std::size_t i = 0; i < res.hard_scenes.size(); ++i) md << (i ? ", " : " ") << res.hard_scenes[i];
    md << ".";
  }
  md << " The times (also in `defaults-experiments-timing.json`) change from run to run; every "
        "other number is the same in every run with the same settings.\n";
  const nlohmann::json j = {{"command", command},
                            {"preset", preset},
                            {"scenes", res.scenes},
                            {"hard_scenes", res.hard_scenes},
                            {"rows", jrows}};
  nlohmann::json timing = nlohmann::json::array();
  for (const DefaultsRow& r : res.rows)
    timing.push_back({{"setting", r.setting.setting},
                      {"value", r.setting.value},
                      {"flow_half_ms", report_number(r.flow_ms)},
                      {"texton_work_ms", report_number(r.texton_ms)},
                      {"per_frame_ms", report_number(r.frame_ms)},
                      {"exact_map_ms", report_number(r.map_ms)}});
  io::write_file_atomic(outdir / "defaults-experiments.json", j.dump(1) + "\n");
  io::write_file_atomic(outdir / "defaults-experiments-timing.json",
                        nlohmann::json({{"budget_ms", budget_ms}, {"rows", timing}}).dump(1) + "\n");
  io::write_file_atomic(outdir / "defaults-experiments.md", md.str());
}

}  // namespace landsight::eval
