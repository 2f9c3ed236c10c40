// `landsight eval -o OUTDIR`: the paper's experiments on the rendered scenes and the real
// sequence, reported beside the paper's numbers (src/eval/).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "cli/cli_common.h"
#include "cli/synth_common.h"
#include "eval/experiments.h"
#include "eval/report.h"
#include "io/sequence.h"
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
  int threads = 0;
  bool progress = false;
};

std::string command_line(const EvalCliOptions& o) {
  std::ostringstream s;
  s << "landsight eval";
  for (const std::string& sc : o.scenes) s << " " << sc;
  if (o.preset.preset != "paper") s << " --preset " << o.preset.preset;
  for (const std::string& set : o.preset.sets) s << " --set " << set;
  if (o.patches != 1000) s << " --patches " << o.patches;
  if (o.frames != 0) s << " --frames " << o.frames;
  if (o.seed != 1) s << " --seed " << o.seed;
  if (o.kfold != 9) s << " --kfold " << o.kfold;
  if (o.train_fraction != 0.8) s << " --train-fraction " << o.train_fraction;
  if (!o.textures.empty()) s << " --textures " << o.textures;
  if (!o.size.empty()) s << " --size " << o.size;
  if (o.real != "auto") s << " --real " << o.real;
  s << " -o " << o.outdir;
  return s.str();
}

int run_eval(const EvalCliOptions& o) {
  require(o.patches >= 1, "--patches " + std::to_string(o.patches) + " must be >= 1");
  require(o.frames >= 0, "--frames must be >= 0");
  require(o.seed >= 1, "--seed must be >= 1");
  require(o.threads >= 0, "--threads must be >= 0");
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
  if (!o.size.empty()) {
    const Shape shape = io::parse_frame_size(o.size, "--size");
    for (eval::SceneInput& in : inputs) synth::resize_scene(in.scene, shape);
  }

  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  eval::EvalOptions options;
  options.record.preset = preset;
  options.record.appearance_patches = o.patches;
  options.record.frames = o.frames;
  options.record.seed = static_cast<std::uint64_t>(o.seed);
  const SslParams ssl = preset.ssl_params();
  options.appearance.dictionary = ssl.dictionary;
  options.appearance.regression = ssl.regression;
  options.appearance.naive_bayes = ssl.naive_bayes;
  options.textures = resolve_texture_search(o.textures);
  options.kfold = o.kfold;
  options.kfold_seed = static_cast<std::uint64_t>(o.seed);
  options.train_fraction = o.train_fraction;
  options.threads = o.threads > 0 ? o.threads
                                  : std::max(1u, std::thread::hardware_concurrency());
  if (o.real == "auto") {
    if (std::filesystem::is_directory(kDefaultReal)) options.real.folder = kDefaultReal;
  } else if (o.real != "none") {
    require(std::filesystem::is_directory(o.real), "--real '" + o.real + "' is not a folder");
    options.real.folder = o.real;
  }

  const bool show = o.progress || ::isatty(STDERR_FILENO) == 1;
  const auto progress = [&](const std::string& what, int done, int total) {
    if (show) std::fprintf(stderr, "\reval: %-22s %d/%d   ", what.c_str(), done, total);
  };
  const eval::EvalResults results = eval::run_evaluation(inputs, options, progress);
  if (show) std::fprintf(stderr, "\n");

  eval::ReportContext ctx;
  ctx.command = command_line(o);
  ctx.preset = o.preset.preset;
  ctx.seed = static_cast<std::uint64_t>(o.seed);
  ctx.appearance_patches = o.patches;
  ctx.kfold = o.kfold;
  ctx.train_fraction = o.train_fraction;
  eval::write_report(o.outdir, results, options, ctx);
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
      "json and OUTDIR/paper-experiments/*.png.");
  cmd->add_option("SCENES", o->scenes, "Scene files, folders or built-in names (default: all built-in)");
  add_preset_options(*cmd, o->preset);
  cmd->add_option("--patches", o->patches, "Appearance patches per frame for the histograms")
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
  cmd->add_option("--threads", o->threads, "Scenes rendered in parallel (0 = one per core)")
      ->capture_default_str();
  cmd->add_option("-o,--output", o->outdir, "Output folder (created if missing)")
      ->required()
      ->type_name("OUTDIR");
  cmd->add_flag("--progress", o->progress, "Show progress on stderr even when not a terminal");
  cmd->callback([o, &action] { action = [o] { return run_eval(*o); }; });
}

}  // namespace landsight::cli
