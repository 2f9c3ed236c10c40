// `landsight segment IMAGE --model MODEL`: the sliding-window roughness map of one image
// (stage `segment`, any backend; auto by default), as a PNG (optionally blended over the input) and CSV.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/appearance_common.h"
#include "cli/cli_common.h"
#include "io/segment_map.h"
#include "landsight/error.h"
#include "landsight/model.h"
#include "landsight/segment.h"

namespace landsight::cli {
namespace {

struct SegmentOptions {
  std::string image, model, mode, output, csv, backend;
  int window = 0, stride = 0, patches = 0;
  std::uint64_t seed = 1;
  bool overlay = false;
  double threshold = 0;
  CLI::Option *window_opt = nullptr, *stride_opt = nullptr, *patches_opt = nullptr, *seed_opt = nullptr,
              *threshold_opt = nullptr;
  RawInputOptions raw;
  PresetOptions preset;
};

// Overlay weight of the map over the input: enough of the input shows through to see what
// each light region covers.
constexpr double kOverlayAlpha = 0.55;

int run_segment(const SegmentOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  SegmentParams params = preset.segment;
  if (!o.mode.empty()) params.mode = parse_segment_mode(o.mode);
  if (o.window_opt->count() > 0) params.window = o.window;
  if (o.stride_opt->count() > 0) params.stride = o.stride;
  if (o.patches_opt->count() > 0) params.patches = o.patches;
  if (o.seed_opt->count() > 0) params.seed = o.seed;
  params.validate();
  const io::RawInput raw = resolve_raw_input(o.raw);
  const Model model = load_model(o.model);
  const io::Still still = io::read_still(o.image, model.params.format, raw);
  const ImageView image = still.appearance.view();
  const Shape shape{image.width, image.height};
  if (params.window < model.dictionary.patch_size) {
    throw Error("--window " + std::to_string(params.window) + " is smaller than the model's " +
                std::to_string(model.dictionary.patch_size) + " px patch");
  }
  require_min_size(shape, params.window, "image '" + o.image + "'", "segment window");

  auto stage = make_segment(command_backend("segment", o.backend));
  stage->configure(shape, model.dictionary, model.regression, params);
  const SegmentGrid grid = stage->grid();
  std::vector<float> map(static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols));
  stage->run(image, map);

  const io::SegmentMapGeometry geometry{shape, grid, params.window, params.stride};
  io::SegmentMapRender render;
  std::optional<double> threshold;
  if (o.threshold_opt->count() > 0) {
    threshold = o.threshold;
  } else {
    threshold = obstacle_threshold(model);
  }
  if (threshold && *threshold > 0 && std::isfinite(*threshold)) {
    render.low = 0.0;
    render.high = 2.0 * *threshold;
  }  // else low = high = 0: the map's own min..max
  render.alpha = o.overlay ? kOverlayAlpha : 1.0;
  // Everything is computed before anything is written: a failure leaves no output at all.
  const std::string csv = io::segment_map_csv(map, geometry);
  if (!o.output.empty()) {
    const cv::Mat png = io::render_segment_map(map, geometry, render, o.overlay ? still.display : cv::Mat());
    io::write_png_atomic(o.output, png);
  }
  if (!o.csv.empty()) {
    emit(o.csv, csv);
  } else if (o.output.empty()) {
    emit("", csv);
  }
  const auto [lo, hi] = std::minmax_element(map.begin(), map.end());
  std::cerr << "segment: " << grid.rows << "x" << grid.cols << " windows of " << params.window << " px every "
            << params.stride << " px (" << segment_mode_name(params.mode) << "), eps_hat " << fixed(*lo, 4)
            << ".." << fixed(*hi, 4) << "\n";
  return 0;
}

}  // namespace

void add_segment_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SegmentOptions>();
  CLI::App* cmd = app.add_subcommand("segment", "Sliding-window roughness map of one image from a model");
  cmd->footer(
      "Moves a window over IMAGE with a stride; per window a texton histogram and its eps_hat "
      "(mode exact: every patch position, sampled: --patches random ones, window w drawing from "
      "seed + w). -o writes the map as a PNG of the input's size (light = high eps_hat = "
      "obstacle, dark = safe; range 0..2*threshold, the threshold from --threshold or the model, "
      "else the map's own min..max), --overlay blends it over the input. --csv writes "
      "row,col,x,y,eps_hat per window (x, y: window centre in px); with neither -o nor --csv "
      "the CSV goes to stdout. Defaults of window, stride, patches, mode, seed: the preset's "
      "[segment] (paper: 50 px, 4 px, 50, exact, 1).");
  cmd->add_option("IMAGE", o->image, "Image file, or a raw UYVY frame (*.uyvy or --pixel-format uyvy, with --size)")
      ->required();
  cmd->add_option("--model", o->model, "Model file (.lsm)")->required();
  cmd->add_option("--mode", o->mode, "sampled | exact (default: preset segment.mode)");
  cmd->add_option("--backend", o->backend,
                  backend_option_help("the segment stage (every backend gives the same map)"));
  o->window_opt = cmd->add_option("--window", o->window, "Window side in px (default: preset segment.window)");
  o->stride_opt = cmd->add_option("--stride", o->stride, "Window step in px (default: preset segment.stride)");
  o->patches_opt = cmd->add_option("--patches", o->patches, "Patches per window, sampled mode (default: preset segment.patches)");
  o->seed_opt = cmd->add_option("--seed", o->seed, "Seed of the sampled mode (default: preset segment.seed)");
  o->threshold_opt = cmd->add_option("--threshold", o->threshold, "Roughness threshold for the colour range (eps_hat units)");
  cmd->add_option("-o,--output", o->output, "Write the map as PNG (atomically)")->type_name("MAP.png");
  cmd->add_flag("--overlay", o->overlay, "Blend the map over the input image in the PNG");
  cmd->add_option("--csv", o->csv, "Write the map as CSV (atomically)")->type_name("FILE");
  add_raw_input_options(*cmd, o->raw);
  add_preset_options(*cmd, o->preset);
  cmd->callback([o, &action] { action = [o] { return run_segment(*o); }; });
}

}  // namespace landsight::cli
