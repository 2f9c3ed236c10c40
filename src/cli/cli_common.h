// Pieces shared by the `landsight` subcommands: the common options (--preset, --set, --backend,
// -o), resolving them, and writing the output (atomically to a file, or to stdout).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/preset_file.h"
#include "landsight/backend.h"
#include "landsight/image.h"

namespace landsight::cli {

// What a subcommand does once the command line is parsed; returns the exit code.
using Action = std::function<int()>;

// Registration functions, one per cmd_*.cpp. Each adds its subcommand to `app` and sets
// `action` when that subcommand is the one given.
void add_backends_command(CLI::App& app, Action& action);
void add_corners_command(CLI::App& app, Action& action);
void add_track_command(CLI::App& app, Action& action);
void add_flow_command(CLI::App& app, Action& action);
void add_sample_command(CLI::App& app, Action& action);
void add_train_command(CLI::App& app, Action& action);
void add_predict_command(CLI::App& app, Action& action);
void add_segment_command(CLI::App& app, Action& action);
void add_run_command(CLI::App& app, Action& action);
void add_model_command(CLI::App& app, Action& action);
void add_synth_command(CLI::App& app, Action& action);
void add_eval_command(CLI::App& app, Action& action);
void add_demo_command(CLI::App& app, Action& action);

struct PresetOptions {
  std::string preset = io::kDefaultPreset;
  std::vector<std::string> sets;
};
// --preset NAME|FILE and --set section.key=value (repeatable).
void add_preset_options(CLI::App& cmd, PresetOptions& opts);
// The preset with every --set applied, not yet validated (the caller may apply its own flags
// first, then call validate()).
io::Preset resolve_preset(const PresetOptions& opts);

// The backend of a single-stage command: `flag` ("auto" or a backend name) when given, else
// LANDSIGHT_BACKEND, else the build default (auto unless configured otherwise); auto resolves
// to the fastest port of `stage` here.
Backend command_backend(std::string_view stage, const std::string& flag);

// The backend of one stage of a multi-stage command. `stage_flag` (e.g. --lk-backend) when
// given: that backend (auto: the stage's fastest port), and a stage without a port for a named
// one is an error (make_<stage> says so). Else --backend (`all_flag`), LANDSIGHT_BACKEND or the
// build default: auto gives each stage its fastest port; a named backend is used where the stage
// has a port for it, the scalar reference where it has none yet, said once on stderr ("fit: no
// avx2 port yet, runs scalar"); a backend that is not compiled in or not usable here is an
// error either way.
Backend stage_backend(std::string_view stage, const std::string& stage_flag, const std::string& all_flag);

// The help text of a --backend option for the stages named in `stages` ("the flow stages").
std::string backend_option_help(const std::string& stages);

// -o FILE: writes `content` atomically, or to stdout when `path` is empty.
void add_output_option(CLI::App& cmd, std::string& path);
void emit(const std::string& path, const std::string& content);

// Throws Error unless the image is at least `min_side` x `min_side` px; `what` names the input.
void require_min_size(Shape shape, int min_side, const std::string& what, const char* why);

// The smallest frame side the tracker can work on with these parameters: FAST needs 7x7
// (its 3-px circle on both sides), and the LK window must fit inside the base image.
int min_side_for_tracking(int lk_window);

// "%.<digits>f" without locale surprises.
std::string fixed(double value, int digits);

}  // namespace landsight::cli
