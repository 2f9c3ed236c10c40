#include "cli/ssl_driver.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "io/flight_log.h"
#include "io/image_io.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"

namespace landsight::cli {
void add_loop_options(CLI::App& cmd, LoopOptions& o) {
  cmd.add_option("INPUT", o.input,
                 "Folder of frames (image files sorted by name, or raw *.uyvy with --size) or a video file")
      ->required();
  cmd.add_option("--log", o.log,
                 "Flight log CSV (as for `flow`): time s, gyro_x/y/z rad/s, height m, vx/vy/vz m/s, "
                 "frame, x/y/z m; height and speed give the eq. 8 threshold, else ssl.fixed_threshold")
      ->type_name("CSV");
  o.fps_opt = cmd.add_option("--fps", o.fps, "Frame rate in frames/s (default: preset camera.fps, 60)");
  cmd.add_option("--backend", o.backend,
                 backend_option_help("the stages (fast, lk, fit, texton; a stage without a port to a named backend runs scalar, and says so)"));
  cmd.add_flag("--dt-from-fps", o.dt_from_fps, "Use 1/fps as the frame interval even when the log has times");
  cmd.add_flag("--progress", o.progress, "Show the progress line on stderr even when it is not a terminal");
  add_raw_input_options(cmd, o.raw);
  add_preset_options(cmd, o.preset);
}

LoopSummary drive_loop(const LoopOptions& o, SelfSupervisedLoop& loop, std::optional<Model> initial,
                       const std::function<void(SslParams&)>& adjust,
                       const std::function<void(const SslDecision&, const io::Frame&)>& on_frame) {
  io::Preset preset = resolve_preset(o.preset);
  if (o.fps_opt->count() > 0) preset.fps = o.fps;
  preset.validate();
  const double fps = preset.fps;
  SslParams params = preset.ssl_params();
  if (initial) params.dictionary.format = initial->params.format;
  if (adjust) adjust(params);
  params.texton_backend = stage_backend("texton", "", o.backend);
  params.segment_backend = stage_backend("segment", "", o.backend);
  params.validate();

  std::optional<io::FlightLog> log;
  if (!o.log.empty()) log = io::FlightLog::read(o.log);

  io::RawInput raw = resolve_raw_input(o.raw);
  raw.appearance = params.dictionary.format;
  io::Sequence seq = io::Sequence::open(o.input, raw);
  const std::optional<int> count = seq.frame_count();

  io::Frame frame;
  if (!seq.next(frame)) throw Error("sequence '" + o.input + "' has no frames");
  const Shape shape{frame.grey.cols, frame.grey.rows};
  require_min_size(shape, min_side_for_tracking(preset.lk.window), "frame '" + frame.name + "'",
                   "the flow pipeline needs (FAST border and the LK window)");

  FlowConfig config;
  config.fast_backend = stage_backend("fast", "", o.backend);
  config.lk_backend = stage_backend("lk", "", o.backend);
  config.fit_backend = stage_backend("fit", "", o.backend);
  config.fast = preset.fast;
  config.select = preset.select;
  config.lk = preset.lk;
  config.fit = preset.fit;
  const int capacity = preset.select.max_corners > 0 ? preset.select.max_corners : shape.width * shape.height;
  config.lk.max_points = std::max(config.lk.max_points, capacity);
  config.fit.max_points = std::max(config.fit.max_points, capacity);
  config.camera = preset.camera.resolved(shape.width, shape.height);
  loop.configure(shape, config, params, std::move(initial));

  const bool show_progress = o.progress || ::isatty(STDERR_FILENO) == 1;
  const io::LogEntry* previous_entry = nullptr;
  LoopSummary summary;
  summary.shape = shape;
  do {
    const io::LogEntry* entry = log ? log->find(frame.index, frame.number, fps) : nullptr;
    SslFrame in;
    in.grey = io::grey_view(frame.grey);
    in.appearance = frame.appearance.view();
    in.number = frame.number;
    if (frame.index > 0) {
      in.dt = 1.0 / fps;
      if (!o.dt_from_fps && previous_entry != nullptr && entry != nullptr && previous_entry->time && entry->time) {
        in.dt = *entry->time - *previous_entry->time;
        if (!(in.dt > 0)) {
          throw Error("log '" + o.log + "': times at lines " + std::to_string(previous_entry->line) + " and " +
                      std::to_string(entry->line) + " do not increase");
        }
      }
      in.gyro = io::interval_gyro(previous_entry, entry);
    }
    if (entry != nullptr) {
      in.height = entry->height;
      in.speed = entry->horizontal_speed();
      in.position = entry->position;
    }
    const SslDecision d = loop.process(in);
    on_frame(d, frame);
    ++summary.frames;
    if (show_progress) {
      const std::string total = count ? "/" + std::to_string(*count) : std::string();
      std::fprintf(stderr, "\rframe %d%s  %s  samples %d   ", summary.frames, total.c_str(),
                   std::string(ssl_phase_name(d.phase)).c_str(), d.samples);
      std::fflush(stderr);
    }
    previous_entry = entry;
    frame = io::Frame{};
  } while (seq.next(frame));
  if (show_progress) std::fprintf(stderr, "\n");
  return summary;
}

}  // namespace landsight::cli
