// Driving SelfSupervisedLoop over a sequence for `landsight train` and `landsight run`: the
// shared options (input, log, preset, fps, raw input, backend, progress) and the frame loop.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/appearance_common.h"
#include "cli/cli_common.h"
#include "io/sequence.h"
#include "landsight/model.h"
#include "landsight/ssl_loop.h"

namespace landsight::cli {

struct LoopOptions {
  std::string input, log, backend;
  double fps = 0;
  bool progress = false;
  bool dt_from_fps = false;
  RawInputOptions raw;
  PresetOptions preset;
  CLI::Option* fps_opt = nullptr;
};
void add_loop_options(CLI::App& cmd, LoopOptions& opts);

struct LoopSummary {
  int frames = 0;
  Shape shape;
};

// Runs the loop over every frame of o.input. `adjust` may change the params after the preset is
// resolved (train keeps the loop in the learning phase); `initial` starts it with a model (its
// pixel format then decides the appearance format). `on_frame` sees every decision with its frame.
LoopSummary drive_loop(const LoopOptions& o, SelfSupervisedLoop& loop, std::optional<Model> initial,
                       const std::function<void(SslParams&)>& adjust,
                       const std::function<void(const SslDecision&, const io::Frame&)>& on_frame);

}  // namespace landsight::cli
