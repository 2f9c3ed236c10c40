// Flights: the analytic trajectory and attitude, frame-by-frame rendering with ground truth,
// sensor effects (blur, then noise) and the files of a flight.
#include "synth/flight.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::synth {
namespace {

// Relative depth difference above which a point is taken as hidden in the next frame: 1 % of
// the depth (12 cm at 12 m), far above the float precision of the depths and below the depth
// step of any obstacle worth detecting from that height.
constexpr double kOcclusionTolerance = 0.01;

struct Leg {
  double start[3];
  double end[3];
  double duration;
};

// The segments as straight legs (zero-length legs kept, with duration 0).
std::vector<Leg> legs_of(const FlightPlan& plan) {
  std::vector<Leg> legs;
  double p[3] = {plan.start_x, plan.start_y, plan.start_z};
  for (const FlightSegment& s : plan.segments) {
    Leg leg{{p[0], p[1], p[2]}, {p[0], p[1], p[2]}, 0.0};
    switch (s.kind) {
      case SegmentKind::pass:
        leg.end[0] = s.to_x;
        leg.end[1] = s.to_y;
        break;
      case SegmentKind::vertical:
        leg.end[2] = s.to_z;
        break;
      case SegmentKind::move:
        leg.end[0] = s.to_x;
        leg.end[1] = s.to_y;
        leg.end[2] = s.to_z;
        break;
      case SegmentKind::hover:
        break;
    }
    if (s.kind == SegmentKind::hover) {
      leg.duration = std::max(0.0, s.duration);
    } else {
      const double dx = leg.end[0] - p[0], dy = leg.end[1] - p[1], dz = leg.end[2] - p[2];
      const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
      leg.duration = s.speed > 0 ? length / s.speed : 0.0;
    }
    legs.push_back(leg);
    std::copy(leg.end, leg.end + 3, p);
  }
  return legs;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string frame_name(int index, const char* prefix, const char* extension) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s%05d%s", prefix, index, extension);
  return buf;
}

// A 64-bit mix (SplitMix64's finaliser) for per-frame seeds, so that the noise streams of
// different frames are unrelated (consecutive SplitMix states would overlap).
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Gaussian-like noise of standard deviation `sigma`: the sum of 12 uniforms minus 6 (variance
// 1), each uniform 16 bits of a SplitMix64 draw; integer arithmetic up to one final scaling, so
// every platform gives the same bytes.
void add_noise(Image& bgr, double sigma, std::uint64_t seed, int frame) {
  if (sigma <= 0) return;
  Rng rng(mix64(seed ^ 0x6A09E667F3BCC909ull) + mix64(static_cast<std::uint64_t>(frame) + 1));
  const std::size_t n = static_cast<std::size_t>(bgr.width()) * bgr.height() * bgr.channels();
  std::uint8_t* p = bgr.data();
  // Sum of 12 values in [0, 65535] has mean 12 * 32767.5 and variance 12 * (65536^2 - 1) / 12.
  const double scale = sigma / std::sqrt(65536.0 * 65536.0 - 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t sum = 0;
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t r = rng.next_u64();
      sum += static_cast<std::int64_t>(r & 0xFFFF) + static_cast<std::int64_t>((r >> 16) & 0xFFFF) +
             static_cast<std::int64_t>((r >> 32) & 0xFFFF) + static_cast<std::int64_t>(r >> 48);
    }
    const double g = (static_cast<double>(sum) - 12 * 32767.5) * scale;
    const double v = std::clamp(std::floor(p[i] + g + 0.5), 0.0, 255.0);
    p[i] = static_cast<std::uint8_t>(v);
  }
}

cv::Mat mat_of(Image& image) {
  return cv::Mat(image.height(), image.width(), CV_8UC(image.channels()), image.data(),
                 static_cast<std::size_t>(image.stride()));
}

std::string encode_png(Image& image, const std::filesystem::path& path) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", mat_of(image), bytes)) {
    throw Error("cannot encode '" + path.string() + "' as PNG");
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

double flight_duration(const FlightPlan& plan) {
  double total = 0;
  for (const Leg& leg : legs_of(plan)) total += leg.duration;
  return total;
}

FlightState flight_state(const FlightPlan& plan, double t) {
  const std::vector<Leg> legs = legs_of(plan);
  double duration = 0;
  for (const Leg& leg : legs) duration += leg.duration;
  t = std::clamp(t, 0.0, duration);

  FlightState s;
  s.time = t;
  double pos[3] = {plan.start_x, plan.start_y, plan.start_z};
  double t0 = 0;
  bool placed = false;
  for (std::size_t k = 0; k < legs.size(); ++k) {
    const Leg& leg = legs[k];
    std::copy(leg.start, leg.start + 3, pos);
    if (leg.duration <= 0) continue;
    s.segment = static_cast<int>(k);
    for (int a = 0; a < 3; ++a) s.velocity[static_cast<std::size_t>(a)] = (leg.end[a] - leg.start[a]) / leg.duration;
    if (t < t0 + leg.duration) {
      const double tau = t - t0;
      for (int a = 0; a < 3; ++a) pos[a] = leg.start[a] + (leg.end[a] - leg.start[a]) * (tau / leg.duration);
      placed = true;
      break;
    }
    t0 += leg.duration;
  }
  if (!placed && !legs.empty()) {
    std::copy(legs.back().end, legs.back().end + 3, pos);
  }
  s.pose.x = pos[0];
  s.pose.y = pos[1];
  s.pose.z = pos[2];

  // Attitude and its exact rate. R = Rz(yaw) Ry(pitch) Rx(roll) R0 gives
  // dR/dt = [w_world]x R with w_world = yaw' e_z + pitch' Rz e_y + roll' Rz Ry e_x, and the
  // body (camera-axis) rate is R^T w_world.
  const double omega = 2.0 * std::numbers::pi / plan.wobble_period;
  const double phase = omega * t;
  s.pose.roll = plan.wobble * std::sin(phase);
  s.pose.pitch = plan.wobble * std::sin(phase + std::numbers::pi / 3);
  s.pose.yaw = plan.yaw + plan.yaw_rate * t;
  const double roll_rate = plan.wobble * omega * std::cos(phase);
  const double pitch_rate = plan.wobble * omega * std::cos(phase + std::numbers::pi / 3);
  const double yaw_rate = plan.yaw_rate;
  const double cz = std::cos(s.pose.yaw), sz = std::sin(s.pose.yaw);
  const double cy = std::cos(s.pose.pitch), sy = std::sin(s.pose.pitch);
  const double w[3] = {pitch_rate * -sz + roll_rate * cz * cy,
                       pitch_rate * cz + roll_rate * sz * cy,
                       yaw_rate - roll_rate * sy};
  const std::array<double, 9> r = world_from_camera(s.pose);
  s.gyro.wx = r[0] * w[0] + r[3] * w[1] + r[6] * w[2];
  s.gyro.wy = r[1] * w[0] + r[4] * w[1] + r[7] * w[2];
  s.gyro.wz = r[2] * w[0] + r[5] * w[1] + r[8] * w[2];
  return s;
}

FlightRenderer::FlightRenderer(const Scene& scene, TextureLibrary& textures, int frames)
    : scene_(scene),
      camera_((scene.validate(), scene.camera.resolved(scene.image.width, scene.image.height))),
      renderer_(scene_, textures, scene_.image, camera_) {
  require(frames >= 0, "flight renderer: frames = " + std::to_string(frames) + " must be >= 0");
  if (frames == 0) {
    const double count = std::floor(flight_duration(scene_.flight) * scene_.fps + 1e-9) + 1;
    require(count < 1e7, "flight renderer: the flight is too long (" + number(count) + " frames)");
    frames = static_cast<int>(count);
  }
  frames_ = frames;
}

bool FlightRenderer::next(SynthFrame& out) {
  if (cursor_ >= frames_) return false;
  const int w = scene_.image.width, h = scene_.image.height;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const FlightState state = flight_state(scene_.flight, cursor_ / scene_.fps);
  if (have_upcoming_) {
    std::swap(current_, upcoming_);
  } else {
    renderer_.render(state.pose, current_);
  }
  have_upcoming_ = false;
  if (cursor_ + 1 < frames_) {
    const FlightState next_state = flight_state(scene_.flight, (cursor_ + 1) / scene_.fps);
    renderer_.render(next_state.pose, upcoming_);
    ground_truth_flow(current_, upcoming_, next_state.pose, camera_, kOcclusionTolerance, out.flow);
    have_upcoming_ = true;
  } else {
    out.flow.assign(2 * n, std::numeric_limits<float>::quiet_NaN());
  }

  out.index = cursor_;
  out.state = state;
  if (out.bgr.width() != w || out.bgr.height() != h || out.bgr.channels() != 3) {
    out.bgr = Image(w, h, 3);
  }
  if (scene_.render.blur > 0) {
    Image& src = current_.bgr;
    cv::GaussianBlur(mat_of(src), mat_of(out.bgr), cv::Size(0, 0), scene_.render.blur,
                     scene_.render.blur, cv::BORDER_REFLECT_101);
  } else {
    std::memcpy(out.bgr.data(), current_.bgr.data(), n * 3);
  }
  add_noise(out.bgr, scene_.render.noise, scene_.seed, cursor_);
  if (out.grey.width() != w || out.grey.height() != h || out.grey.channels() != 1) {
    out.grey = Image(w, h, 1);
  }
  cv::Mat grey = mat_of(out.grey);
  cv::cvtColor(mat_of(out.bgr), grey, cv::COLOR_BGR2GRAY);
  if (out.mask.width() != w || out.mask.height() != h || out.mask.channels() != 1) {
    out.mask = Image(w, h, 1);
  }
  std::memcpy(out.mask.data(), current_.surface.data(), n);
  out.obstacle_fraction = current_.obstacle_fraction;
  out.obstacle_in_view = current_.obstacle_fraction >= scene_.detect.min_fraction;
  ++cursor_;
  return true;
}

std::string encode_flo(Shape shape, const std::vector<float>& flow) {
  const auto n = static_cast<std::size_t>(shape.width) * static_cast<std::size_t>(shape.height);
  require(shape.width > 0 && shape.height > 0 && flow.size() == 2 * n,
          "encode_flo: the flow must hold 2 * width * height values");
  std::string out(12 + 4 * flow.size(), '\0');
  auto put = [&](std::size_t at, std::uint32_t bits) {
    for (int b = 0; b < 4; ++b) out[at + static_cast<std::size_t>(b)] = static_cast<char>((bits >> (8 * b)) & 0xFF);
  };
  put(0, std::bit_cast<std::uint32_t>(202021.25f));
  put(4, static_cast<std::uint32_t>(shape.width));
  put(8, static_cast<std::uint32_t>(shape.height));
  for (std::size_t i = 0; i < flow.size(); ++i) {
    const float v = std::isfinite(flow[i]) ? flow[i] : 1e10f;
    put(12 + 4 * i, std::bit_cast<std::uint32_t>(v));
  }
  return out;
}

FlightFiles write_flight(const std::filesystem::path& outdir, const Scene& scene,
                         std::string_view scene_text, TextureLibrary& textures, int frames,
                         bool write_truth_flow, const std::function<void(int, int)>& progress) {
  FlightRenderer renderer(scene, textures, frames);
  FlightFiles files{outdir / "frames", outdir / "log.csv", outdir / "truth.csv"};
  const std::filesystem::path truth_dir = outdir / "truth";
  std::error_code ec;
  for (const auto& dir : {files.frames, truth_dir}) {
    std::filesystem::create_directories(dir, ec);
    if (ec) throw Error("cannot create the folder '" + dir.string() + "': " + ec.message());
  }
  std::string log = "time,gyro_x,gyro_y,gyro_z,height,vx,vy,vz,frame,x,y,z,roll,pitch,yaw\n";
  std::string truth = "frame,time,obstacle_fraction,obstacle_in_view\n";
  const int total = renderer.frame_count();
  const Shape shape = scene.image;
  SynthFrame frame;
  while (renderer.next(frame)) {
    const FlightState& s = frame.state;
    const std::filesystem::path png = files.frames / frame_name(frame.index, "", ".png");
    write_file_atomic(png, encode_png(frame.bgr, png));
    const std::filesystem::path mask = truth_dir / frame_name(frame.index, "mask_", ".png");
    write_file_atomic(mask, encode_png(frame.mask, mask));
    if (write_truth_flow && frame.index + 1 < total) {
      write_file_atomic(truth_dir / frame_name(frame.index, "flow_", ".flo"),
                        encode_flo(shape, frame.flow));
    }
    log += number(s.time) + ',' + number(s.gyro.wx) + ',' + number(s.gyro.wy) + ',' +
           number(s.gyro.wz) + ',' + number(s.pose.z) + ',' + number(s.velocity[0]) + ',' +
           number(s.velocity[1]) + ',' + number(s.velocity[2]) + ',' +
           std::to_string(frame.index) + ',' + number(s.pose.x) + ',' + number(s.pose.y) + ',' +
           number(s.pose.z) + ',' + number(s.pose.roll) + ',' + number(s.pose.pitch) + ',' +
           number(s.pose.yaw) + '\n';
    truth += std::to_string(frame.index) + ',' + number(s.time) + ',' +
             number(frame.obstacle_fraction) + ',' + (frame.obstacle_in_view ? "1" : "0") + '\n';
    if (progress) progress(frame.index + 1, total);
  }
  write_file_atomic(files.log, log);
  write_file_atomic(files.truth, truth);
  write_file_atomic(outdir / "scene.toml", scene_text);
  std::string sources;
  for (const auto& [name, source] : textures.sources()) sources += name + '\t' + source + '\n';
  write_file_atomic(outdir / "textures.txt", sources);
  return files;
}

}  // namespace landsight::synth
