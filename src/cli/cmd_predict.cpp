// `landsight predict IMAGE --model MODEL`: appearance-based roughness of one still image (the
// hovering case: no motion needed), optionally per grid cell with the landing choice.
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/appearance_common.h"
#include "cli/cli_common.h"
#include "landsight/error.h"
#include "landsight/judge.h"
#include "landsight/landing.h"
#include "landsight/model.h"
#include "landsight/naive_bayes.h"

namespace landsight::cli {
namespace {

struct PredictOptions {
  std::string image, model, patches, grid, backend;
  bool json = false;
  std::uint64_t seed = 1;
  double threshold = 0, height = 0;
  CLI::Option* threshold_opt = nullptr;
  CLI::Option* height_opt = nullptr;
  RawInputOptions raw;
  PresetOptions preset;
};

// --patches: "" -> the model's way (unset); "all" -> every position; a number >= 1 -> K.
struct PatchChoice {
  std::optional<int> k;
  bool every = false;
};
PatchChoice parse_patches(const std::string& text) {
  if (text.empty()) return {};
  if (text == "all") return {std::nullopt, true};
  std::size_t used = 0;
  long k = 0;
  try {
    k = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || k < 1 || k > 100000000) {
    throw Error("--patches '" + text + "' is invalid: a number of patches >= 1, or 'all'");
  }
  return {static_cast<int>(k), false};
}

std::pair<int, int> parse_grid(const std::string& text) {
  try {
    const Shape s = io::parse_frame_size(text, "--grid");
    return {s.width, s.height};  // "RxC": rows first
  } catch (const Error&) {
    throw Error("--grid '" + text + "' is invalid: expected ROWSxCOLS, e.g. 3x3");
  }
}

int run_predict(const PredictOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  io::RawInput raw = resolve_raw_input(o.raw);
  const Model model = load_model(o.model);
  const io::Still still = io::read_still(o.image, model.params.format, raw);
  const ImageView image = still.appearance.view();
  const Shape shape{image.width, image.height};
  const int p = model.dictionary.patch_size;
  require_min_size(shape, p, "image '" + o.image + "'", "texton patch of the model");
  const PatchChoice patches = parse_patches(o.patches);
  // Every position is labelled by the segment stage, K random ones by the texton stage: the
  // backend is resolved for the stage that runs.
  const bool every = patches.every || (!patches.k && model.params.judge_every_position);
  const Backend backend = command_backend(every ? "segment" : "texton", o.backend);

  std::optional<double> threshold;
  if (o.threshold_opt->count() > 0) {
    if (!std::isfinite(o.threshold)) throw Error("--threshold must be finite");
    threshold = o.threshold;
  } else {
    threshold = obstacle_threshold(model);
  }
  if (o.height_opt->count() > 0 && !(std::isfinite(o.height) && o.height > 0)) {
    throw Error("--height " + number_text(o.height) + " is invalid: must be > 0 m");
  }

  JudgeParams jp;
  jp.patches = patches.k;
  jp.every_position = every;
  jp.seed = o.seed;
  if (!o.grid.empty()) std::tie(jp.grid_rows, jp.grid_cols) = parse_grid(o.grid);
  jp.threshold = threshold;
  if (o.height_opt->count() > 0) jp.height_m = o.height;
  jp.camera = preset.camera;
  jp.ground_scale = preset.ssl.ground_scale;
  jp.neighbour_weight = preset.ssl.grid_neighbour_weight;
  jp.backend = backend;
  jp.segment_backend = backend;
  const FrameJudgement judged = judge_frame(model, image, jp);
  const Judgement& whole = judged.whole;
  const std::optional<GridChoice>& choice = judged.landing;
  const int rows = jp.grid_rows, cols = jp.grid_cols;
  const bool have_height = o.height_opt->count() > 0;

  std::ostringstream out;
  if (o.json) {
    nlohmann::json j;
    j["eps_hat"] = whole.eps_hat;
    j["entropy"] = whole.entropy;
    j["novelty"] = whole.novelty ? nlohmann::json(*whole.novelty) : nlohmann::json(nullptr);
    j["classifier"] = model.naive_bayes.has_value();
    j["threshold"] = threshold ? nlohmann::json(*threshold) : nlohmann::json(nullptr);
    j["obstacle"] = threshold ? nlohmann::json(whole.eps_hat > *threshold) : nlohmann::json(nullptr);
    j["patches"] = whole.patches;
    j["ground_scale"] = judged.ground_scale;
    j["histogram"] = whole.histogram;
    if (choice) {
      nlohmann::json arr = nlohmann::json::array();
      for (const CellJudgement& c : judged.cells) {
        const std::optional<bool>& ob = c.judgement.obstacle;
        arr.push_back({{"row", c.row}, {"col", c.col}, {"eps_hat", c.judgement.eps_hat},
                       {"entropy", c.judgement.entropy},
                       {"novelty", c.judgement.novelty ? nlohmann::json(*c.judgement.novelty) : nlohmann::json(nullptr)},
                       {"obstacle", ob ? nlohmann::json(*ob) : nlohmann::json(nullptr)}});
      }
      j["cells"] = arr;
      nlohmann::json l = {{"row", choice->row},
                          {"col", choice->col},
                          {"index", choice->index},
                          {"eps_hat", choice->value},
                          {"risk", choice->risk},
                          {"safe", threshold ? nlohmann::json(!choice->no_safe_cell) : nlohmann::json(nullptr)},
                          {"offset_x_px", choice->offset_x_px},
                          {"offset_y_px", choice->offset_y_px}};
      if (have_height) {
        l["move_x_m"] = choice->move_x_m;
        l["move_y_m"] = choice->move_y_m;
      }
      j["landing"] = l;
    }
    out << j.dump() << '\n';
  } else {
    out << "eps_hat " << fixed(whole.eps_hat, 6);
    if (threshold) {
      out << " (threshold " << number_text(*threshold) << ": " << (whole.eps_hat > *threshold ? "obstacle" : "safe") << ")\n";
    } else {
      out << " (no threshold in the model: give --threshold to judge obstacles)\n";
    }
    if (model.naive_bayes) {
      out << "entropy " << fixed(whole.entropy, 4) << " bits\n";
    } else {
      out << "entropy 0 (no classifier)\n";
    }
    if (whole.novelty) {
      out << "novelty " << fixed(*whole.novelty, 3) << " (1 = the 95th percentile of held-out training frames; "
          << (*whole.novelty > preset.ssl.max_novelty && preset.ssl.max_novelty > 0 ? "unfamiliar" : "familiar")
          << " at ssl.max_novelty " << number_text(preset.ssl.max_novelty) << ")\n";
    } else {
      out << "novelty unknown (the model has none: trained before format version 2, or imported)\n";
    }
    if (judged.ground_scale != 1.0) {
      out << "ground scale " << fixed(judged.ground_scale, 3) << " (at " << number_text(o.height)
          << " m against the model's reference height " << number_text(*model.params.reference_height_m)
          << " m: judged on the image resampled by it)\n";
    }
    out << "patches " << whole.patches
        << (every ? " (every position; entropy and novelty from " + std::to_string(model.params.patches_per_image) +
                        " random, seed " + std::to_string(o.seed) + ")"
                  : " (random, seed " + std::to_string(o.seed) + ")")
        << ", " << model.dictionary.textons << " textons\n";
    if (choice) {
      out << "grid " << rows << "x" << cols << " eps_hat:\n";
      for (int r = 0; r < rows; ++r) {
        out << " ";
        for (int c = 0; c < cols; ++c) out << ' ' << fixed(judged.cells[static_cast<std::size_t>(r * cols + c)].judgement.eps_hat, 4);
        out << '\n';
      }
      out << "landing cell row " << choice->row << " col " << choice->col << " (eps_hat " << fixed(choice->value, 4) << ")";
      if (threshold && choice->no_safe_cell) out << ": no safe cell";
      if (have_height && !choice->no_safe_cell) {
        out << ", move x " << fixed(choice->move_x_m, 3) << " m, y " << fixed(choice->move_y_m, 3) << " m";
      }
      out << '\n';
    }
  }
  emit("", out.str());
  return 0;
}

}  // namespace

void add_predict_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<PredictOptions>();
  CLI::App* cmd = app.add_subcommand("predict", "Roughness eps-hat of one still image from a model");
  cmd->footer(
      "Texton histogram of IMAGE (K random patches, or every patch position: --patches all, or the "
      "model's way, which a model trained with ssl.judge = \"every_position\", the landsight preset's, "
      "says; the entropy and the novelty then come from the model's K random patches, the histograms "
      "they were learnt on), "
      "eps_hat = f = intercept + sum w_k h_k (h_k or sqrt(h_k): ssl.features), or exp(f) - c for a "
      "model that learnt log(eps* + c) (ssl.target, the landsight preset's), the Naive Bayes entropy (bits, 0 without a classifier), "
      "the novelty (distance of the histogram to the model's training histograms; 1 = the 95th "
      "percentile of held-out training frames, above ssl.max_novelty = unfamiliar: learn again; "
      "unknown / null for a model without one) and obstacle = eps_hat > threshold (--threshold, else the model's appearance threshold, chosen "
      "on its training samples, else its roughness threshold; a model without either, e.g. an "
      "imported on-board model, reports obstacle as unknown / null). "
      "With --grid RxC the same per cell (cell i draws from seed + 1 + i) and the landing cell: "
      "the lowest eps_hat; with --height the move in m that brings the camera over it "
      "(d = offset_px * height / f, f from the preset's camera). With --height and a model that "
      "knows the height it learnt at (its reference height), the image is first resampled by "
      "height / reference height (ssl.ground_scale, on in the landsight preset; not within 10 %), so "
      "that the textons see the ground at the scale they were learnt at. --json prints one object: "
      "eps_hat, entropy, novelty, classifier, threshold, obstacle, patches, ground_scale (1: the "
      "image as it is), histogram, and with --grid "
      "cells [{row, col, eps_hat, entropy, novelty, obstacle}] and landing {row, col, index, eps_hat, "
      "safe, offset_x_px, offset_y_px, move_x_m, move_y_m}.");
  cmd->add_option("IMAGE", o->image, "Image file, or a raw UYVY frame (*.uyvy or --pixel-format uyvy, with --size)")
      ->required();
  cmd->add_option("--model", o->model, "Model file (.lsm, from train or model import-paparazzi)")->required();
  cmd->add_option("--patches", o->patches,
                  "Patches per image (and per cell): a number >= 1, or 'all' (every position, "
                  "stride 1: deterministic); default the model's way (every position or its K)");
  cmd->add_option("--grid", o->grid, "Also judge an ROWSxCOLS grid of cells and choose the landing cell, e.g. 3x3");
  cmd->add_option("--seed", o->seed, "Seed of the random patch positions")->capture_default_str();
  cmd->add_option("--backend", o->backend, backend_option_help("the texton stage (K random patches) or the segment stage (every position); every backend gives the same histogram"));
  o->threshold_opt = cmd->add_option("--threshold", o->threshold,
                                     "Obstacle threshold on eps_hat (the model's units, px per frame "
                                     "for landsight models); default the model's");
  o->height_opt = cmd->add_option("--height", o->height, "Height above the ground in m: adds the metric move to the landing cell, and "
                                  "judges at the model's ground scale (see below)");
  cmd->add_flag("--json", o->json, "Print one JSON object instead of text");
  add_raw_input_options(*cmd, o->raw);
  add_preset_options(*cmd, o->preset);
  cmd->callback([o, &action] { action = [o] { return run_predict(*o); }; });
}

}  // namespace landsight::cli
