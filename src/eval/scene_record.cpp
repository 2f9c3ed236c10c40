// Rendering a scene and running the flow half on it, frame by frame, keeping only what the
// experiments need (see scene_record.h).
#include "eval/scene_record.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include "landsight/error.h"
#include "landsight/flow_geometry.h"
#include "landsight/flow_pipeline.h"
#include "landsight/landing.h"
#include "landsight/texton.h"
#include "synth/flight.h"

namespace landsight::eval {
namespace {

FlowConfig flow_config(const io::Preset& preset, const Intrinsics& camera, std::uint64_t seed) {
  FlowConfig c;
  c.fast = preset.fast;
  c.select = preset.select;
  c.lk = preset.lk;
  c.fit = preset.fit;
  c.camera = camera;
  c.seed = seed;
  return c;
}

GyroRates mean_rates(const GyroRates& a, const GyroRates& b) {
  return {(a.wx + b.wx) / 2, (a.wy + b.wy) / 2, (a.wz + b.wz) / 2};
}

// Share of obstacle pixels (mask != 0) in the rectangle [x0, x1) x [y0, y1).
double obstacle_share(const Image& mask, int x0, int y0, int x1, int y1) {
  long n = 0, hit = 0;
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* row = mask.row(y);
    for (int x = x0; x < x1; ++x) hit += row[x] != 0;
    n += x1 - x0;
  }
  return n > 0 ? static_cast<double>(hit) / static_cast<double>(n) : 0.0;
}

}  // namespace

double eq8_px_per_frame(const SceneRecord& record, const FrameRecord& frame) {
  RoughnessThresholdParams params;
  params.dh = record.scene.detect.dh;
  if (!(frame.height > params.dh) || !(frame.speed > 0)) return 0.0;
  return roughness_threshold(frame.speed, frame.height, record.scene.camera.fx, record.scene.fps,
                             params);
}

ImageView atlas_row(const SceneRecord& record, int frame) {
  return record.atlas.view().sub(0, frame * record.patch_size,
                                 record.patches_per_frame * record.patch_size, record.patch_size);
}

void atlas_positions(const SceneRecord& record, int frame, std::span<PatchPosition> out) {
  require(out.size() == static_cast<std::size_t>(record.patches_per_frame),
          "eval: atlas_positions needs one slot per atlas patch");
  draw_patch_positions(0, 0, record.scene.image.width, record.scene.image.height,
                       record.patch_size, record.atlas_seed + static_cast<std::uint64_t>(frame), out);
}

SceneRecord record_scene(const synth::Scene& scene_in, const std::string& file,
                         const synth::TextureSearch& textures, const RecordOptions& options) {
  options.preset.validate();
  require(options.appearance_patches >= 1, "eval: appearance_patches must be >= 1");
  const SslParams ssl = options.preset.ssl_params();
  const PixelFormat format = ssl.dictionary.format;
  require(format == PixelFormat::bgr || format == PixelFormat::grey, [&] {
    return "eval: the appearance format must be bgr or grey (the rendered frames), not " +
           std::string(pixel_format_name(format));
  });
  synth::Scene scene = scene_in;
  scene.seed += options.seed - 1;

  SceneRecord rec;
  rec.name = scene.name;
  rec.environment = scene.environment;
  rec.file = file;
  rec.scene = scene;
  rec.patch_size = ssl.dictionary.patch_size;
  rec.patches_per_frame = options.appearance_patches;
  rec.atlas_seed = ssl.seed + options.seed * 1000003;

  synth::TextureLibrary library(textures, scene.seed);
  synth::FlightRenderer renderer(scene, library, options.frames);
  const int n = renderer.frame_count();
  const Intrinsics camera = renderer.camera();
  const Shape shape = scene.image;
  const double dt = 1.0 / scene.fps;
  const int ps = rec.patch_size;
  const int channels = pixel_format_channels(format);
  rec.atlas = Image(options.appearance_patches * ps, n * ps, channels);

  FlowPipeline flow;
  flow.configure(shape, flow_config(options.preset, camera, options.seed));
  std::vector<PatchPosition> positions(static_cast<std::size_t>(options.appearance_patches));
  require(options.landing_footprint_m > 0, "eval: the landing footprint must be > 0 m");
  const std::vector<CellRect> cells =
      grid_cells(shape.width, shape.height, kLandingGridRows, kLandingGridCols);
  std::vector<int> keep;
  for (int k = 0; k < options.keyframes; ++k) {
    keep.push_back(static_cast<int>((static_cast<long>(2 * k + 1) * n) / (2 * options.keyframes)));
  }

  synth::SynthFrame previous, current;
  bool have_previous = false;
  using Clock = std::chrono::steady_clock;
  for (int f = 0; f < n; ++f) {
    const Clock::time_point t0 = Clock::now();
    require(renderer.next(current), "eval: the renderer ended early");
    rec.render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();

    FrameRecord r;
    r.index = f;
    r.time = current.state.time;
    r.height = current.state.pose.z;
    r.speed = std::hypot(current.state.velocity[0], current.state.velocity[1]);
    r.moving = r.speed >= ssl.min_speed;
    r.true_divergence = r.height > 0 ? -current.state.velocity[2] / r.height : 0.0;
    r.obstacle_fraction = current.obstacle_fraction;
    r.obstacle = current.obstacle_in_view;
    {
      // The footprint below the camera: its side in pixels at this height, centred on the
      // principal point (the ground point below a level camera).
      const double side = r.height > 0 ? options.landing_footprint_m * camera.fx / r.height : shape.width;
      const int half = std::clamp(static_cast<int>(std::lround(side / 2)), 1,
                                  std::min(shape.width, shape.height) / 2);
      const int cx = static_cast<int>(std::lround(camera.cx)), cy = static_cast<int>(std::lround(camera.cy));
      r.footprint_obstacle =
          obstacle_share(current.mask, std::max(0, cx - half), std::max(0, cy - half),
                         std::min(shape.width, cx + half), std::min(shape.height, cy + half));
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const CellRect& cell = cells[c];
        r.cell_obstacle[c] = static_cast<float>(obstacle_share(
            current.mask, cell.x, cell.y, cell.x + cell.width, cell.y + cell.height));
      }
    }
    // Eq. 8 with the scene's smallest obstacle height (the height is always known here), never
    // below the rendered camera's floor (the scene's; the preset's floor is a real camera's).
    const double threshold = r.height > scene.detect.dh ? eq8_px_per_frame(rec, r) : ssl.fixed_threshold;
    r.threshold = std::max(threshold, scene.detect.min_threshold);

    if (have_previous) {
      const GyroRates gyro = mean_rates(previous.state.gyro, current.state.gyro);
      const FramePairFlow out =
          flow.process(previous.grey.view(), current.grey.view(), dt, gyro,
                       static_cast<std::uint64_t>(f));
      r.corners = out.corners;
      r.tracked = out.tracked;
      r.flow_valid = out.fit.valid;
      r.eps_star = out.fit.valid ? out.fit.eps : 0.0;
      r.divergence = out.divergence;
      // Endpoint error of each tracked corner against the ground truth, both de-rotated with
      // the same rates (the pipeline's flow is de-rotated). FAST corners lie on pixel centres,
      // where the ground truth is exact.
      for (const FlowVector& v : out.flow) {
        const int x = static_cast<int>(std::lround(v.x));
        const int y = static_cast<int>(std::lround(v.y));
        r.tracked_on_obstacles += previous.mask.at(x, y) != 0;
        const std::size_t at = 2 * (static_cast<std::size_t>(y) * shape.width + x);
        FlowVector truth{v.x, v.y, previous.flow[at], previous.flow[at + 1]};
        if (!std::isfinite(truth.u) || !std::isfinite(truth.v)) continue;  // occluded
        derotate(std::span<FlowVector>(&truth, 1), gyro, dt, camera);
        rec.endpoint_errors.push_back(std::hypot(v.u - truth.u, v.v - truth.v));
      }
    }

    // Appearance patches of this frame into its atlas row.
    const Image& source = channels == 3 ? current.bgr : current.grey;
    atlas_positions(rec, f, positions);
    for (int i = 0; i < options.appearance_patches; ++i) {
      const PatchPosition& p = positions[static_cast<std::size_t>(i)];
      for (int y = 0; y < ps; ++y) {
        std::memcpy(rec.atlas.row(f * ps + y) + static_cast<std::size_t>(i) * ps * channels,
                    source.row(p.y + y) + static_cast<std::size_t>(p.x) * channels,
                    static_cast<std::size_t>(ps) * channels);
      }
    }
    if (std::find(keep.begin(), keep.end(), f) != keep.end()) {
      rec.keyframes.push_back(KeyFrame{f, current.bgr, current.mask});
    }
    rec.frames.push_back(r);
    std::swap(previous, current);
    have_previous = true;
  }
  rec.times = flow.times();
  // Photographs by their catalogue name (the path under the textures folder), not by the file
  // found: the report then reads the same wherever the textures folder is.
  for (const auto& [name, source] : library.sources()) {
    rec.texture_sources[name] =
        source.rfind("photo:", 0) == 0 ? "photo:" + synth::catalogue_entry(name).photo : source;
  }
  return rec;
}

}  // namespace landsight::eval
