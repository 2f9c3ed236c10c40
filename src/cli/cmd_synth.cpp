// `landsight synth SCENE -o OUTDIR`: renders a synthetic flight with its ground truth.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include "cli/cli_common.h"
#include "cli/synth_common.h"
#include "io/sequence.h"
#include "landsight/error.h"
#include "synth/builtin_scenes.h"
#include "synth/flight.h"
#include "synth/texture.h"

namespace landsight::cli {
namespace {

struct SynthOptions {
  std::string scene, outdir, size, textures;
  int frames = 0;
  long seed = -1;
  bool no_truth_flow = false;
  bool progress = false;
};

int run_synth(const SynthOptions& o) {
  require(o.frames >= 0, "--frames " + std::to_string(o.frames) + " must be >= 0");
  std::vector<synth::NamedScene> scenes = synth::resolve_scenes(o.scene);
  require(scenes.size() == 1, "'" + o.scene + "' holds " + std::to_string(scenes.size()) +
                                  " scenes; give one scene file or name");
  synth::NamedScene& named = scenes.front();
  if (!o.size.empty()) synth::resize_scene(named.scene, io::parse_frame_size(o.size, "--size"));
  if (o.seed >= 0) named.scene.seed = static_cast<std::uint64_t>(o.seed);
  const synth::TextureSearch search = resolve_texture_search(o.textures);
  synth::TextureLibrary library(search, named.scene.seed);
  const bool show = o.progress || ::isatty(STDERR_FILENO) == 1;
  const auto progress = [&](int done, int total) {
    if (show) std::fprintf(stderr, "\rsynth: frame %d/%d", done, total);
  };
  const synth::FlightFiles files = synth::write_flight(o.outdir, named.scene, named.text, library,
                                                       o.frames, !o.no_truth_flow, progress);
  if (show) std::fprintf(stderr, "\n");
  for (const auto& [name, source] : library.sources()) {
    if (source.rfind("photo:", 0) != 0) {
      std::cerr << "synth: texture '" << name << "': " << source << "\n";
    }
  }
  std::cerr << "synth: scene '" << named.scene.name << "' -> '" << o.outdir << "' (frames in "
            << files.frames.string() << ", log " << files.log.string() << ", truth "
            << files.truth.string() << ")\n";
  return 0;
}

}  // namespace

synth::TextureSearch resolve_texture_search(const std::string& flag) {
  if (flag == "procedural") {
    synth::TextureSearch s;
    s.procedural_only = true;
    return s;
  }
  synth::TextureSearch s = synth::default_texture_search();
  if (!flag.empty()) {
    require(std::filesystem::is_directory(flag), "--textures '" + flag +
                                                     "' is not a folder (or 'procedural')");
    s.folders.insert(s.folders.begin(), flag);
  }
  return s;
}

void add_synth_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand("synth", "Render a synthetic flight with exact ground truth");
  cmd->footer(
      "Renders SCENE (a scene file, or a built-in scene: demo, meadow-cars, office-tables, ... "
      "see scenes/) by ray casting: a textured ground plane and box/cylinder obstacles seen by "
      "a downward pinhole camera along the scene's trajectory. Writes OUTDIR/frames/NNNNN.png, "
      "OUTDIR/log.csv (time,gyro_x,gyro_y,gyro_z,height,vx,vy,vz,frame,x,y,z,roll,pitch,yaw: "
      "what `landsight flow --log` and `landsight run --log` read), OUTDIR/truth.csv "
      "(frame,time,obstacle_fraction,obstacle_in_view), OUTDIR/truth/flow_NNNNN.flo (ground-"
      "truth flow to the next frame, Middlebury format, unknown = 1e10) and "
      "OUTDIR/truth/mask_NNNNN.png (0 ground, k obstacle k-1). Textures are photographs when "
      "scripts/fetch-textures.sh has fetched them (or the Debian packages are installed), "
      "otherwise procedural patterns; each procedural fallback is reported.");
  cmd->add_option("SCENE", o->scene, "Scene file, folder with one scene, or built-in scene name")
      ->required();
  cmd->add_option("-o,--output", o->outdir, "Output folder (created if missing)")
      ->required()
      ->type_name("OUTDIR");
  cmd->add_option("--frames", o->frames, "Frames to render (0 = the whole flight)")
      ->capture_default_str();
  cmd->add_option("--size", o->size, "Image size WxH (intrinsics scaled with the width)")
      ->type_name("WxH");
  cmd->add_option("--seed", o->seed, "Seed of noise and procedural textures (default: the scene's)");
  cmd->add_option("--textures", o->textures,
                  "Folder with fetched textures (searched first), or 'procedural'")
      ->type_name("DIR|procedural");
  cmd->add_flag("--no-truth-flow", o->no_truth_flow, "Do not write the .flo files (large)");
  cmd->add_flag("--progress", o->progress, "Show progress on stderr even when not a terminal");
  cmd->callback([o, &action] { action = [o] { return run_synth(*o); }; });
}

}  // namespace landsight::cli
