// Flights: the trajectory and gyro rates against hand values and numerical differentiation, the
// gyro's sign convention against landsight's de-rotation, determinism, sensor noise, the files
// of a flight read back with landsight's own readers, and landsight's flow on rendered flights
// against the ground truth.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "io/flight_log.h"
#include "io/sequence.h"
#include "landsight/error.h"
#include "landsight/flow_geometry.h"
#include "landsight/flow_pipeline.h"
#include "synth/flight.h"
#include "synth/render.h"
#include "synth/scene.h"
#include "synth/texture.h"
#include "test_support.h"

namespace landsight::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TextureLibrary& procedural_textures() {
  static TextureLibrary library = [] {
    TextureSearch search;
    search.folders = {};
    search.procedural_only = true;
    return TextureLibrary(search);
  }();
  return library;
}

FlightSegment pass(double x, double y, double speed) {
  FlightSegment s;
  s.kind = SegmentKind::pass;
  s.to_x = x;
  s.to_y = y;
  s.speed = speed;
  return s;
}
FlightSegment hover(double duration) {
  FlightSegment s;
  s.kind = SegmentKind::hover;
  s.duration = duration;
  return s;
}
FlightSegment vertical(double z, double speed) {
  FlightSegment s;
  s.kind = SegmentKind::vertical;
  s.to_z = z;
  s.speed = speed;
  return s;
}
FlightSegment move(double x, double y, double z, double speed) {
  FlightSegment s;
  s.kind = SegmentKind::move;
  s.to_x = x;
  s.to_y = y;
  s.to_z = z;
  s.speed = speed;
  return s;
}

Scene base_scene(Shape image = {320, 240}) {
  Scene s;
  s.name = "flight-test";
  s.environment = "outdoor";
  s.image = image;
  s.camera.fx *= image.width / 320.0;
  s.camera.fy *= image.width / 320.0;
  s.fps = 30;
  s.ground_texture = "gravel";
  s.ground_texel = 0.02;
  s.flight.start_x = 0;
  s.flight.start_y = 0;
  s.flight.start_z = 6;
  s.flight.segments = {hover(1.0)};
  s.render.supersample = 2;
  return s;
}

Obstacle box(double x, double y, double sx, double sy, double h, double yaw = 0) {
  Obstacle o;
  o.shape = ObstacleShape::box;
  o.x = x;
  o.y = y;
  o.size_x = sx;
  o.size_y = sy;
  o.height = h;
  o.yaw = yaw;
  o.top_texture = "wood";
  o.side_texture = "brick";
  o.texel = 0.01;
  return o;
}

Obstacle cylinder(double x, double y, double r, double h) {
  Obstacle o;
  o.shape = ObstacleShape::cylinder;
  o.x = x;
  o.y = y;
  o.radius = r;
  o.height = h;
  o.top_texture = "leaves";
  o.side_texture = "bark";
  o.texel = 0.01;
  return o;
}

TEST(SynthFlight, TrajectoryFollowsTheSegments) {
  FlightPlan plan;
  plan.start_x = 0;
  plan.start_y = 0;
  plan.start_z = 10;
  // 5 s east at 2 m/s; 2 s hover; a zero-length pass (no time); 4 s down at 1 m/s; 2 s along
  // (0, 4, 3) / 5 * 2.5 m/s to (10, 4, 9).
  plan.segments = {pass(10, 0, 2), hover(2), pass(10, 0, 1), vertical(6, 1), move(10, 4, 9, 2.5)};
  EXPECT_NEAR(flight_duration(plan), 13.0, 1e-12);
  struct Expect {
    double t, x, y, z, vx, vy, vz;
    int segment;
  };
  const Expect expected[] = {
      {0.0, 0, 0, 10, 2, 0, 0, 0},      {2.5, 5, 0, 10, 2, 0, 0, 0},
      {6.0, 10, 0, 10, 0, 0, 0, 1},     {9.0, 10, 0, 8, 0, 0, -1, 3},
      {12.0, 10, 2, 7.5, 0, 2, 1.5, 4}, {13.0, 10, 4, 9, 0, 2, 1.5, 4},
      {20.0, 10, 4, 9, 0, 2, 1.5, 4},  // clamped to the end
      {-1.0, 0, 0, 10, 2, 0, 0, 0},     // clamped to the start
  };
  for (const Expect& e : expected) {
    const FlightState s = flight_state(plan, e.t);
    EXPECT_NEAR(s.time, std::clamp(e.t, 0.0, 13.0), 1e-12);
    EXPECT_NEAR(s.pose.x, e.x, 1e-12) << e.t;
    EXPECT_NEAR(s.pose.y, e.y, 1e-12) << e.t;
    EXPECT_NEAR(s.pose.z, e.z, 1e-12) << e.t;
    EXPECT_NEAR(s.velocity[0], e.vx, 1e-12) << e.t;
    EXPECT_NEAR(s.velocity[1], e.vy, 1e-12) << e.t;
    EXPECT_NEAR(s.velocity[2], e.vz, 1e-12) << e.t;
    EXPECT_EQ(s.segment, e.segment) << e.t;
    EXPECT_EQ(s.pose.roll, 0.0);
    EXPECT_EQ(s.gyro.wx, 0.0);
  }
}

TEST(SynthFlight, AttitudeAndGyroAreExact) {
  FlightPlan plan;
  plan.segments = {hover(10)};
  plan.yaw = 30 * kDeg;
  plan.yaw_rate = 20 * kDeg;
  plan.wobble = 5 * kDeg;
  plan.wobble_period = 2.0;
  const FlightState s0 = flight_state(plan, 0.25);
  EXPECT_NEAR(s0.pose.roll, 5 * kDeg * std::sin(std::numbers::pi * 0.25), 1e-15);
  EXPECT_NEAR(s0.pose.pitch, 5 * kDeg * std::sin(std::numbers::pi * 0.25 + std::numbers::pi / 3),
              1e-15);
  EXPECT_NEAR(s0.pose.yaw, 30 * kDeg + 0.25 * 20 * kDeg, 1e-15);
  // The gyro is the body rate about the camera axes: dR/dt = R [w]x. Check it against a
  // central difference of R(t) (independent of the Euler-rate formula).
  for (const double t : {0.05, 0.25, 0.9, 3.3, 7.1}) {  // not at 0: t is clamped there
    const double h = 1e-5;
    const auto r = world_from_camera(flight_state(plan, t).pose);
    const auto rp = world_from_camera(flight_state(plan, t + h).pose);
    const auto rm = world_from_camera(flight_state(plan, t - h).pose);
    double m[9];  // R^T dR/dt
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double sum = 0;
        for (int k = 0; k < 3; ++k) {
          const auto kj = static_cast<std::size_t>(3 * k + j), ki = static_cast<std::size_t>(3 * k + i);
          sum += r[ki] * (rp[kj] - rm[kj]) / (2 * h);
        }
        m[3 * i + j] = sum;
      }
    const GyroRates g = flight_state(plan, t).gyro;
    EXPECT_NEAR(g.wx, (m[7] - m[5]) / 2, 1e-7) << t;  // [w]x = [[0,-wz,wy],[wz,0,-wx],[-wy,wx,0]]
    EXPECT_NEAR(g.wy, (m[2] - m[6]) / 2, 1e-7) << t;
    EXPECT_NEAR(g.wz, (m[3] - m[1]) / 2, 1e-7) << t;
  }
  // Pure yaw at level attitude: the camera's z axis points down, so turning counter-clockwise
  // seen from above (yaw rate > 0) is a negative rate about camera z.
  FlightPlan turn;
  turn.segments = {hover(1)};
  turn.yaw_rate = 0.5;
  const GyroRates g = flight_state(turn, 0.3).gyro;
  EXPECT_NEAR(g.wx, 0, 1e-15);
  EXPECT_NEAR(g.wy, 0, 1e-15);
  EXPECT_NEAR(g.wz, -0.5, 1e-15);
}

// A flow field sampled on a grid as landsight's FlowVectors (positions where it is known).
std::vector<FlowVector> grid_flow(const SynthFrame& f, int w, int h, int step) {
  std::vector<FlowVector> out;
  for (int py = step / 2; py < h; py += step)
    for (int px = step / 2; px < w; px += step) {
      const std::size_t i = static_cast<std::size_t>(py * w + px);
      if (std::isnan(f.flow[2 * i])) continue;
      out.push_back({static_cast<float>(px), static_cast<float>(py), f.flow[2 * i], f.flow[2 * i + 1]});
    }
  return out;
}

double max_norm(const std::vector<FlowVector>& flow) {
  double m = 0;
  for (const auto& f : flow) m = std::max(m, std::hypot(double{f.u}, double{f.v}));
  return m;
}

TEST(SynthFlight, DerotatingWithTheLoggedGyroLeavesNoFlowInAPureRotation) {
  // Hover (no translation) over flat ground while wobbling and turning: all flow is rotational,
  // and de-rotating it with the logged rates (the mean of the two frames', as landsight does)
  // must leave ~0. A wrong sign or axis would leave up to twice the flow.
  Scene s = base_scene();
  s.flight.segments = {hover(2.0)};
  s.flight.yaw_rate = 15 * kDeg;
  s.flight.wobble = 2 * kDeg;
  s.flight.wobble_period = 2.0;
  s.render.supersample = 1;
  FlightRenderer renderer(s, procedural_textures(), 20);
  const Intrinsics cam = renderer.camera();
  const double dt = 1.0 / s.fps;
  SynthFrame prev, next;
  ASSERT_TRUE(renderer.next(prev));
  double worst_flow = 0, worst_residual = 0, worst_wrong_sign = 0;
  while (renderer.next(next)) {
    std::vector<FlowVector> flow = grid_flow(prev, s.image.width, s.image.height, 8);
    ASSERT_GT(flow.size(), 1000u);
    io::LogEntry e0, e1;
    e0.gyro = prev.state.gyro;
    e1.gyro = next.state.gyro;
    const GyroRates g = *io::interval_gyro(&e0, &e1);
    std::vector<FlowVector> wrong = flow;
    worst_flow = std::max(worst_flow, max_norm(flow));
    derotate(flow, g, dt, cam);
    derotate(wrong, GyroRates{-g.wx, -g.wy, -g.wz}, dt, cam);
    worst_residual = std::max(worst_residual, max_norm(flow));
    worst_wrong_sign = std::max(worst_wrong_sign, max_norm(wrong));
    std::swap(prev, next);
  }
  std::printf("[ synth ] pure rotation: flow up to %.3f px, after de-rotation %.4f px (with the "
              "signs flipped %.3f px)\n",
              worst_flow, worst_residual, worst_wrong_sign);
  EXPECT_GT(worst_flow, 1.0);
  // What remains: the second-order term of the small-angle formula, ~(|w| dt)^2 f ~ 0.01 px,
  // and the interval mean of the rates against the true rotation over the interval.
  EXPECT_LT(worst_residual, 0.03);
  EXPECT_GT(worst_wrong_sign, 1.5 * worst_flow);
}

TEST(SynthFlight, FrameCountAndObstacleLabel) {
  Scene s = base_scene({160, 120});
  s.flight.segments = {pass(1.0, 0, 1.0)};  // 1 s at 30 fps: 31 frames
  s.obstacles = {box(0.0, 0.0, 1.0, 1.0, 2.0)};
  EXPECT_EQ(FlightRenderer(s, procedural_textures()).frame_count(), 31);
  EXPECT_EQ(FlightRenderer(s, procedural_textures(), 5).frame_count(), 5);
  // The label follows min_fraction: just below and just above the frame's own fraction.
  FlightRenderer probe(s, procedural_textures(), 1);
  SynthFrame f;
  ASSERT_TRUE(probe.next(f));
  const double fraction = f.obstacle_fraction;
  ASSERT_GT(fraction, 0.05);
  std::size_t mask_pixels = 0;
  for (int i = 0; i < 160 * 120; ++i) mask_pixels += f.mask.data()[i] != 0;
  EXPECT_DOUBLE_EQ(fraction, static_cast<double>(mask_pixels) / (160 * 120));
  for (const auto& [min_fraction, expected] : {std::pair{0.9, true}, std::pair{1.1, false}}) {
    Scene t = s;
    t.detect.min_fraction = fraction * min_fraction;
    FlightRenderer r(t, procedural_textures(), 1);
    SynthFrame g;
    ASSERT_TRUE(r.next(g));
    EXPECT_EQ(g.obstacle_in_view, expected) << min_fraction;
  }
  // Frames come in order, the last one without flow.
  FlightRenderer r(s, procedural_textures(), 3);
  SynthFrame g;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(r.next(g));
    EXPECT_EQ(g.index, i);
    EXPECT_NEAR(g.state.time, i / 30.0, 1e-12);
    const bool any_known = std::any_of(g.flow.begin(), g.flow.end(), [](float v) { return !std::isnan(v); });
    EXPECT_EQ(any_known, i < 2);
  }
  EXPECT_FALSE(r.next(g));
}

std::vector<SynthFrame> render_all(const Scene& s, int frames) {
  FlightRenderer r(s, procedural_textures(), frames);
  std::vector<SynthFrame> out;
  SynthFrame f;
  while (r.next(f)) out.push_back(f);
  return out;
}

bool same_pixels(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() && a.channels() == b.channels() &&
         std::equal(a.data(), a.data() + a.stride() * a.height(), b.data());
}

TEST(SynthFlight, DeterministicForASeedAndNoiseOfTheGivenSigma) {
  Scene s = base_scene({160, 120});
  s.flight.segments = {pass(1, 0.5, 1.5)};
  s.obstacles = {box(0.3, 0.2, 0.8, 0.5, 1.0), cylinder(-0.4, -0.3, 0.3, 1.5)};
  s.render.noise = 3.0;
  const auto a = render_all(s, 3), b = render_all(s, 3);
  Scene other = s;
  other.seed = 2;
  const auto c = render_all(other, 3);
  Scene clean = s;
  clean.render.noise = 0;
  const auto d = render_all(clean, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(same_pixels(a[i].bgr, b[i].bgr)) << i;
    EXPECT_TRUE(same_pixels(a[i].grey, b[i].grey)) << i;
    EXPECT_TRUE(same_pixels(a[i].mask, c[i].mask)) << i;  // the seed changes the noise only
    EXPECT_FALSE(same_pixels(a[i].bgr, c[i].bgr)) << i;
    const bool same_flow = std::equal(a[i].flow.begin(), a[i].flow.end(), c[i].flow.begin(),
                                      [](float x, float y) { return x == y || (std::isnan(x) && std::isnan(y)); });
    EXPECT_TRUE(same_flow) << i;
    // The noise: mean ~0, standard deviation ~sigma per channel (clipping aside: the frames
    // stay away from 0 and 255 here), different in every frame.
    double sum = 0, sum2 = 0;
    const std::size_t n = static_cast<std::size_t>(a[i].bgr.stride() * a[i].bgr.height());
    for (std::size_t k = 0; k < n; ++k) {
      const double e = static_cast<double>(a[i].bgr.data()[k]) - d[i].bgr.data()[k];
      sum += e;
      sum2 += e * e;
    }
    const double mean = sum / static_cast<double>(n);
    const double sd = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
    std::printf("[ synth ] noise sigma 3: frame %zu mean %.3f sd %.3f\n", i, mean, sd);
    EXPECT_NEAR(mean, 0.0, 0.05);
    // Rounding to integers adds 1/12 of variance: sqrt(9 + 1/12) = 3.014.
    EXPECT_NEAR(sd, 3.0, 0.1);
    // Grey is the luma of the final colour frame.
    cv::Mat grey;
    cv::cvtColor(cv::Mat(120, 160, CV_8UC3, const_cast<std::uint8_t*>(a[i].bgr.data())), grey,
                 cv::COLOR_BGR2GRAY);
    EXPECT_TRUE(std::equal(a[i].grey.data(), a[i].grey.data() + 160 * 120, grey.data));
  }
  // Noise differs between frames (a per-frame seed): frame 0 and 1 residuals are unrelated.
  double corr = 0;
  const std::size_t n = 160 * 120 * 3;
  for (std::size_t k = 0; k < n; ++k) {
    corr += (static_cast<double>(a[0].bgr.data()[k]) - d[0].bgr.data()[k]) *
            (static_cast<double>(a[1].bgr.data()[k]) - d[1].bgr.data()[k]);
  }
  EXPECT_LT(std::abs(corr / static_cast<double>(n)), 0.3);  // vs 9 if the noise repeated
  // Blur smooths: less gradient energy than the sharp frame.
  Scene blurred = clean;
  blurred.render.blur = 1.5;
  const auto e = render_all(blurred, 1);
  auto energy = [](const Image& g) {
    double s = 0;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 1; x < g.width(); ++x) {
        const double dx = static_cast<double>(g.at(x, y)) - g.at(x - 1, y);
        s += dx * dx;
      }
    return s;
  };
  EXPECT_LT(energy(e[0].grey), 0.5 * energy(d[0].grey));
}

std::string read_file(const std::filesystem::path& p) { return test::read_text(p); }

TEST(SynthFlight, WriteFlightWritesEveryFileAndTheyReadBack) {
  test::TempDir dir;
  Scene s = base_scene({96, 72});
  s.flight.segments = {pass(0.5, 0.2, 2.0), vertical(5.5, 1.0)};
  s.flight.wobble = 1.5 * kDeg;
  s.flight.yaw_rate = 4 * kDeg;
  s.obstacles = {box(0.2, 0.0, 0.6, 0.4, 1.2)};
  s.render.noise = 1.0;
  const std::string text = "# the scene as given\nname = \"flight-test\"\n";
  const int frames = 6;
  std::vector<std::pair<int, int>> progress;
  const FlightFiles files = write_flight(dir.path() / "out", s, text, procedural_textures(), frames, true,
                                         [&](int done, int total) { progress.emplace_back(done, total); });
  ASSERT_EQ(progress.size(), static_cast<std::size_t>(frames));
  EXPECT_EQ(progress.back(), std::make_pair(frames, frames));
  EXPECT_EQ(files.frames, dir.path() / "out" / "frames");
  EXPECT_EQ(files.log, dir.path() / "out" / "log.csv");
  EXPECT_EQ(files.truth, dir.path() / "out" / "truth.csv");
  EXPECT_EQ(read_file(dir.path() / "out" / "scene.toml"), text);
  const std::string textures = read_file(dir.path() / "out" / "textures.txt");
  for (const char* name : {"gravel", "wood", "brick"}) {
    EXPECT_NE(textures.find(std::string(name) + "\tprocedural:"), std::string::npos) << textures;
  }

  const auto expected = render_all(s, frames);
  const std::filesystem::path truth = dir.path() / "out" / "truth";
  char name[64];
  for (int i = 0; i < frames; ++i) {
    std::snprintf(name, sizeof name, "%05d.png", i);
    const cv::Mat png = cv::imread((files.frames / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    ASSERT_EQ(png.type(), CV_8UC3);
    EXPECT_TRUE(std::equal(png.data, png.data + 96 * 72 * 3, expected[static_cast<std::size_t>(i)].bgr.data())) << name;
    std::snprintf(name, sizeof name, "mask_%05d.png", i);
    const cv::Mat mask = cv::imread((truth / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty()) << name;
    EXPECT_TRUE(std::equal(mask.data, mask.data + 96 * 72, expected[static_cast<std::size_t>(i)].mask.data())) << name;
    std::snprintf(name, sizeof name, "flow_%05d.flo", i);
    if (i == frames - 1) {
      EXPECT_FALSE(std::filesystem::exists(truth / name)) << name;
      continue;
    }
    const cv::Mat flo = cv::readOpticalFlow((truth / name).string());
    ASSERT_FALSE(flo.empty()) << name;
    ASSERT_EQ(flo.type(), CV_32FC2);
    ASSERT_EQ(flo.cols, 96);
    ASSERT_EQ(flo.rows, 72);
    int unknown = 0;
    const std::vector<float>& mem = expected[static_cast<std::size_t>(i)].flow;
    for (std::size_t k = 0; k < mem.size(); ++k) {
      const float f = reinterpret_cast<const float*>(flo.data)[k];
      if (std::isnan(mem[k])) {
        EXPECT_GT(f, 1e9f) << k;
        ++unknown;
      } else {
        EXPECT_EQ(f, mem[k]) << k;
      }
    }
    EXPECT_GT(unknown, 0);  // the border that leaves the view
  }

  // The frames, read as landsight reads them. With a colour model (`landsight run`) the grey
  // comes from the colour decode (BGR2GRAY): the same pixels as in memory. Without one
  // (`landsight flow`) OpenCV decodes straight to grey with libpng's own rounding: within 1.
  for (const bool colour : {true, false}) {
    io::RawInput raw;
    if (colour) raw.appearance = PixelFormat::bgr;
    io::Sequence sequence = io::Sequence::open(files.frames, raw);
    EXPECT_EQ(sequence.frame_count(), frames);
    io::Frame read;
    for (int i = 0; i < frames; ++i) {
      ASSERT_TRUE(sequence.next(read)) << i;
      EXPECT_EQ(read.number, i);
      ASSERT_EQ(read.grey.cols, 96);
      ASSERT_EQ(read.grey.rows, 72);
      const std::uint8_t* mem = expected[static_cast<std::size_t>(i)].grey.data();
      int worst = 0;
      for (int k = 0; k < 96 * 72; ++k) worst = std::max(worst, std::abs(read.grey.data[k] - mem[k]));
      EXPECT_LE(worst, colour ? 0 : 1) << i << (colour ? " colour" : " grey");
    }
    EXPECT_FALSE(sequence.next(read));
  }

  // The log, read by landsight's reader: one row per frame, matched by frame number.
  const io::FlightLog log = io::FlightLog::read(files.log);
  EXPECT_TRUE(log.has_time() && log.has_frame() && log.has_gyro() && log.has_height() &&
              log.has_velocity());
  ASSERT_EQ(log.entries().size(), static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const io::LogEntry* e = log.find(i, i, s.fps);
    ASSERT_NE(e, nullptr) << i;
    const FlightState st = flight_state(s.flight, i / s.fps);
    const double tol = 1e-8;
    EXPECT_NEAR(*e->time, st.time, tol);
    EXPECT_NEAR(e->gyro->wx, st.gyro.wx, tol);
    EXPECT_NEAR(e->gyro->wy, st.gyro.wy, tol);
    EXPECT_NEAR(e->gyro->wz, st.gyro.wz, tol);
    EXPECT_NEAR(*e->height, st.pose.z, tol);
    EXPECT_NEAR((*e->velocity)[0], st.velocity[0], tol);
    EXPECT_NEAR((*e->velocity)[1], st.velocity[1], tol);
    EXPECT_NEAR((*e->velocity)[2], st.velocity[2], tol);
    EXPECT_NEAR((*e->position)[0], st.pose.x, tol);
    EXPECT_NEAR((*e->position)[1], st.pose.y, tol);
    EXPECT_NEAR((*e->position)[2], st.pose.z, tol);
    EXPECT_EQ(*e->frame, i);
  }
  const std::string header = read_file(files.log).substr(0, read_file(files.log).find('\n'));
  EXPECT_EQ(header, "time,gyro_x,gyro_y,gyro_z,height,vx,vy,vz,frame,x,y,z,roll,pitch,yaw");

  // truth.csv: frame, time, fraction, label.
  std::istringstream rows(read_file(files.truth));
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line, "frame,time,obstacle_fraction,obstacle_in_view");
  int count = 0;
  while (std::getline(rows, line)) {
    int frame = -1, label = -1;
    double time = -1, fraction = -1;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%d", &frame, &time, &fraction, &label), 4) << line;
    ASSERT_EQ(frame, count);
    EXPECT_NEAR(fraction, expected[static_cast<std::size_t>(count)].obstacle_fraction, 1e-8);
    EXPECT_EQ(label == 1, expected[static_cast<std::size_t>(count)].obstacle_in_view);
    ++count;
  }
  EXPECT_EQ(count, frames);
  // Nothing left behind but the files (no temporaries).
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path() / "out")) {
    EXPECT_NE(entry.path().filename().string().front(), '.') << entry.path();
  }

  // Deterministic: the same flight written again gives the same bytes in every file.
  write_flight(dir.path() / "again", s, text, procedural_textures(), frames, true);
  int compared = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path() / "out")) {
    if (!entry.is_regular_file()) continue;
    const auto relative = std::filesystem::relative(entry.path(), dir.path() / "out");
    EXPECT_TRUE(read_file(entry.path()) == read_file(dir.path() / "again" / relative)) << relative;
    ++compared;
  }
  EXPECT_EQ(compared, 6 + 6 + 5 + 4);  // frames, masks, flows, log/truth/scene/textures

  // Without the flow files.
  write_flight(dir.path() / "noflow", s, text, procedural_textures(), 2, false);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "noflow" / "truth" / "mask_00001.png"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "noflow" / "truth" / "flow_00000.flo"));
}

TEST(SynthFlight, FloEncodingIsMiddlebury) {
  const std::vector<float> flow = {1.5f, -2.0f, std::nanf(""), std::nanf(""), 0.25f, 3.0f};
  const std::string bytes = encode_flo({3, 1}, flow);
  ASSERT_EQ(bytes.size(), 12u + 4 * 6);
  EXPECT_EQ(bytes.substr(0, 4), "PIEH");  // 202021.25f, little-endian
  EXPECT_EQ(static_cast<unsigned char>(bytes[4]), 3);
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 1);
  EXPECT_THROW(encode_flo({2, 1}, flow), Error);
}

// landsight's flow (FAST, LK, no gyro) on a rendered flight against the ground truth at each
// tracked corner.
struct FlowStats {
  std::vector<double> epe;       // px, every corner with a known ground truth
  std::vector<double> interior;  // corners whose LK window sees one surface only
  std::size_t on_obstacles = 0;  // corners on an obstacle
  std::vector<double> interior_obstacle;  // interior corners on an obstacle
  double mean_eps = 0;      // eps* over the frame pairs
  int pairs = 0;
  int unknown = 0;          // corners where the ground truth is unknown (hidden)
};

// True when the (2r+1)^2 window around (x, y) lies on one surface in the frame's mask.
bool one_surface(const Image& mask, int x, int y, int r) {
  const std::uint8_t id = mask.at(x, y);
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const int xx = std::clamp(x + dx, 0, mask.width() - 1);
      const int yy = std::clamp(y + dy, 0, mask.height() - 1);
      if (mask.at(xx, yy) != id) return false;
    }
  return true;
}

FlowStats landsight_flow(const Scene& s, int frames, int max_corners) {
  FlightRenderer renderer(s, procedural_textures(), frames);
  FlowConfig config;  // the paper preset's FAST / LK / fit values
  config.select.max_corners = max_corners;
  config.camera = renderer.camera();
  FlowPipeline pipeline;
  pipeline.configure(s.image, config);
  FlowStats stats;
  SynthFrame prev, next;
  EXPECT_TRUE(renderer.next(prev));
  while (renderer.next(next)) {
    const FramePairFlow r = pipeline.process(prev.grey.view(), next.grey.view(), 1.0 / s.fps,
                                             std::nullopt, static_cast<std::uint64_t>(prev.index));
    for (const FlowVector& f : r.flow) {
      const auto px = static_cast<std::size_t>(std::lround(f.x));
      const auto py = static_cast<std::size_t>(std::lround(f.y));
      const std::size_t i = py * static_cast<std::size_t>(s.image.width) + px;
      const float gu = prev.flow[2 * i], gv = prev.flow[2 * i + 1];
      if (std::isnan(gu)) {
        ++stats.unknown;
        continue;
      }
      const double e = std::hypot(double{f.u} - gu, double{f.v} - gv);
      stats.epe.push_back(e);
      stats.on_obstacles += prev.mask.data()[i] != 0;
      // The LK window (21 px, half 10) at the base level, in both frames.
      const int x = static_cast<int>(px), y = static_cast<int>(py);
      const int x1 = std::clamp(static_cast<int>(std::lround(f.x + gu)), 0, s.image.width - 1);
      const int y1 = std::clamp(static_cast<int>(std::lround(f.y + gv)), 0, s.image.height - 1);
      if (one_surface(prev.mask, x, y, 10) && one_surface(next.mask, x1, y1, 10) &&
          next.mask.at(x1, y1) == prev.mask.at(x, y)) {
        stats.interior.push_back(e);
        if (prev.mask.at(x, y) != 0) stats.interior_obstacle.push_back(e);
      }
    }
    stats.mean_eps += r.fit.valid ? r.fit.eps : 0.0;
    ++stats.pairs;
    std::swap(prev, next);
  }
  stats.mean_eps /= std::max(1, stats.pairs);
  return stats;
}

double quantile(std::vector<double> x, double q) {
  if (x.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(x.size() - 1));
  std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k), x.end());
  return x[k];
}

TEST(SynthFlight, LandsightFlowMatchesTheGroundTruth) {
  // Lateral passes at 6 m, 2 m/s east, 30 fps (~3.8 px per frame on the ground), the renderer's
  // default supersampling and 1 grey level of noise; level flight (no gyro needed). The paper
  // preset's FAST / LK / fit values, with 100 corners per frame instead of 25 for statistics
  // (the obstacles then get corners of their own).
  Scene flat = base_scene();
  flat.flight.start_x = -1.0;
  flat.flight.segments = {pass(1.0, 0.3, 2.0)};
  flat.render.noise = 1.0;
  Scene tall = flat;
  tall.name = "tall";
  tall.obstacles = {box(0.0, 0.0, 1.2, 0.9, 3.0), cylinder(1.2, 0.8, 0.5, 2.5),
                    box(-1.1, -1.0, 0.8, 0.8, 2.0, 0.4)};
  // A top with as many strong corners as the ground, so that the selection keeps some there.
  tall.obstacles[0].top_texture = "granite";
  tall.obstacles[2].top_texture = "brick";
  const FlowStats a = landsight_flow(flat, 25, 100);
  const FlowStats b = landsight_flow(tall, 25, 100);
  const double a50 = quantile(a.epe, 0.5), a95 = quantile(a.epe, 0.95);
  const double b50 = quantile(b.epe, 0.5), b95 = quantile(b.epe, 0.95);
  const double bi50 = quantile(b.interior, 0.5), bi95 = quantile(b.interior, 0.95);
  std::printf("[ synth ] landsight flow vs ground truth, flat pass: %zu corners, endpoint error "
              "median %.4f px, p95 %.4f px; eps* %.4f px\n",
              a.epe.size(), a50, a95, a.mean_eps);
  std::printf("[ synth ] landsight flow vs ground truth, pass over 2-3 m obstacles: %zu corners "
              "(%zu on obstacles, %d hidden in the next frame), endpoint error median %.4f px, "
              "p95 %.4f px; %zu with one surface in the LK window: median %.4f px, p95 %.4f px "
              "(%zu of them on an obstacle top: median %.4f px, p95 %.4f px); eps* %.4f px\n",
              b.epe.size(), b.on_obstacles, b.unknown, b50, b95, b.interior.size(), bi50, bi95,
              b.interior_obstacle.size(), quantile(b.interior_obstacle, 0.5),
              quantile(b.interior_obstacle, 0.95), b.mean_eps);
  ASSERT_GT(a.epe.size(), 1500u);
  ASSERT_GT(b.on_obstacles, 100u);
  ASSERT_GT(b.interior.size(), 1000u);
  ASSERT_GT(b.interior_obstacle.size(), 50u);
  // Where LK's assumption (one motion in the window) holds, its flow is the ground truth's
  // within a few hundredths of a pixel.
  EXPECT_LT(a50, 0.05);
  EXPECT_LT(a95, 0.1);
  EXPECT_LT(bi50, 0.05);
  EXPECT_LT(bi95, 0.15);
  EXPECT_LT(quantile(b.interior_obstacle, 0.5), 0.05);
  EXPECT_LT(quantile(b.interior_obstacle, 0.95), 0.15);
  // Corners whose window straddles an obstacle's edge see two motions: a heavier tail.
  EXPECT_LT(b50, 0.05);
  EXPECT_LT(b95, 2.0);
  // Sanity check of the roughness (not the evaluation): flat ground fits the plane model.
  EXPECT_LT(a.mean_eps, 0.1);
  EXPECT_GT(b.mean_eps, 5 * a.mean_eps);
}

}  // namespace
}  // namespace landsight::synth
