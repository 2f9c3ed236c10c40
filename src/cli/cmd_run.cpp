// `landsight run INPUT -o OUTDIR`: the self-supervised loop as it would fly: per frame the phase,
// the roughness from flow or appearance and the landing decision; frames.csv, overlay PNGs of
// some frames, and the learned model.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/overlay.h"
#include "cli/ssl_driver.h"
#include "io/atomic_file.h"
#include "landsight/error.h"
#include "landsight/landing.h"

namespace landsight::cli {
namespace {

struct RunOptions {
  LoopOptions loop;
  std::string model, outdir;
  int overlay_every = 10;
};

constexpr const char* kFramesHeader =
    "frame,phase,flow_valid,eps_star,threshold,eps_hat,entropy,obstacle,samples,landing_x,landing_y,"
    "grid_cell,move_x,move_y\n";

int run_run(const RunOptions& o) {
  if (o.overlay_every < 0) throw Error("--overlay-every " + std::to_string(o.overlay_every) + " must be >= 0");
  std::optional<Model> initial;
  if (!o.model.empty()) initial = load_model(o.model);
  const std::filesystem::path outdir = o.outdir;
  SelfSupervisedLoop loop;
  std::ostringstream csv;
  csv << kFramesHeader;
  // Overlays are encoded as the loop goes and written at the end with everything else, so a
  // failure half-way leaves no output files at all.
  std::vector<std::pair<std::string, std::vector<unsigned char>>> overlays;
  SslParams used;
  const auto keep = [&used](SslParams& p) { used = p; };
  const LoopSummary s = drive_loop(o.loop, loop, std::move(initial), keep, [&](const SslDecision& d, const io::Frame& f) {
    csv << d.frame << ',' << ssl_phase_name(d.phase) << ',' << (d.flow_valid ? 1 : 0) << ','
        << (d.flow_valid ? fixed(d.eps_star, 6) : "") << ',' << fixed(d.threshold, 6) << ','
        << (d.have_model ? fixed(d.eps_hat, 6) : "") << ',' << (d.have_model ? fixed(d.entropy, 6) : "") << ','
        << (d.obstacle ? 1 : 0) << ',' << d.samples << ',';
    if (d.phase == SslPhase::learning && d.safe_run.found()) {
      csv << fixed(d.safe_run.landing[0], 4) << ',' << fixed(d.safe_run.landing[1], 4);
    } else {
      csv << ',';
    }
    csv << ',';
    if (d.grid && !d.grid->no_safe_cell) {
      csv << d.grid->index << ',' << fixed(d.grid->move_x_m, 4) << ',' << fixed(d.grid->move_y_m, 4);
    } else {
      csv << ",,";
    }
    csv << '\n';
    if (o.overlay_every > 0 && f.index % o.overlay_every == 0) {
      std::vector<unsigned char> png;
      if (!cv::imencode(".png", overlay_image(f.grey, f.appearance.view(), f.number, d, loop.model(), used), png)) {
        throw Error("cannot encode the overlay of frame '" + f.name + "' as PNG");
      }
      char name[64];
      std::snprintf(name, sizeof name, "overlay_%06ld.png", f.number);
      overlays.emplace_back(name, std::move(png));
    }
  });

  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec || !std::filesystem::is_directory(outdir)) {
    throw Error("cannot create folder '" + o.outdir + "'" + (ec ? ": " + ec.message() : std::string()));
  }
  for (const auto& [name, bytes] : overlays) {
    io::write_file_atomic(outdir / name,
                          std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }
  if (loop.model()) save_model(*loop.model(), outdir / "model.lsm");
  io::write_file_atomic(outdir / "frames.csv", csv.str());
  std::cerr << "run: " << s.frames << " frames, " << loop.samples() << " samples, final phase "
            << ssl_phase_name(loop.phase()) << (loop.model() ? ", model.lsm written" : ", no model learned")
            << ", " << overlays.size() << " overlays -> '" << o.outdir << "'\n";
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "The self-supervised loop over a flight: phases, roughness, landing");
  cmd->footer(
      "Runs the self-supervised loop over INPUT (learning from flow, switching to appearance "
      "once the model predicts well, back when the entropy stays high). Writes "
      "OUTDIR/frames.csv, one row per frame: frame,phase,flow_valid,eps_star,threshold,eps_hat,"
      "entropy,obstacle,samples,landing_x,landing_y,grid_cell,move_x,move_y. phase = learning | "
      "appearance; eps_star (px/frame) empty when flow_valid = 0; threshold px/frame; eps_hat "
      "and entropy (bits) empty until a model exists; obstacle 0/1 (eps* in learning, eps_hat in "
      "appearance); landing_x/y (m, log positions): middle of the longest safe run, learning "
      "phase only, empty when none; grid_cell (row-major index), move_x/move_y (m, camera axes): "
      "the appearance phase's landing cell, needs the log's height, empty otherwise. Also "
      "OUTDIR/overlay_<frame>.png every --overlay-every frames (grid, chosen cell in green, "
      "eps_hat per cell, phase, obstacle flag) and OUTDIR/model.lsm when a model was learned. "
      "All files are written at the end, each atomically.");
  add_loop_options(*cmd, o->loop);
  cmd->add_option("--model", o->model, "Start in the appearance phase with this model (.lsm)")->type_name("MODEL");
  cmd->add_option("--overlay-every", o->overlay_every, "Overlay PNG of every Nth frame (0 = none)")
      ->capture_default_str();
  cmd->add_option("-o,--output", o->outdir, "Output folder (created if missing)")->required()->type_name("OUTDIR");
  cmd->callback([o, &action] { action = [o] { return run_run(*o); }; });
}

}  // namespace landsight::cli
