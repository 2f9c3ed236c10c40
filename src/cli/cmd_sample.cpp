// `landsight sample OUTDIR`: renders the built-in sample flight (frames + log) into OUTDIR.
#include <iostream>
#include <memory>
#include <regex>
#include <string>

#include "cli/cli_common.h"
#include "io/sample_sequence.h"
#include "landsight/error.h"

namespace landsight::cli {
namespace {

struct SampleOptions {
  std::string outdir;
  int frames = 120;
  std::string size = "320x240";
  std::string format = "png";
  std::uint64_t seed = 1;
  PresetOptions preset;
};

int run_sample(const SampleOptions& o) {
  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  static const std::regex kSize(R"(^\s*(\d{1,5})\s*[xX]\s*(\d{1,5})\s*$)");
  std::smatch m;
  if (!std::regex_match(o.size, m, kSize)) {
    throw Error("--size '" + o.size + "' is invalid: expected WIDTHxHEIGHT in px, e.g. 320x240");
  }
  io::SampleFlightParams p;
  p.frames = o.frames;
  p.width = std::stoi(m[1].str());
  p.height = std::stoi(m[2].str());
  p.seed = o.seed;
  p.camera = preset.camera;
  p.fps = preset.fps;
  if (o.format == "png") {
    p.frame_format = io::SampleFrameFormat::png;
  } else if (o.format == "pgm") {
    p.frame_format = io::SampleFrameFormat::pgm;
  } else if (o.format == "uyvy") {
    p.frame_format = io::SampleFrameFormat::uyvy;
  } else {
    throw Error("--format '" + o.format + "' is invalid: png, pgm or uyvy");
  }
  io::write_sample_flight(o.outdir, p);
  std::cerr << "wrote " << p.frames << " " << o.format << " frames (" << p.width << "x" << p.height << ") to '"
            << o.outdir << "/frames' and the log to '" << o.outdir << "/log.csv'\n";
  return 0;
}

}  // namespace

void add_sample_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SampleOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sample", "Render the built-in sample flight (frames + flight log)");
  cmd->footer(
      "Renders the built-in sample flight: a procedural ground texture seen by a downward camera "
      "(the preset's fx, fy, fps) flying at 0.4 m/s, 0.15 m/s laterally from 2 m height while "
      "its vertical speed swings once through -0.6..+0.3 m/s. Writes OUTDIR/frames/00000.png... (--format) "
      "and OUTDIR/log.csv (time s, gyro_x/y/z rad/s = 0, height m, vx/vy/vz m/s, frame, x/y/z m).");
  cmd->add_option("OUTDIR", o->outdir, "Output folder (created if missing)")->required();
  cmd->add_option("--frames", o->frames, "Number of frames, 2..100000")->capture_default_str();
  cmd->add_option("--size", o->size, "Frame size WIDTHxHEIGHT in px")->capture_default_str();
  cmd->add_option("--format", o->format,
                  "Frame files: png, pgm (binary P5) or uyvy (raw UYVY: luma = the frame, chroma 128; "
                  "read them back with --size WxH)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Texture seed (the same seed gives the same frames)")->capture_default_str();
  add_preset_options(*cmd, o->preset);
  cmd->callback([o, &action] { action = [o] { return run_sample(*o); }; });
}

}  // namespace landsight::cli
