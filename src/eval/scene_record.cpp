// Rendering a scene and running the flow half on it, frame by frame, keeping only what the
// experiments need (see scene_record.h).
#include "eval/scene_record.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>

#include "landsight/error.h"
#include "landsight/flow_geometry.h"
#include "landsight/flow_pipeline.h"
#include "landsight/landing.h"
#include "landsight/resample.h"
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

Confusion flow_detection(const SceneRecord& record) {
  std::vector<bool> decided, truth;
  for (const FrameRecord& r : record.frames) {
    if (!(r.flow_valid && r.moving)) continue;
    decided.push_back(r.eps_star > r.threshold);
    truth.push_back(r.obstacle);
  }
  return confusion(decided, truth);
}

ImageView atlas_row(const SceneRecord& record, int frame) {
  return record.atlas.view().sub(0, frame * record.patch_size,
                                 record.patches_per_frame * record.patch_size, record.patch_size);
}

void atlas_positions(const SceneRecord& record, int frame, std::span<PatchPosition> out) {
  require(out.size() == static_cast<std::size_t>(record.patches_per_frame),
          "eval: atlas_positions needs one slot per atlas patch");
  const Shape from = record.appearance_image.width > 0 ? record.appearance_image : record.scene.image;
  draw_patch_positions(0, 0, from.width, from.height, record.patch_size, record.atlas_seed + static_cast<std::uint64_t>(frame), out);
}

namespace {

// One variant's recording: its flow pipeline and its atlas, fed the rendered frames in order.
class FlightRecorder {
 public:
  FlightRecorder(const synth::Scene& scene, const std::string& file, const RecordOptions& options,
                 const Intrinsics& camera, int frames)
      : options_(options), ssl_(options.preset.ssl_params()), camera_(camera) {
    options.preset.validate();
    require(options.appearance_patches >= 1, "eval: appearance_patches must be >= 1");
    const PixelFormat format = ssl_.dictionary.format;
    require(format == PixelFormat::bgr || format == PixelFormat::grey, [&] {
      return "eval: the appearance format must be bgr or grey (the rendered frames), not " +
             std::string(pixel_format_name(format));
    });
    require(options.landing_footprint_m > 0, "eval: the landing footprint must be > 0 m");
    require(std::isfinite(options.appearance_scale) && options.appearance_scale > 0,
            "eval: the appearance scale must be > 0");
    rec_.name = scene.name;
    rec_.environment = scene.environment;
    rec_.file = file;
    rec_.scene = scene;
    rec_.patch_size = ssl_.dictionary.patch_size;
    rec_.patches_per_frame = options.appearance_patches;
    rec_.atlas_seed = ssl_.seed + options.seed * 1000003;
    rec_.appearance_image =
        options.appearance_scale == 1.0 ? scene.image : scaled_shape(scene.image, options.appearance_scale);
    require(rec_.appearance_image.width >= rec_.patch_size && rec_.appearance_image.height >= rec_.patch_size,
            "eval: the appearance scale leaves frames smaller than a patch");
    channels_ = pixel_format_channels(format);
    const int ps = rec_.patch_size;
    rec_.atlas = Image(options.appearance_patches * ps, frames * ps, channels_);
    flow_.configure(scene.image, flow_config(options.preset, camera, options.seed));
    positions_.resize(static_cast<std::size_t>(options.appearance_patches));
    cells_ = grid_cells(scene.image.width, scene.image.height, kLandingGridRows, kLandingGridCols);
    for (int k = 0; k < options.keyframes; ++k) {
      keep_.push_back(static_cast<int>((static_cast<long>(2 * k + 1) * frames) / (2 * options.keyframes)));
    }
  }

  // Frame f (`previous` is frame f - 1 when f > 0).
  void add(int f, const synth::SynthFrame& previous, const synth::SynthFrame& current) {
    const synth::Scene& scene = rec_.scene;
    const Shape shape = scene.image;
    FrameRecord r;
    r.index = f;
    r.time = current.state.time;
    r.height = current.state.pose.z;
    r.speed = std::hypot(current.state.velocity[0], current.state.velocity[1]);
    r.moving = r.speed >= ssl_.min_speed;
    r.true_divergence = r.height > 0 ? -current.state.velocity[2] / r.height : 0.0;
    r.obstacle_fraction = current.obstacle_fraction;
    r.obstacle = current.obstacle_in_view;
    {
      // The footprint below the camera: its side in pixels at this height, centred on the
      // principal point (the ground point below a level camera).
      const double side = r.height > 0 ? options_.landing_footprint_m * camera_.fx / r.height : shape.width;
      const int half = std::clamp(static_cast<int>(std::lround(side / 2)), 1,
                                  std::min(shape.width, shape.height) / 2);
      const int cx = static_cast<int>(std::lround(camera_.cx)), cy = static_cast<int>(std::lround(camera_.cy));
      r.footprint_obstacle =
          obstacle_share(current.mask, std::max(0, cx - half), std::max(0, cy - half),
                         std::min(shape.width, cx + half), std::min(shape.height, cy + half));
      for (std::size_t c = 0; c < cells_.size(); ++c) {
        const CellRect& cell = cells_[c];
        r.cell_obstacle[c] = static_cast<float>(obstacle_share(
            current.mask, cell.x, cell.y, cell.x + cell.width, cell.y + cell.height));
      }
    }
    // Eq. 8 with the scene's smallest obstacle height (the height is always known here), never
    // below the rendered camera's floor (the scene's; the preset's floor is a real camera's).
    const double threshold = r.height > scene.detect.dh ? eq8_px_per_frame(rec_, r) : ssl_.fixed_threshold;
    r.threshold = std::max(threshold, scene.detect.min_threshold);

    if (f > 0) {
      const double dt = 1.0 / scene.fps;
      const GyroRates gyro = mean_rates(previous.state.gyro, current.state.gyro);
      const FramePairFlow out =
          flow_.process(previous.grey.view(), current.grey.view(), dt, gyro, static_cast<std::uint64_t>(f));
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
        derotate(std::span<FlowVector>(&truth, 1), gyro, dt, camera_);
        rec_.endpoint_errors.push_back(std::hypot(v.u - truth.u, v.v - truth.v));
      }
    }

    // Appearance patches of this frame into its atlas row.
    const int ps = rec_.patch_size;
    const Image& rendered = channels_ == 3 ? current.bgr : current.grey;
    if (options_.appearance_scale != 1.0) resampler_.run(rendered.view(), rec_.appearance_image, scaled_);
    const Image& source = options_.appearance_scale != 1.0 ? scaled_ : rendered;
    atlas_positions(rec_, f, positions_);
    for (int i = 0; i < options_.appearance_patches; ++i) {
      const PatchPosition& p = positions_[static_cast<std::size_t>(i)];
      for (int y = 0; y < ps; ++y) {
        std::memcpy(rec_.atlas.row(f * ps + y) + static_cast<std::size_t>(i) * ps * channels_,
                    source.row(p.y + y) + static_cast<std::size_t>(p.x) * channels_,
                    static_cast<std::size_t>(ps) * channels_);
      }
    }
    if (std::find(keep_.begin(), keep_.end(), f) != keep_.end()) {
      rec_.keyframes.push_back(KeyFrame{f, current.bgr, current.mask});
    }
    rec_.frames.push_back(r);
  }

  SceneRecord finish(const std::map<std::string, std::string>& texture_sources, double render_seconds) {
    rec_.times = flow_.times();
    rec_.texture_sources = texture_sources;
    rec_.render_seconds = render_seconds;
    return std::move(rec_);
  }

 private:
  RecordOptions options_;
  Resampler resampler_;
  Image scaled_;  // the frame at appearance_scale
  SslParams ssl_;
  Intrinsics camera_;
  SceneRecord rec_;
  int channels_ = 3;
  FlowPipeline flow_;
  std::vector<PatchPosition> positions_;
  std::vector<CellRect> cells_;
  std::vector<int> keep_;
};

}  // namespace

std::vector<SceneRecord> record_scene_variants(const synth::Scene& scene_in, const std::string& file,
                                               const synth::TextureSearch& textures,
                                               std::span<const RecordOptions> variants) {
  require(!variants.empty(), "eval: record_scene_variants needs at least one variant");
  const RecordOptions& first = variants.front();
  for (const RecordOptions& v : variants) {
    // These decide what is rendered, which the variants share.
    require(v.seed == first.seed && v.frames == first.frames,
            "eval: the variants of a recording must share the seed and the frame count");
  }
  synth::Scene scene = scene_in;
  scene.seed += first.seed - 1;

  synth::TextureLibrary library(textures, scene.seed);
  synth::FlightRenderer renderer(scene, library, first.frames);
  const int n = renderer.frame_count();
  std::vector<std::unique_ptr<FlightRecorder>> recorders;
  for (const RecordOptions& v : variants)
    recorders.push_back(std::make_unique<FlightRecorder>(scene, file, v, renderer.camera(), n));

  synth::SynthFrame previous, current;
  double render_seconds = 0.0;
  using Clock = std::chrono::steady_clock;
  for (int f = 0; f < n; ++f) {
    const Clock::time_point t0 = Clock::now();
    require(renderer.next(current), "eval: the renderer ended early");
    render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    for (auto& r : recorders) r->add(f, previous, current);
    std::swap(previous, current);
  }
  // Photographs by their catalogue name (the path under the textures folder), not by the file
  // found: the report then reads the same wherever the textures folder is.
  std::map<std::string, std::string> sources;
  for (const auto& [name, source] : library.sources()) {
    sources[name] = source.rfind("photo:", 0) == 0 ? "photo:" + synth::catalogue_entry(name).photo : source;
  }
  std::vector<SceneRecord> out;
  for (auto& r : recorders) out.push_back(r->finish(sources, render_seconds));
  return out;
}

SceneRecord record_scene(const synth::Scene& scene, const std::string& file,
                         const synth::TextureSearch& textures, const RecordOptions& options) {
  return std::move(record_scene_variants(scene, file, textures, std::span(&options, 1)).front());
}

}  // namespace landsight::eval
