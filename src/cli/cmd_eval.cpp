// `landsight eval -o OUTDIR`: the paper's experiments on the rendered scenes and the real
// sequence, reported beside the paper's numbers (src/eval/).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "cli/cli_common.h"
#include "cli/synth_common.h"
#include "eval/eval_parts.h"
#include "eval/experiments.h"
#include "eval/defaults_eval.h"
#include "eval/height_eval.h"
#include "eval/report.h"
#include "io/sequence.h"
#include "landsight/config.h"
#include "landsight/error.h"
#include "synth/builtin_scenes.h"

namespace landsight::cli {
namespace {

constexpr const char* kDefaultReal = "../shared/data/ris-downward";

struct EvalCliOptions {
  std::vector<std::string> scenes;
  PresetOptions preset;
  std::string outdir, textures, size, real = "auto";
  int patches = 1000;
  int frames = 0;
  long seed = 1;
  int kfold = 9;
  double train_fraction = 0.8;
  int jobs = 0;               // 0 = not given: one per core
  bool jobs_given = false;
  std::string shard;          // "I/N"
  std::vector<std::string> merge;
  std::vector<double> heights;  // --heights: the height experiment instead of the paper's
  bool defaults = false;        // --defaults: the defaults experiment instead of the paper's
  std::vector<std::string> given_settings;  // the settings options given on the command line
  bool progress = false;
};

// Options that change results: a merge takes them from its parts, so it refuses them.
constexpr const char* kSettingOptions[] = {"SCENES",  "--preset", "--set",   "--patches",
                                           "--frames", "--seed",  "--kfold", "--train-fraction",
                                           "--textures", "--size", "--real"};

std::string command_line(const EvalCliOptions& o) {
  std::ostringstream s;
  s << "landsight eval";
  for (const std::string& sc : o.scenes) s << " " << sc;
  if (o.preset.preset != io::kDefaultPreset) s << " --preset " << o.preset.preset;
  for (const std::string& set : o.preset.sets) s << " --set " << set;
  if (o.patches != 1000) s << " --patches " << o.patches;
  if (o.frames != 0) s << " --frames " << o.frames;
  if (o.seed != 1) s << " --seed " << o.seed;
  if (o.kfold != 9) s << " --kfold " << o.kfold;
  if (o.train_fraction != 0.8) s << " --train-fraction " << o.train_fraction;
  if (!o.textures.empty()) s << " --textures " << o.textures;
  if (!o.size.empty()) s << " --size " << o.size;
  if (o.real != "auto") s << " --real " << o.real;
  for (std::size_t i = 0; i < o.heights.size(); ++i) s << (i ? "," : " --heights ") << o.heights[i];
  if (o.defaults) s << " --defaults";
  s << " -o " << o.outdir;
  return s.str();
}

// The settings of a sweep (what a part carries to the merge), and back.
nlohmann::json settings_json(const EvalCliOptions& o) {
  return {{"scenes", o.scenes},     {"preset", o.preset.preset}, {"sets", o.preset.sets},
          {"patches", o.patches},   {"frames", o.frames},        {"seed", o.seed},
          {"kfold", o.kfold},       {"train_fraction", o.train_fraction},
          {"textures", o.textures}, {"size", o.size},            {"real", o.real}};
}

EvalCliOptions options_from_settings(const nlohmann::json& j, const std::string& part) {
  EvalCliOptions o;
  try {
    o.scenes = j.at("scenes").get<std::vector<std::string>>();
    o.preset.preset = j.at("preset").get<std::string>();
    o.preset.sets = j.at("sets").get<std::vector<std::string>>();
    o.patches = j.at("patches").get<int>();
    o.frames = j.at("frames").get<int>();
    o.seed = j.at("seed").get<long>();
    o.kfold = j.at("kfold").get<int>();
    o.train_fraction = j.at("train_fraction").get<double>();
    o.textures = j.at("textures").get<std::string>();
    o.size = j.at("size").get<std::string>();
    o.real = j.at("real").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw Error("eval part '" + part + "' has broken settings (" + e.what() + ")");
  }
  return o;
}

// What a run needs besides the scenes, resolved from the settings. `for_merge`: no textures or
// real-sequence folder (the parts already rendered and read them).
struct Resolved {
  eval::EvalOptions options;
  eval::ReportContext ctx;
  std::string preset_source;  // the preset's text for the fingerprint (a file's bytes, or a name)
};

Resolved resolve(const EvalCliOptions& o, int jobs, bool for_merge) {
  require(o.patches >= 1, "--patches " + std::to_string(o.patches) + " must be >= 1");
  require(o.frames >= 0, "--frames must be >= 0");
  require(o.seed >= 1, "--seed must be >= 1");
  Resolved r;
  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  const std::string& p = o.preset.preset;
  r.preset_source = p;
  if (p.find('/') != std::string::npos || (p.size() > 5 && p.substr(p.size() - 5) == ".toml")) {
    std::ifstream in(p, std::ios::binary);
    r.preset_source.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  eval::EvalOptions& options = r.options;
  options.record.preset = preset;
  options.record.appearance_patches = o.patches;
  options.record.frames = o.frames;
  options.record.seed = static_cast<std::uint64_t>(o.seed);
  const SslParams ssl = preset.ssl_params();
  // The histograms count the preset's K patches per frame (the first K of the recorded ones).
  require(ssl.texton_patches <= o.patches,
          "--patches " + std::to_string(o.patches) + " records fewer patches per frame than the preset's " +
              "ssl.texton_patches = " + std::to_string(ssl.texton_patches));
  options.appearance = eval::appearance_options(ssl);
  options.kfold = o.kfold;
  options.kfold_seed = static_cast<std::uint64_t>(o.seed);
  options.train_fraction = o.train_fraction;
  options.jobs = jobs;
  if (!for_merge) {
    options.textures = resolve_texture_search(o.textures);
    if (o.real == "auto") {
      if (std::filesystem::is_directory(kDefaultReal)) options.real.folder = kDefaultReal;
    } else if (o.real != "none") {
      require(std::filesystem::is_directory(o.real), "--real '" + o.real + "' is not a folder");
      options.real.folder = o.real;
    }
  }
  eval::validate_options(options);
  r.ctx.command = command_line(o);
  r.ctx.preset = o.preset.preset;
  r.ctx.seed = static_cast<std::uint64_t>(o.seed);
  r.ctx.appearance_patches = ssl.texton_patches;
  r.ctx.kfold = o.kfold;
  r.ctx.train_fraction = o.train_fraction;
  return r;
}

// --size WxH: every scene rendered at that size.
void resize_to_option(const EvalCliOptions& o, std::vector<eval::SceneInput>& inputs) {
  if (o.size.empty()) return;
  const Shape shape = io::parse_frame_size(o.size, "--size");
  for (eval::SceneInput& in : inputs) synth::resize_scene(in.scene, shape);
}

std::vector<eval::SceneInput> resolve_inputs(const EvalCliOptions& o) {
  std::vector<eval::SceneInput> inputs;
  if (o.scenes.empty()) {
    for (synth::NamedScene& s : synth::builtin_evaluation_scenes()) {
      inputs.push_back({std::move(s.scene), s.origin});
    }
  }
  for (const std::string& what : o.scenes) {
    for (synth::NamedScene& s : synth::resolve_scenes(what)) {
      inputs.push_back({std::move(s.scene), s.origin});
    }
  }
  resize_to_option(o, inputs);
  return inputs;
}

// Every setting that changes results, the build, the preset's text and each scene: parts of
// one sweep have the same fingerprint, parts of different sweeps (almost surely) not.
std::string fingerprint(const EvalCliOptions& o, const Resolved& r, bool real,
                        const std::vector<const synth::Scene*>& scenes) {
  EvalCliOptions no_outdir = o;
  no_outdir.outdir.clear();
  std::string text = command_line(no_outdir) + "\nrevision " + LANDSIGHT_GIT_REVISION +
                     "\nreal " + (real ? "yes" : "no") + "\npreset\n" + r.preset_source;
  for (const synth::Scene* s : scenes) text += "\nscene\n" + eval::scene_bytes(*s);
  return eval::fingerprint_hex(text);
}

eval::Progress progress_printer(const EvalCliOptions& o) {
  const bool show = o.progress || ::isatty(STDERR_FILENO) == 1;
  return [show](const std::string& what, int done, int total) {
    if (show) std::fprintf(stderr, "\reval: %-22s %d/%d   ", what.c_str(), done, total);
  };
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// --shard I/N: this part's units, recorded and written as OUTDIR/eval-part-I-of-N.lsev.
int run_shard(const EvalCliOptions& o, int jobs) {
  const auto start = Clock::now();
  const auto [shard, of] = eval::parse_shard(o.shard, "--shard");
  const std::vector<eval::SceneInput> inputs = resolve_inputs(o);
  require(!inputs.empty(), "eval: no scenes");
  const Resolved r = resolve(o, jobs, false);
  const bool real = !r.options.real.folder.empty();
  const int scenes = static_cast<int>(inputs.size());
  std::vector<const synth::Scene*> all;
  for (const eval::SceneInput& in : inputs) all.push_back(&in.scene);

  eval::Part part;
  eval::PartHeader& h = part.header;
  h.shard = shard;
  h.of = of;
  h.settings = settings_json(o);
  h.fingerprint = fingerprint(o, r, real, all);
  h.revision = LANDSIGHT_GIT_REVISION;
  h.scenes = scenes;
  h.real = real;
  h.units = eval::shard_units(scenes + (real ? 1 : 0), shard, of);
  std::vector<int> mine;
  for (int u : h.units)
    if (u < scenes) mine.push_back(u);
  const eval::Progress progress = progress_printer(o);
  std::vector<eval::SceneRecord> records = eval::record_scenes(inputs, mine, r.options, progress);
  for (std::size_t k = 0; k < mine.size(); ++k) part.records.emplace_back(mine[k], std::move(records[k]));
  if (real && !h.units.empty() && h.units.back() == scenes)
    part.real = eval::evaluate_real_sequence(r.options.real, r.options.record.preset);
  h.seconds = seconds_since(start);
  eval::write_part(o.outdir, part);
  if (o.progress || ::isatty(STDERR_FILENO) == 1) std::fprintf(stderr, "\n");
  std::cerr << "eval: part " << shard << " of " << of << ": " << mine.size() << " of " << scenes
            << " scenes" << (part.real ? " and the real sequence" : "") << " in "
            << fixed(h.seconds, 0) << " s -> '"
            << (std::filesystem::path(o.outdir) / eval::part_file_name(shard, of)).string()
            << "'; merge the parts with `landsight eval --merge DIR... -o OUTDIR`\n";
  return 0;
}

std::string part_label(const eval::Part& p, const std::filesystem::path& file) {
  return "'" + file.string() + "' (part " + std::to_string(p.header.shard) + " of " +
         std::to_string(p.header.of) + ")";
}

// The settings that differ between two parts, for the message of a mismatch.
std::string settings_difference(const nlohmann::json& a, const nlohmann::json& b) {
  std::string out;
  for (auto it = a.begin(); it != a.end(); ++it) {
    if (!b.contains(it.key()) || b.at(it.key()) != it.value())
      out += (out.empty() ? "" : ", ") + it.key() + " " + it.value().dump() + " vs " +
             (b.contains(it.key()) ? b.at(it.key()).dump() : std::string("(none)"));
  }
  return out.empty() ? "the same options, but other scene or preset contents, or another build"
                     : out;
}

// --merge DIR...: the parts of one sweep, checked complete and consistent, into one report.
int run_merge(const EvalCliOptions& o, int jobs) {
  const auto start = Clock::now();
  if (!o.given_settings.empty()) {
    std::string given;
    for (const std::string& g : o.given_settings) given += (given.empty() ? "" : ", ") + g;
    throw Error("--merge takes the sweep's settings from its parts; drop " + given);
  }
  require(o.shard.empty(), "--merge and --shard do not go together (merge the parts once all are done)");
  std::vector<std::filesystem::path> files;
  for (const std::string& dir : o.merge)
    for (const std::filesystem::path& f : eval::find_parts(dir)) files.push_back(f);
  std::vector<eval::Part> parts;
  for (const std::filesystem::path& f : files) parts.push_back(eval::read_part(f));

  const eval::PartHeader& first = parts.front().header;
  std::vector<int> owner(static_cast<std::size_t>(first.of), -1);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const eval::PartHeader& h = parts[i].header;
    if (h.of != first.of)
      throw Error("parts of different splits: " + part_label(parts.front(), files.front()) +
                  " and " + part_label(parts[i], files[i]));
    if (h.fingerprint != first.fingerprint || h.scenes != first.scenes || h.real != first.real)
      throw Error("parts of different sweeps: " + part_label(parts[i], files[i]) + " and " +
                  part_label(parts.front(), files.front()) + " differ in " +
                  settings_difference(h.settings, first.settings));
    if (h.shard < 1 || h.shard > h.of) throw Error(part_label(parts[i], files[i]) + " has no valid shard number");
    int& seen = owner[static_cast<std::size_t>(h.shard - 1)];
    if (seen >= 0)
      throw Error("part " + std::to_string(h.shard) + " of " + std::to_string(h.of) + " given twice: '" +
                  files[static_cast<std::size_t>(seen)].string() + "' and '" + files[i].string() + "'");
    seen = static_cast<int>(i);
  }
  std::string missing;
  for (int s = 0; s < first.of; ++s)
    if (owner[static_cast<std::size_t>(s)] < 0) missing += (missing.empty() ? "" : ", ") + std::to_string(s + 1);
  if (!missing.empty())
    throw Error("incomplete sweep: part(s) " + missing + " of " + std::to_string(first.of) +
                " missing (found " + std::to_string(parts.size()) + ")");
  if (first.revision != LANDSIGHT_GIT_REVISION)
    throw Error("the parts were made by build " + first.revision + ", this is build " +
                LANDSIGHT_GIT_REVISION + ": merge with the build that made them");

  EvalCliOptions settings = options_from_settings(first.settings, files.front().string());
  settings.outdir = o.outdir;
  settings.progress = o.progress;
  const Resolved r = resolve(settings, jobs, true);
  std::vector<std::optional<eval::SceneRecord>> slots(static_cast<std::size_t>(first.scenes));
  std::optional<eval::RealSequenceResult> real;
  double part_seconds = 0;
  for (eval::Part& p : parts) {
    part_seconds += p.header.seconds;
    const std::vector<int> expect = eval::shard_units(first.scenes + (first.real ? 1 : 0), p.header.shard, p.header.of);
    if (p.header.units != expect)
      throw Error("eval part of shard " + std::to_string(p.header.shard) + " holds other units than its shard's");
    for (auto& [index, rec] : p.records) {
      if (index < 0 || index >= first.scenes || slots[static_cast<std::size_t>(index)])
        throw Error("eval part of shard " + std::to_string(p.header.shard) + " holds scene " +
                    std::to_string(index) + " twice or out of range");
      slots[static_cast<std::size_t>(index)] = std::move(rec);
    }
    if (p.real) real = std::move(*p.real);
  }
  std::vector<eval::SceneRecord> records;
  std::vector<const synth::Scene*> scenes;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (!slots[i]) throw Error("the parts hold no record of scene " + std::to_string(i));
    records.push_back(std::move(*slots[i]));
  }
  for (const eval::SceneRecord& rec : records) scenes.push_back(&rec.scene);
  if (first.real && !real) throw Error("the parts hold no result of the real sequence");
  // The preset is read again here: the same name or file must still give the same parameters.
  if (fingerprint(settings, r, first.real, scenes) != first.fingerprint)
    throw Error("the preset '" + settings.preset.preset + "' or the scenes differ from those the "
                "parts were made with (fingerprint mismatch)");

  eval::RealSequenceResult real_result;
  if (real) {
    real_result = std::move(*real);
  } else {
    real_result = eval::evaluate_real_sequence(r.options.real, r.options.record.preset);
  }
  const eval::Progress progress = progress_printer(o);
  eval::EvalResults results = eval::analyse(std::move(records), std::move(real_result), r.options, progress);
  results.total_seconds = part_seconds + seconds_since(start);
  if (o.progress || ::isatty(STDERR_FILENO) == 1) std::fprintf(stderr, "\n");
  eval::ReportContext ctx = r.ctx;
  ctx.parts = first.of;
  eval::write_report(o.outdir, results, r.options, ctx);
  std::cerr << "eval: merged " << parts.size() << " parts, " << results.records.size()
            << " scenes -> '" << (std::filesystem::path(o.outdir) / "paper-experiments.md").string()
            << "'\n";
  return 0;
}

// --heights F,...: every scene flown at 1x and at each factor, the height experiment
// (eval/height_eval.h) into OUTDIR/height-experiments.md and .json.
int run_heights(const EvalCliOptions& o, int jobs) {
  require(o.shard.empty() && o.merge.empty(),
          "--heights runs the height experiment alone; it does not go with --shard or --merge");
  const auto start = Clock::now();
  std::vector<eval::SceneInput> inputs = resolve_inputs(o);
  require(!inputs.empty(), "eval: no scenes");
  const Resolved r = resolve(o, jobs, false);
  std::vector<double> factor_of(inputs.size(), 1.0);
  const std::size_t base = inputs.size();
  std::vector<double> flown = {1.0};  // each factor once
  for (double f : o.heights) {
    if (std::find(flown.begin(), flown.end(), f) != flown.end()) continue;
    flown.push_back(f);
    for (std::size_t i = 0; i < base; ++i) {
      inputs.push_back({eval::scale_flight_height(inputs[i].scene, f), inputs[i].file});
      factor_of.push_back(f);
    }
  }
  const eval::Progress progress = progress_printer(o);
  const auto [records, rescaled] = eval::record_height_flights(inputs, factor_of, r.options, progress);
  const std::vector<eval::HeightRow> rows =
      eval::height_experiment(records, rescaled, factor_of, o.heights, r.options);
  if (o.progress || ::isatty(STDERR_FILENO) == 1) std::fprintf(stderr, "\n");
  std::filesystem::create_directories(o.outdir);
  eval::write_height_report(o.outdir, rows, records, factor_of, command_line(o),
                            r.options.record.preset.ssl.max_novelty);
  std::cerr << "eval: " << base << " scenes at " << records.size() / base
            << " heights in " << fixed(seconds_since(start), 0) << " s -> '"
            << (std::filesystem::path(o.outdir) / "height-experiments.md").string() << "'\n";
  return 0;
}

// --defaults: every setting against its alternatives (eval/defaults_eval.h) on the scenes and
// the built-in hard ones, into OUTDIR/defaults-experiments.md and .json.
int run_defaults(const EvalCliOptions& o, int jobs) {
  require(o.shard.empty() && o.merge.empty() && o.heights.empty(),
          "--defaults runs the defaults experiment alone; it does not go with --shard, --merge "
          "or --heights");
  std::vector<eval::SceneInput> inputs = resolve_inputs(o);
  require(!inputs.empty(), "eval: no scenes");
  std::vector<eval::SceneInput> hard;
  for (synth::NamedScene& s : synth::builtin_hard_scenes()) hard.push_back({std::move(s.scene), s.origin});
  resize_to_option(o, hard);
  const Resolved r = resolve(o, jobs, false);
  const eval::Progress progress = progress_printer(o);
  const eval::DefaultsResult result = eval::defaults_experiment(inputs, hard, r.options, progress);
  if (o.progress || ::isatty(STDERR_FILENO) == 1) std::fprintf(stderr, "\n");
  std::filesystem::create_directories(o.outdir);
  eval::write_defaults_report(o.outdir, result, r.ctx.preset, command_line(o), eval::kFrameBudgetMs);
  std::cerr << "eval: " << result.rows.size() << " settings on " << inputs.size() << " + "
            << hard.size() << " scenes in " << fixed(result.total_seconds, 0) << " s -> '"
            << (std::filesystem::path(o.outdir) / "defaults-experiments.md").string() << "'\n";
  return 0;
}

int run_eval(const EvalCliOptions& o) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (o.jobs_given)
    require(o.jobs >= 1, "--jobs " + std::to_string(o.jobs) + " must be >= 1 (default: one per core, " +
                             std::to_string(cores) + " here)");
  const int jobs = o.jobs_given ? o.jobs : cores;
  if (o.defaults) return run_defaults(o, jobs);
  if (!o.heights.empty()) return run_heights(o, jobs);
  if (!o.merge.empty()) return run_merge(o, jobs);
  if (!o.shard.empty()) return run_shard(o, jobs);

  const std::vector<eval::SceneInput> inputs = resolve_inputs(o);
  const Resolved r = resolve(o, jobs, false);
  const eval::Progress progress = progress_printer(o);
  const eval::EvalResults results = eval::run_evaluation(inputs, r.options, progress);
  if (o.progress || ::isatty(STDERR_FILENO) == 1) std::fprintf(stderr, "\n");
  eval::write_report(o.outdir, results, r.options, r.ctx);
  std::cerr << "eval: " << inputs.size() << " scenes in " << fixed(results.total_seconds, 0)
            << " s -> '" << (std::filesystem::path(o.outdir) / "paper-experiments.md").string()
            << "'\n";
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<EvalCliOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "The paper's experiments on rendered scenes and real data");
  cmd->footer(
      "Renders every scene (default: the 9 outdoor and 9 indoor built-in scenes of scenes/), "
      "runs the flow half on each flight and keeps per frame eps*, the eq. 8 threshold, the "
      "ground truth and appearance patches; then: obstacle detection from eps* (paper Table "
      "II), appearance trained on the first 80% of each scene (Table III), K-fold 1 and K-fold "
      "2 per environment (Table IV: ROC, AUC, NRMSE, entropy), the Naive Bayes error on the "
      "training environment and on the other, the flow's endpoint error against the ground "
      "truth, and on the real ris-downward sequence (--real, default " +
      std::string(kDefaultReal) +
      " when present) divergence against motion capture and the false-positive rate. Writes "
      "OUTDIR/paper-experiments.md (our numbers beside the paper's), OUTDIR/paper-experiments."
      "json and OUTDIR/paper-experiments/*.png, all the same for the same settings however the "
      "run is spread, and the measured times in OUTDIR/paper-experiments-timing.md and .json. "
      "To spread a sweep over processes or machines, run it once per part with --shard I/N "
      "(same settings, any OUTDIR each), then `landsight eval --merge DIR... -o OUTDIR`: the "
      "same report as one run.");
  cmd->add_option("SCENES", o->scenes, "Scene files, folders or built-in names (default: all built-in)");
  add_preset_options(*cmd, o->preset);
  cmd->add_option("--patches", o->patches,
                  "Appearance patches recorded per frame (at least the preset's "
                  "ssl.texton_patches, which the histograms count; more feed the patch sweep "
                  "of the defaults table)")
      ->capture_default_str();
  cmd->add_option("--frames", o->frames, "Frames per scene (0 = the whole flight)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed (render noise, patch positions, RANSAC, K-fold 1 folds)")->capture_default_str();
  cmd->add_option("--kfold", o->kfold, "Folds of K-fold 1 (random, and in blocks of time)")->capture_default_str();
  cmd->add_option("--train-fraction", o->train_fraction, "Training part of a scene (Table III)")
      ->capture_default_str();
  cmd->add_option("--textures", o->textures, "Folder with fetched textures, or 'procedural'")
      ->type_name("DIR|procedural");
  cmd->add_option("--size", o->size, "Image size WxH for every scene")->type_name("WxH");
  cmd->add_option("--real", o->real, "Real sequence folder (frames/, mocap.csv), 'auto' or 'none'")
      ->capture_default_str();
  cmd->add_option("-j,--jobs", o->jobs,
                  "Scenes and appearance folds run in parallel (default: one per core); the "
                  "results do not depend on it")
      ->type_name("N");
  cmd->add_option("--shard", o->shard,
                  "Run part I of N of the sweep (scenes u with u % N = I - 1, the real sequence "
                  "last) and write it as OUTDIR/eval-part-I-of-N.lsev, no report")
      ->type_name("I/N");
  cmd->add_option("--merge", o->merge,
                  "Merge the parts in these folders (every part of one sweep) into the report "
                  "in OUTDIR; the settings come from the parts")
      ->type_name("DIR")
      ->expected(1, -1);
  cmd->add_option("--heights", o->heights,
                  "The height experiment instead of the paper's: every scene flown again with "
                  "its flight's heights times each factor; models trained at 1x judge them "
                  "(eps*, and eps* relative to eq. 8); writes OUTDIR/height-experiments.md and "
                  ".json")
      ->type_name("F,...")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--defaults", o->defaults,
                "The defaults experiment instead of the paper's: each setting of the preset "
                "(corners, appearance patches, textons, patch size, segmentation window and "
                "stride) against its alternatives, quality on unseen scenes and on the built-in "
                "hard scenes against cost; writes OUTDIR/defaults-experiments.md and .json");
  cmd->add_option("-o,--output", o->outdir, "Output folder (created if missing)")
      ->required()
      ->type_name("OUTDIR");
  cmd->add_flag("--progress", o->progress, "Show progress on stderr even when not a terminal");
  cmd->callback([o, cmd, &action] {
    o->jobs_given = cmd->count("--jobs") > 0;
    o->given_settings.clear();
    for (const char* name : kSettingOptions)
      if (cmd->count(name) > 0) o->given_settings.push_back(name);
    action = [o] { return run_eval(*o); };
  });
}

}  // namespace landsight::cli
