// `landsight flow INPUT`: the flow pipeline (FAST -> selection -> LK -> de-rotation -> fit) over
// every consecutive frame pair of a sequence; one CSV row per pair.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli/appearance_common.h"
#include "cli/cli_common.h"
#include "io/flight_log.h"
#include "io/image_io.h"
#include "io/sequence.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"

namespace landsight::cli {
namespace {

struct FlowOptions {
  std::string input, log, backend, fast_backend, lk_backend, fit_backend, output;
  double fps = 0;
  std::uint64_t seed = 1;
  bool progress = false;
  bool dt_from_fps = false;
  PresetOptions preset;
  RawInputOptions raw;
  CLI::Option* fps_opt = nullptr;
};

int run_flow(const FlowOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  if (o.fps_opt->count() > 0) preset.fps = o.fps;
  preset.validate();
  const double fps = preset.fps;

  FlowConfig config = io::flow_config(preset);
  config.fast_backend = stage_backend("fast", o.fast_backend, o.backend);
  config.lk_backend = stage_backend("lk", o.lk_backend, o.backend);
  config.fit_backend = stage_backend("fit", o.fit_backend, o.backend);
  config.seed = o.seed;

  std::optional<io::FlightLog> log;
  if (!o.log.empty()) log = io::FlightLog::read(o.log);

  io::Sequence seq = io::Sequence::open(o.input, resolve_raw_input(o.raw));
  const std::optional<int> count = seq.frame_count();
  io::Frame prev, next;
  if (!seq.next(prev)) throw Error("sequence '" + o.input + "' has no frames");
  const Shape shape{prev.grey.cols, prev.grey.rows};
  require_min_size(shape, min_side_for_tracking(preset.lk.window), "frame '" + prev.name + "'",
                   "the flow pipeline needs (FAST border and the LK window)");
  // Enough capacity for every selected corner (0 = unlimited: every pixel could be one).
  const int capacity = preset.select.max_corners > 0 ? preset.select.max_corners : shape.width * shape.height;
  config.lk.max_points = std::max(config.lk.max_points, capacity);
  config.fit.max_points = std::max(config.fit.max_points, capacity);
  config.camera = preset.camera.resolved(shape.width, shape.height);

  FlowPipeline pipeline;
  pipeline.configure(shape, config);

  const bool show_progress = o.progress || ::isatty(STDERR_FILENO) == 1;
  const int pairs_total = count ? *count - 1 : -1;
  std::ostringstream csv;
  for (std::size_t c = 0; c < kFlowColumns.size(); ++c) csv << (c > 0 ? "," : "") << kFlowColumns[c];
  csv << '\n';
  int pairs = 0;
  while (seq.next(next)) {
    const io::LogEntry* e0 = log ? log->find(prev.index, prev.number, fps) : nullptr;
    const io::LogEntry* e1 = log ? log->find(next.index, next.number, fps) : nullptr;
    double dt = 1.0 / fps;
    if (!o.dt_from_fps && e0 != nullptr && e1 != nullptr && e0->time && e1->time) {
      dt = *e1->time - *e0->time;
      if (!(dt > 0)) {
        throw Error("log '" + o.log + "': times of frames " + std::to_string(prev.number) + " and " +
                    std::to_string(next.number) + " (lines " + std::to_string(e0->line) + " and " +
                    std::to_string(e1->line) + ") do not increase");
      }
    }
    const FramePairFlow r = pipeline.process(io::grey_view(prev.grey), io::grey_view(next.grey), dt,
                                             io::interval_gyro(e0, e1), static_cast<std::uint64_t>(prev.index));
    const FlowRow row = flow_row(r);
    csv << prev.number << ',' << row.corners << ',' << row.tracked << ',' << row.inliers_u << ','
        << row.inliers_v << ',' << fixed(row.eps_u, 6) << ',' << fixed(row.eps_v, 6) << ','
        << fixed(row.eps, 6) << ',' << fixed(row.div, 6) << ',' << (row.valid ? 1 : 0) << '\n';
    ++pairs;
    if (show_progress) {
      if (pairs_total > 0) {
        std::fprintf(stderr, "\rframe %d/%d", pairs, pairs_total);
      } else {
        std::fprintf(stderr, "\rframe %d", pairs);
      }
      std::fflush(stderr);
    }
    prev = std::move(next);
    next = io::Frame{};
  }
  if (show_progress && pairs > 0) std::fprintf(stderr, "\n");
  if (pairs == 0) throw Error("sequence '" + o.input + "' has one frame; flow needs at least two");
  emit(o.output, csv.str());
  return 0;
}

}  // namespace

void add_flow_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<FlowOptions>();
  CLI::App* cmd = app.add_subcommand(
      "flow", "Surface roughness eps* and divergence for every frame pair of a sequence");
  cmd->footer(
      "Runs the flow pipeline over every consecutive frame pair of INPUT (a folder of images "
      "sorted by name, or a video). CSV on stdout (or -o FILE), one row per pair: "
      "frame,corners,tracked,inliers_u,inliers_v,eps_u,eps_v,eps,div,valid. frame = number of "
      "the pair's first frame (digits of its file name, or its index); eps* in px per frame "
      "(eps = eps_u + eps_v); div = V_z/h in 1/s (positive when descending); valid 0 when the "
      "fit failed (then all numbers are 0). The frame interval comes from the log's times when "
      "both frames have a row, else 1/fps; gyro rates from the log de-rotate the flow.");
  cmd->add_option("INPUT", o->input, "Folder of frames (png, jpg, jpeg, bmp, pgm, ppm, tif, tiff, or raw *.uyvy with --size) or a video file")
      ->required();
  cmd->add_option("--log", o->log,
                  "Flight log CSV with a header: time (s), gyro_x/y/z (rad/s, camera axes), height (m), "
                  "vx/vy/vz (m/s), frame, x/y/z (m); matched by frame, else time, else row")
      ->type_name("CSV");
  o->fps_opt = cmd->add_option("--fps", o->fps, "Frame rate in frames/s (default: preset camera.fps, 60)");
  cmd->add_option("--backend", o->backend,
                  backend_option_help("all three stages (a stage without a port to a named backend runs scalar, and says so)"));
  cmd->add_option("--fast-backend", o->fast_backend, "Backend of the fast stage (overrides --backend)");
  cmd->add_option("--lk-backend", o->lk_backend, "Backend of the lk stage (overrides --backend)");
  cmd->add_option("--fit-backend", o->fit_backend, "Backend of the fit stage (overrides --backend)");
  cmd->add_option("--seed", o->seed, "RANSAC seed; the pair starting at frame index i uses seed + i")
      ->capture_default_str();
  cmd->add_flag("--dt-from-fps", o->dt_from_fps,
                "Use 1/fps as the frame interval even when the log has times (for logs whose "
                "times jitter more than the camera's clock)");
  cmd->add_flag("--progress", o->progress,
                "Show 'frame i/N' on stderr even when stderr is not a terminal");
  add_raw_input_options(*cmd, o->raw);
  add_preset_options(*cmd, o->preset);
  add_output_option(*cmd, o->output);
  cmd->callback([o, &action] { action = [o] { return run_flow(*o); }; });
}

}  // namespace landsight::cli
