// `landsight track IMAGE0 IMAGE1`: pyramidal LK from one image to the next, CSV x0,y0,x1,y1,status.
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "cli/corner_detect.h"
#include "io/image_io.h"
#include "landsight/error.h"
#include "landsight/lk.h"

namespace landsight::cli {
namespace {

struct TrackOptions {
  std::string image0, image1, points;
  int window = 0;
  int levels = 0;
  std::string backend;
  PresetOptions preset;
  std::string output;
  CLI::Option* window_opt = nullptr;
  CLI::Option* levels_opt = nullptr;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.emplace_back(trim(line.substr(start, comma == line.npos ? line.npos : comma - start)));
    if (comma == line.npos) break;
    start = comma + 1;
  }
  return out;
}

// Points CSV: a header naming columns x and y (others, e.g. the score of `corners` output, are
// ignored), then one point per row, in px.
std::vector<Point2f> read_points(const std::string& path) {
  io::require_readable_file(path, "points file");
  std::ifstream in(path);
  std::string line;
  int line_no = 0;
  int xcol = -1, ycol = -1;
  std::size_t columns = 0;
  std::vector<Point2f> points;
  const std::string where = "points file '" + path + "'";
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const auto cells = split(line);
    if (xcol < 0) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c] == "x") xcol = static_cast<int>(c);
        if (cells[c] == "y") ycol = static_cast<int>(c);
      }
      if (xcol < 0 || ycol < 0) {
        throw Error(where + ": line " + std::to_string(line_no) +
                    " must be a header with columns x and y (got '" + std::string(trim(line)) + "')");
      }
      columns = cells.size();
      continue;
    }
    if (cells.size() != columns) {
      throw Error(where + ": line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                  " cells, the header has " + std::to_string(columns));
    }
    float xy[2];
    for (int k = 0; k < 2; ++k) {
      const std::string& cell = cells[static_cast<std::size_t>(k == 0 ? xcol : ycol)];
      const char* name = k == 0 ? "x" : "y";
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (cell.empty() || used != cell.size()) {
        throw Error(where + ": line " + std::to_string(line_no) + ", column '" + name + "': '" + cell +
                    "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw Error(where + ": line " + std::to_string(line_no) + ", column '" + name + "': " + cell +
                    " is not a valid position");
      }
      xy[k] = static_cast<float>(v);
    }
    points.push_back({xy[0], xy[1]});
  }
  if (xcol < 0) throw Error(where + " is empty (expected a header x,y and one point per row)");
  return points;
}

int run_track(const TrackOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  if (o.window_opt->count() > 0) preset.lk.window = o.window;
  if (o.levels_opt->count() > 0) preset.lk.levels = o.levels;
  preset.validate();
  const Backend fast_backend = stage_backend("fast", "", o.backend);
  const Backend lk_backend = stage_backend("lk", "", o.backend);

  const cv::Mat grey0 = io::read_grey_image(o.image0);
  const cv::Mat grey1 = io::read_grey_image(o.image1);
  const GreyView view0 = io::grey_view(grey0), view1 = io::grey_view(grey1);
  if (view0.shape() != view1.shape()) {
    throw Error("images differ in size: '" + o.image0 + "' is " + std::to_string(view0.width) + "x" +
                std::to_string(view0.height) + ", '" + o.image1 + "' is " + std::to_string(view1.width) +
                "x" + std::to_string(view1.height));
  }
  require_min_size(view0.shape(), min_side_for_tracking(preset.lk.window), "image '" + o.image0 + "'",
                   "the tracker needs (FAST border and the LK window)");

  std::vector<Point2f> points;
  if (!o.points.empty()) {
    points = read_points(o.points);
  } else {
    for (const auto& c : detect_corners(view0, preset, fast_backend))
      points.push_back({static_cast<float>(c.x), static_cast<float>(c.y)});
  }
  std::vector<Point2f> tracked(points.size());
  std::vector<std::uint8_t> status(points.size(), 0);
  if (!points.empty()) {
    LkParams lk = preset.lk;
    lk.max_points = std::max(lk.max_points, static_cast<int>(points.size()));
    auto stage = make_lk(lk_backend);
    stage->configure(view0.shape(), lk);
    stage->run(view0, view1, points, tracked, status);
  }
  std::ostringstream csv;
  csv << "x0,y0,x1,y1,status\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    csv << fixed(points[i].x, 4) << ',' << fixed(points[i].y, 4) << ',' << fixed(tracked[i].x, 4) << ','
        << fixed(tracked[i].y, 4) << ',' << static_cast<int>(status[i]) << '\n';
  }
  emit(o.output, csv.str());
  return 0;
}

}  // namespace

void add_track_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<TrackOptions>();
  CLI::App* cmd = app.add_subcommand(
      "track", "Track points from IMAGE0 to IMAGE1 (pyramidal Lucas-Kanade)");
  cmd->footer(
      "Track points from IMAGE0 to IMAGE1 with pyramidal Lucas-Kanade. Points from --points "
      "(CSV with columns x,y in px; the output of 'corners' works), else the selected FAST "
      "corners of IMAGE0 per the preset. CSV on stdout (or -o FILE): x0,y0,x1,y1,status "
      "(px; status 1 = tracked, 0 = lost; x1,y1 meaningless when lost).");
  cmd->add_option("IMAGE0", o->image0, "First image (8-bit grey)")->required();
  cmd->add_option("IMAGE1", o->image1, "Second image, the same size")->required();
  cmd->add_option("--points", o->points, "CSV of points to track (header x,y)")->type_name("CSV");
  o->window_opt = cmd->add_option("--window", o->window,
                                  "LK window side in px, odd, 3..101 (default: preset lk.window, 21)");
  o->levels_opt = cmd->add_option("--levels", o->levels,
                                  "Pyramid levels above the base, 0..8 (default: preset lk.levels, 3)");
  cmd->add_option("--backend", o->backend,
                  backend_option_help("the fast and lk stages"));
  add_preset_options(*cmd, o->preset);
  add_output_option(*cmd, o->output);
  cmd->callback([o, &action] { action = [o] { return run_track(*o); }; });
}

}  // namespace landsight::cli
