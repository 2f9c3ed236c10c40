// `landsight train INPUT -o MODEL`: learns a model with the self-supervised loop over a whole
// flight (learning phase throughout), then trains on every sample collected.
#include <iostream>
#include <limits>
#include <memory>
#include <string>

#include "cli/ssl_driver.h"
#include "landsight/error.h"

namespace landsight::cli {
namespace {

struct TrainOptions {
  LoopOptions loop;
  std::string output;
};

int run_train(const TrainOptions& o) {
  if (o.output.empty()) throw Error("train: -o MODEL is required");
  SelfSupervisedLoop loop;
  // Stay in the learning phase over the whole input: no held-out NRMSE passes a bound this
  // small, so every frame adds a sample and train_now() at the end sees them all.
  const auto keep_learning = [](SslParams& p) { p.max_nrmse = std::numeric_limits<double>::min(); };
  const LoopSummary s = drive_loop(o.loop, loop, std::nullopt, keep_learning, [](const SslDecision&, const io::Frame&) {});
  Model model = loop.train_now();
  model.params.source = "landsight train " + o.loop.input;
  save_model(model, o.output);
  std::cerr << "train: " << s.frames << " frames, " << loop.samples() << " samples, held-out NRMSE "
            << fixed(loop.last_holdout_nrmse(), 4) << ", classifier " << (model.naive_bayes ? "yes" : "no")
            << ", threshold " << (model.params.roughness_threshold ? fixed(*model.params.roughness_threshold, 4) : "-")
            << " px/frame (eps*), appearance threshold "
            << (model.params.appearance_threshold ? fixed(*model.params.appearance_threshold, 4) : "-")
            << " (eps-hat) -> '" << o.output << "'\n";
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Learn an appearance model from a flight (self-supervised)");
  cmd->footer(
      "Runs the self-supervised loop over every frame of INPUT in the learning phase: flow "
      "roughness eps* per frame, a texton dictionary from the first frames (preset [ssl]: "
      "dictionary_frames, patch_budget, ...), then one sample (histogram of ssl.texton_patches "
      "patches, eps*) per frame with valid flow and enough speed. At the end the regression and "
      "the Naive Bayes are trained on all samples (needs at least ssl.min_samples, and samples "
      "above and below the threshold), with ssl.calibrate_threshold the obstacle threshold on "
      "eps-hat is chosen on them (their fitted eps-hat flags as many of them as eps* > threshold "
      "does), and the model is written to MODEL atomically. Summary on stderr: frames, samples, held-out NRMSE "
      "(the last ssl.holdout_fraction of the samples), classifier, threshold (eps*), appearance "
      "threshold (eps-hat).");
  add_loop_options(*cmd, o->loop);
  cmd->add_option("-o,--output", o->output, "Model file to write (.lsm)")->required()->type_name("MODEL");
  cmd->callback([o, &action] { action = [o] { return run_train(*o); }; });
}

}  // namespace landsight::cli
