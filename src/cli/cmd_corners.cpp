// `landsight corners IMAGE`: FAST-9 corners (and the selection) of one image as CSV x,y,score.
#include <memory>
#include <sstream>
#include <string>

#include "cli/cli_common.h"
#include "cli/corner_detect.h"
#include "io/image_io.h"

namespace landsight::cli {
namespace {

struct CornersOptions {
  std::string image;
  int threshold = 0;
  bool nonmax = true;
  int max_corners = 0;
  double min_distance = 0;
  std::string backend;
  PresetOptions preset;
  std::string output;
  CLI::Option* threshold_opt = nullptr;
  CLI::Option* nonmax_opt = nullptr;
  CLI::Option* max_corners_opt = nullptr;
  CLI::Option* min_distance_opt = nullptr;
};

int run_corners(const CornersOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  // Explicit flags win over the preset and --set.
  if (o.threshold_opt->count() > 0) preset.fast.threshold = o.threshold;
  if (o.nonmax_opt->count() > 0) preset.fast.nonmax = o.nonmax;
  if (o.max_corners_opt->count() > 0) preset.select.max_corners = o.max_corners;
  if (o.min_distance_opt->count() > 0) preset.select.min_distance = o.min_distance;
  preset.validate();
  const Backend backend = command_backend("fast", o.backend);

  const cv::Mat grey = io::read_grey_image(o.image);
  const GreyView view = io::grey_view(grey);
  require_min_size(view.shape(), 7, "image '" + o.image + "'", "FAST needs (3 px border on each side)");

  const auto corners = detect_corners(view, preset, backend);
  std::ostringstream csv;
  csv << "x,y,score\n";
  for (const auto& c : corners) csv << c.x << ',' << c.y << ',' << c.score << '\n';
  emit(o.output, csv.str());
  return 0;
}

}  // namespace

void add_corners_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<CornersOptions>();
  CLI::App* cmd = app.add_subcommand(
      "corners", "FAST-9 corners of one image as CSV x,y,score");
  cmd->footer(
      "FAST-9 corners of one image, then the selection (strongest first, at least min-distance "
      "apart, at most max-corners, shared out over the preset's select.grid_cols x "
      "select.grid_rows cells). CSV on stdout (or -o FILE): header x,y,score, one corner per "
      "row sorted by y then x; x, y in px, score = OpenCV's FAST response. Defaults come from "
      "the preset (paper: threshold 20, nonmax on, 25 corners, 10 px, 5x5 cells; "
      "--set select.grid_cols=1 --set select.grid_rows=1 for the plain ranking). --max-corners 0 "
      "--min-distance 0 lists every FAST corner.");
  cmd->add_option("IMAGE", o->image, "Image file (read as 8-bit grey)")->required();
  o->threshold_opt = cmd->add_option("--threshold", o->threshold,
                                     "FAST intensity threshold, 1..254 (default: preset fast.threshold, 20)");
  o->nonmax_opt = cmd->add_flag("--nonmax,!--no-nonmax", o->nonmax,
                                "3x3 non-maximum suppression on the score on/off (default: preset fast.nonmax, on)");
  o->max_corners_opt = cmd->add_option("--max-corners", o->max_corners,
                                       "Keep at most N corners, 0 = no limit (default: preset select.max_corners, 25)");
  o->min_distance_opt = cmd->add_option("--min-distance", o->min_distance,
                                        "Minimum distance between kept corners in px, 0 = none (default: preset "
                                        "select.min_distance, 10)");
  cmd->add_option("--backend", o->backend,
                  backend_option_help("the fast stage"));
  add_preset_options(*cmd, o->preset);
  add_output_option(*cmd, o->output);
  cmd->callback([o, &action] { action = [o] { return run_corners(*o); }; });
}

}  // namespace landsight::cli
