// The self-supervised loop on real data: shared/data/ris-downward (600 frames of a downward
// camera over a flat checkerboard floor, 60 fps, motion capture). Skipped when absent.
// Grey format; camera fx = fy = 235.5 px; heights from the mocap z, speeds from the mocap's
// horizontal velocities (frames without a log row have neither: the fixed threshold applies).
// The floor is flat, so every obstacle call is a false positive. Two runs, both with the
// loop's default min_threshold (0.4 px per frame):
//  - eq. 8 thresholds from the mocap (dh = 0.03 m): eq. 8 alone asks for ~0.05 px at these
//    heights and speeds, less than the ~0.11 px median roughness the unmodelled lens distortion
//    leaves on a flat floor (test_flow_ris.cpp); without the floor 94% of the frames were
//    called obstacles. With it: flow-based rate 0.015 (5 of 337), appearance-based 0.000 (0 of
//    262) after the switch at frame 937 (135 samples, holdout NRMSE 0.237).
//  - no height/speed (fixed_threshold): flow-based rate 0.014 (3 of 209), switch at frame 809
//    (160 samples, NRMSE 0.189), appearance-based rate 0.000 (0 of 390).
// Bounds: 0.05 for every rate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>
#include <filesystem>

#include "io/flight_log.h"
#include "io/image_io.h"
#include "io/preset_file.h"
#include "io/sequence.h"
#include "landsight/ssl_loop.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

constexpr double kFocalPx = 235.5;
constexpr double kFps = 60.0;
// Bounds a little above the measured rates (see the top of the file).
constexpr double kMaxEq8FlowRate = 0.05;
constexpr double kMaxEq8AppearanceRate = 0.05;
constexpr double kMaxFixedFlowRate = 0.05;
constexpr double kMaxFixedAppearanceRate = 0.05;

struct RisRates {
  int flow_frames = 0, flow_obstacles = 0;          // learning phase, valid flow
  int moving_frames = 0, moving_obstacles = 0;      // of those, speed >= min_speed
  int appearance_frames = 0, appearance_obstacles = 0;
  int to_appearance = 0, to_learning = 0, samples = 0;
  double nrmse = 0, median_moving_threshold = 0;
  double flow_rate() const { return flow_frames ? double(flow_obstacles) / flow_frames : 0; }
  double moving_rate() const { return moving_frames ? double(moving_obstacles) / moving_frames : 0; }
  double appearance_rate() const {
    return appearance_frames ? double(appearance_obstacles) / appearance_frames : 0;
  }
};

// use_log: heights and speeds from the mocap (eq. 8 thresholds); else neither (fixed_threshold).
RisRates run_ris(const std::string& dir, bool use_log) {
  const io::FlightLog log = io::FlightLog::read(fs::path(dir) / "mocap.csv");
  io::Sequence seq = io::Sequence::open(fs::path(dir) / "frames");
  const io::Preset preset = io::load_preset("paper");
  FlowConfig flow;
  flow.fast = preset.fast;
  flow.select = preset.select;
  flow.lk = preset.lk;
  flow.fit = preset.fit;
  flow.camera = Intrinsics{kFocalPx, kFocalPx, -1.0, -1.0};
  SslParams params;
  params.dictionary.format = PixelFormat::grey;
  params.dictionary_frames = 50;
  params.min_samples = 60;

  io::Frame frame;
  EXPECT_TRUE(seq.next(frame));
  SelfSupervisedLoop loop;
  loop.configure({frame.grey.cols, frame.grey.rows}, flow, params);
  RisRates r;
  std::vector<double> moving_thresholds;
  const char* tag = use_log ? "eq. 8" : "fixed";
  do {
    SslFrame in;
    in.grey = in.appearance = io::grey_view(frame.grey);
    in.number = frame.number;
    // 1/60 s, not the mocap time differences (they jitter 2-40 ms; see test_flow_ris.cpp).
    in.dt = frame.index == 0 ? 0.0 : 1.0 / kFps;
    const io::LogEntry* e = log.find(frame.index, frame.number, kFps);
    if (e && use_log) {
      in.height = e->height;
      in.speed = e->horizontal_speed();
    }
    if (e) in.position = e->position;
    const SslDecision d = loop.process(in);
    const bool moving = e && e->horizontal_speed() && *e->horizontal_speed() >= params.min_speed;
    if (d.phase == SslPhase::learning && d.flow_valid) {
      ++r.flow_frames;
      r.flow_obstacles += d.obstacle;
      if (moving) {
        ++r.moving_frames;
        r.moving_obstacles += d.obstacle;
        moving_thresholds.push_back(d.threshold);
      }
    } else if (d.phase == SslPhase::appearance && d.have_model) {
      ++r.appearance_frames;
      r.appearance_obstacles += d.obstacle;
    }
    if (d.switched) {
      (d.phase == SslPhase::learning ? r.to_appearance : r.to_learning)++;
      std::printf("ssl ris-downward (%s): frame %lld: %s -> %s (samples %d, holdout NRMSE %.3f)\n",
                  tag, static_cast<long long>(d.frame),
                  std::string(ssl_phase_name(d.phase)).c_str(),
                  std::string(ssl_phase_name(loop.phase())).c_str(), d.samples,
                  loop.last_holdout_nrmse());
    }
    frame = io::Frame{};
  } while (seq.next(frame));
  r.samples = loop.samples();
  r.nrmse = loop.last_holdout_nrmse();
  if (!moving_thresholds.empty()) {
    std::sort(moving_thresholds.begin(), moving_thresholds.end());
    r.median_moving_threshold = moving_thresholds[moving_thresholds.size() / 2];
  }
  std::printf(
      "ssl ris-downward (%s): %d samples, last holdout NRMSE %.3f; switches: %d to appearance, "
      "%d to learning\n"
      "  flow-based obstacle rate %.3f (%d of %d learning frames with valid flow), %.3f on the "
      "%d moving >= 0.3 m/s (median threshold %.4f px); appearance-based %.3f (%d of %d)\n",
      tag, r.samples, r.nrmse, r.to_appearance, r.to_learning, r.flow_rate(), r.flow_obstacles,
      r.flow_frames, r.moving_rate(), r.moving_frames, r.median_moving_threshold,
      r.appearance_rate(), r.appearance_obstacles, r.appearance_frames);
  return r;
}

TEST(SslRis, FlatFloorObstacleRates) {
  const std::string dir = test::shared_data("ris-downward");
  if (dir.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  const RisRates eq8 = run_ris(dir, true);
  const RisRates fixed = run_ris(dir, false);
  EXPECT_GT(eq8.flow_frames, 0);
  EXPECT_LE(eq8.flow_rate(), kMaxEq8FlowRate);
  if (eq8.appearance_frames > 0) {
    EXPECT_LE(eq8.appearance_rate(), kMaxEq8AppearanceRate);
  }
  EXPECT_LE(fixed.flow_rate(), kMaxFixedFlowRate);
  if (fixed.appearance_frames > 0) {
    EXPECT_LE(fixed.appearance_rate(), kMaxFixedAppearanceRate);
  }
}

}  // namespace
}  // namespace landsight
