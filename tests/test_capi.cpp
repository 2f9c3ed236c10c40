// The C API (include/landsight/landsight.h) against the C++ library it wraps: the flow handle
// gives FlowPipeline's numbers, configured as `landsight flow` configures it, on real frames
// (shared/data/ris-downward: skipped when absent) and on rendered ones, from grey and from UYVY
// buffers with odd strides; the model handle gives judge_frame's. Every bad input returns its
// documented status with a message naming the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "io/image_io.h"
#include "io/preset_file.h"
#include "io/raw_frame.h"
#include "io/sequence.h"
#include "landsight/flow_pipeline.h"
#include "landsight/judge.h"
#include "landsight/landsight.h"
#include "landsight/model.h"
#include "learn/paparazzi_format.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Up to `count` ris-downward frames (grey, 320x240); empty when the data is absent.
std::vector<Image> ris_frames(int count) {
  std::vector<Image> out;
  const std::string dir = test::shared_data("ris-downward");
  if (dir.empty()) return out;
  io::Sequence seq = io::Sequence::open(fs::path(dir) / "frames");
  io::Frame f;
  while (static_cast<int>(out.size()) < count && seq.next(f)) out.push_back(Image::copy_of(io::grey_view(f.grey)));
  return out;
}

// Frames of a textured image shifting and zooming a little: plenty of trackable corners, and no
// data needed.
std::vector<Image> moving_frames(int count, int w, int h) {
  const Image big = test::textured_image(w + 64, h + 64, 11);
  std::vector<Image> out;
  for (int i = 0; i < count; ++i) {
    out.push_back(Image::copy_of(big.view().sub(32 + i % 5, 32 + (i * 2) % 7, w, h)));
  }
  return out;
}

ls_frame grey_frame(const Image& img) {
  return {img.data(), img.width(), img.height(), static_cast<std::size_t>(img.stride()), LS_PIXEL_GREY};
}

// The frame as UYVY inside a wider buffer (stride = 2 w + pad): luma = the grey pixels, chroma
// noise, padding noise. Its luma plane is the grey frame.
struct UyvyBuffer {
  std::vector<std::uint8_t> bytes;
  ls_frame frame{};
};
UyvyBuffer to_uyvy(const Image& grey, std::size_t pad, std::uint32_t seed) {
  UyvyBuffer b;
  const std::size_t stride = 2 * static_cast<std::size_t>(grey.width()) + pad;
  b.bytes.resize(stride * static_cast<std::size_t>(grey.height()));
  std::mt19937 rng(seed);
  for (auto& v : b.bytes) v = static_cast<std::uint8_t>(rng());
  for (int y = 0; y < grey.height(); ++y)
    for (int x = 0; x < grey.width(); ++x) b.bytes[y * stride + 2 * x + 1] = grey.at(x, y);
  b.frame = {b.bytes.data(), grey.width(), grey.height(), stride, LS_PIXEL_UYVY};
  return b;
}

// The frame inside a larger grey buffer (stride > width).
struct GreyBuffer {
  test::PaddedImage padded;
  ls_frame frame{};
};
GreyBuffer padded_grey(const Image& img, std::uint32_t seed) {
  GreyBuffer b{test::embed_in_larger(img.view(), 9, seed), {}};
  b.frame = {b.padded.view.data, b.padded.view.width, b.padded.view.height,
             static_cast<std::size_t>(b.padded.view.stride), LS_PIXEL_GREY};
  return b;
}

// What `landsight flow` computes for a pair (src/cli/cmd_flow.cpp), computed directly.
struct Direct {
  FlowPipeline pipeline;
  Direct(const std::string& preset_name, Shape shape, double fx, double fy, Backend backend) {
    io::Preset preset = io::load_preset(preset_name);
    if (fx != 0) preset.camera.fx = fx;
    if (fy != 0) preset.camera.fy = fy;
    FlowConfig config;
    config.fast_backend = config.lk_backend = config.fit_backend = backend;
    config.fast = preset.fast;
    config.select = preset.select;
    config.lk = preset.lk;
    config.fit = preset.fit;
    config.seed = 1;
    config.camera = preset.camera.resolved(shape.width, shape.height);
    pipeline.configure(shape, config);
  }
};

void expect_same(const ls_flow_result& c, const FramePairFlow& d, std::uint64_t frame, double dt) {
  ASSERT_EQ(c.has_result, 1);
  EXPECT_EQ(c.frame, frame);
  EXPECT_EQ(c.valid, d.fit.valid ? 1 : 0) << "frame " << frame;
  EXPECT_EQ(c.corners, d.corners) << "frame " << frame;
  EXPECT_EQ(c.tracked, d.tracked) << "frame " << frame;
  EXPECT_EQ(c.inliers_u, d.fit.inliers_u) << "frame " << frame;
  EXPECT_EQ(c.inliers_v, d.fit.inliers_v) << "frame " << frame;
  // The same code on the same inputs: bit-identical, not merely close.
  EXPECT_EQ(c.eps_u, d.fit.eps_u) << "frame " << frame;
  EXPECT_EQ(c.eps_v, d.fit.eps_v) << "frame " << frame;
  EXPECT_EQ(c.eps, d.fit.eps) << "frame " << frame;
  EXPECT_EQ(c.divergence, d.fit.valid ? d.divergence : 0.0) << "frame " << frame;
  EXPECT_EQ(c.dt, dt) << "frame " << frame;
}

struct FlowHandle {
  ls_flow* flow = nullptr;
  ~FlowHandle() { ls_flow_destroy(flow); }
};

ls_camera camera_of(int w, int h, double fx = 0, double fy = 0) {
  ls_camera c{};
  c.width = w;
  c.height = h;
  c.fx = fx;
  c.fy = fy;
  return c;
}

// Per-frame timestamps with jitter and gyro rates, as an autopilot would pass them.
double time_of(int i) { return 10.0 + i / 60.0 + (i % 3) * 0.0007; }
std::array<double, 3> gyro_of(int i) { return {0.3 * std::sin(i * 0.2), -0.2 * std::cos(i * 0.3), 0.1 * std::sin(i * 0.5)}; }

// Feeds `frames` through the C API (with timestamps, gyro and height) and through FlowPipeline
// directly, and compares every pair. `as_uyvy`: the C API gets UYVY buffers.
void compare_with_pipeline(const std::vector<Image>& frames, const char* backend, Backend direct_backend,
                           double fx, bool as_uyvy) {
  ASSERT_GE(frames.size(), 2u);
  const Shape shape = frames[0].shape();
  Direct direct("paper", shape, fx, fx, direct_backend);
  FlowHandle h;
  const ls_camera cam = camera_of(shape.width, shape.height, fx, fx);
  ASSERT_EQ(ls_flow_create("paper", &cam, backend, &h.flow), LS_OK) << ls_last_error();
  int valid = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const int n = static_cast<int>(i);
    const auto g = gyro_of(n);
    ls_flow_result r{};
    ls_status st;
    if (as_uyvy) {
      const UyvyBuffer u = to_uyvy(frames[i], 2 * (i % 3) + 6, static_cast<std::uint32_t>(i));
      st = ls_flow_feed(h.flow, &u.frame, time_of(n), g.data(), 1.5, &r);
    } else {
      const GreyBuffer b = padded_grey(frames[i], static_cast<std::uint32_t>(i));
      st = ls_flow_feed(h.flow, &b.frame, time_of(n), g.data(), 1.5, &r);
    }
    ASSERT_EQ(st, LS_OK) << ls_flow_last_error(h.flow);
    EXPECT_STREQ(ls_flow_last_error(h.flow), "");
    if (i == 0) {
      EXPECT_EQ(r.has_result, 0) << "the first frame makes no pair";
      continue;
    }
    const double dt = time_of(n) - time_of(n - 1);
    const auto g0 = gyro_of(n - 1);
    const GyroRates mean{(g0[0] + g[0]) / 2, (g0[1] + g[1]) / 2, (g0[2] + g[2]) / 2};
    const FramePairFlow d = direct.pipeline.process(frames[i - 1].view(), frames[i].view(), dt, mean, i - 1);
    expect_same(r, d, i - 1, dt);
    if (d.fit.valid) {
      ++valid;
      EXPECT_EQ(r.approach_speed, r.divergence * 1.5);
    } else {
      EXPECT_TRUE(std::isnan(r.approach_speed));
    }
    ls_flow_result again{};
    ASSERT_EQ(ls_flow_get_result(h.flow, &again), LS_OK);
    EXPECT_EQ(std::memcmp(&again, &r, sizeof r), 0);
  }
  EXPECT_GT(valid, static_cast<int>(frames.size()) / 2) << "too few valid pairs for the comparison to mean much";
}

TEST(CApiFlow, RisFramesEqualFlowPipeline) {
  const auto frames = ris_frames(60);
  if (frames.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  compare_with_pipeline(frames, "scalar", Backend::scalar, 235.5, false);
}

TEST(CApiFlow, RisUyvyFramesEqualTheirLumaPlane) {
  const auto frames = ris_frames(60);
  if (frames.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  compare_with_pipeline(frames, "scalar", Backend::scalar, 235.5, true);
}

TEST(CApiFlow, AutoBackendEqualsThePipelineOnAutoBackends) {
  const auto frames = moving_frames(20, 160, 120);
  // auto, as the command without --backend (LANDSIGHT_BACKEND unset in the tests' environment
  // or not: both sides ask the library for the same default).
  const BackendRequest req = default_backend_request();
  FlowHandle h;
  const ls_camera cam = camera_of(160, 120);
  ASSERT_EQ(ls_flow_create(nullptr, &cam, nullptr, &h.flow), LS_OK) << ls_last_error();
  // Per stage what the command's stage_backend gives.
  FlowPipeline auto_pipe;
  {
    io::Preset preset = io::load_preset(io::kDefaultPreset);
    FlowConfig config;
    auto pick = [&](const char* stage) {
      if (req.is_auto()) return auto_backend(stage);
      return stage_has_port(stage, *req.backend) ? *req.backend : Backend::scalar;
    };
    config.fast_backend = pick("fast");
    config.lk_backend = pick("lk");
    config.fit_backend = pick("fit");
    config.fast = preset.fast;
    config.select = preset.select;
    config.lk = preset.lk;
    config.fit = preset.fit;
    config.camera = preset.camera.resolved(160, 120);
    auto_pipe.configure({160, 120}, config);
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ls_frame f = grey_frame(frames[i]);
    ls_flow_result r{};
    ASSERT_EQ(ls_flow_feed_dt(h.flow, &f, kNaN, nullptr, kNaN, &r), LS_OK) << ls_flow_last_error(h.flow);
    if (i == 0) continue;
    const FramePairFlow d = auto_pipe.process(frames[i - 1].view(), frames[i].view(), 1.0 / 60, std::nullopt, i - 1);
    expect_same(r, d, i - 1, 1.0 / 60);
    EXPECT_TRUE(std::isnan(r.approach_speed)) << "height unknown";
  }
}

TEST(CApiFlow, RenderedFramesEqualFlowPipelineGreyAndUyvy) {
  const auto frames = moving_frames(16, 128, 96);
  compare_with_pipeline(frames, "scalar", Backend::scalar, 0, false);
  compare_with_pipeline(frames, "scalar", Backend::scalar, 0, true);
}

TEST(CApiFlow, NamedBackendsEqualThePipelineOnThem) {
  // Every available backend by name, OpenCL included (device-resident when all three stages are
  // opencl): the handle runs the pipeline on it, so it gives that pipeline's numbers.
  const auto frames = moving_frames(10, 128, 96);
  for (Backend b : kAllBackends) {
    if (test::skip_unless_available(b)) continue;
    if (!stage_has_port("fast", b)) continue;  // avx512: a segment port only
    SCOPED_TRACE(std::string(backend_name(b)));
    compare_with_pipeline(frames, std::string(backend_name(b)).c_str(), b, 0, b == Backend::opencl);
  }
}

TEST(CApiFlow, DtAndPresetFrameRate) {
  const auto frames = moving_frames(6, 128, 96);
  Direct direct("ardrone2", frames[0].shape(), 0, 0, Backend::scalar);
  const io::Preset preset = io::load_preset("ardrone2");
  FlowHandle h;
  const ls_camera cam = camera_of(128, 96);
  ASSERT_EQ(ls_flow_create("ardrone2", &cam, "scalar", &h.flow), LS_OK) << ls_last_error();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ls_frame f = grey_frame(frames[i]);
    // Odd frames give dt, even ones NaN (= 1 / fps of the preset); a timestamp of NaN too.
    const double dt = i % 2 ? 0.02 + 0.001 * static_cast<double>(i) : kNaN;
    ls_flow_result r{};
    const ls_status st = i == 4 ? ls_flow_feed(h.flow, &f, kNaN, nullptr, kNaN, &r)
                                : ls_flow_feed_dt(h.flow, &f, dt, nullptr, kNaN, &r);
    ASSERT_EQ(st, LS_OK) << ls_flow_last_error(h.flow);
    if (i == 0) continue;
    const double used = std::isnan(dt) || i == 4 ? 1.0 / preset.fps : dt;
    expect_same(r, direct.pipeline.process(frames[i - 1].view(), frames[i].view(), used, std::nullopt, i - 1), i - 1,
                used);
  }
}

TEST(CApiFlow, ResetStartsANewPairAndNumberingGoesOn) {
  const auto frames = moving_frames(5, 128, 96);
  Direct direct("paper", frames[0].shape(), 0, 0, Backend::scalar);
  FlowHandle h;
  const ls_camera cam = camera_of(128, 96);
  ASSERT_EQ(ls_flow_create("paper", &cam, "scalar", &h.flow), LS_OK);
  ls_flow_result r{};
  for (int i = 0; i < 2; ++i) {
    const ls_frame f = grey_frame(frames[i]);
    ASSERT_EQ(ls_flow_feed_dt(h.flow, &f, kNaN, nullptr, kNaN, &r), LS_OK);
  }
  EXPECT_EQ(r.has_result, 1);
  ASSERT_EQ(ls_flow_reset(h.flow), LS_OK);
  ASSERT_EQ(ls_flow_get_result(h.flow, &r), LS_OK);
  EXPECT_EQ(r.has_result, 0);
  const ls_frame f2 = grey_frame(frames[2]);
  ASSERT_EQ(ls_flow_feed_dt(h.flow, &f2, kNaN, nullptr, kNaN, &r), LS_OK);
  EXPECT_EQ(r.has_result, 0) << "the first frame after a reset makes no pair";
  const ls_frame f3 = grey_frame(frames[3]);
  ASSERT_EQ(ls_flow_feed_dt(h.flow, &f3, kNaN, nullptr, kNaN, &r), LS_OK);
  // Frame index 2 (the third frame fed): its seed is 1 + 2, as in the command.
  expect_same(r, direct.pipeline.process(frames[2].view(), frames[3].view(), 1.0 / 60, std::nullopt, 2), 2, 1.0 / 60);
}

TEST(CApiFlow, SeparateHandlesInSeparateThreadsAreIndependent) {
  const auto frames = moving_frames(12, 128, 96);
  auto run = [&](std::vector<ls_flow_result>& out) {
    ls_flow* flow = nullptr;
    const ls_camera cam = camera_of(128, 96);
    if (ls_flow_create("paper", &cam, "scalar", &flow) != LS_OK) return;
    for (const Image& img : frames) {
      const ls_frame f = grey_frame(img);
      ls_flow_result r{};
      if (ls_flow_feed_dt(flow, &f, kNaN, nullptr, kNaN, &r) != LS_OK) break;
      out.push_back(r);
    }
    ls_flow_destroy(flow);
  };
  std::vector<ls_flow_result> serial, a, b;
  run(serial);
  ASSERT_EQ(serial.size(), frames.size());
  std::thread ta([&] { run(a); });
  std::thread tb([&] { run(b); });
  ta.join();
  tb.join();
  ASSERT_EQ(a.size(), serial.size());
  ASSERT_EQ(b.size(), serial.size());
  for (std::size_t i = 0; i < serial.size(); ++i) {
    EXPECT_EQ(std::memcmp(&a[i], &serial[i], sizeof serial[i]), 0) << "frame " << i;
    EXPECT_EQ(std::memcmp(&b[i], &serial[i], sizeof serial[i]), 0) << "frame " << i;
  }
}

TEST(CApiFlow, ThreadLocalErrorIsPerThread) {
  ls_flow* flow = nullptr;
  ASSERT_EQ(ls_flow_create("paper", nullptr, nullptr, &flow), LS_INVALID_ARGUMENT);
  std::string other;
  std::thread t([&] { other = ls_last_error(); });
  t.join();
  EXPECT_EQ(other, "") << "another thread sees its own (empty) message";
  EXPECT_NE(std::string(ls_last_error()).find("camera is NULL"), std::string::npos) << ls_last_error();
}

// ---------------------------------------------------------------------------------------------
// Bad input to the flow half: the documented status and a message naming the problem.

#define EXPECT_STATUS(call, status, fragment)                                                       \
  do {                                                                                              \
    const ls_status st_ = (call);                                                                   \
    EXPECT_EQ(st_, status) << #call << " gave " << ls_status_name(st_) << ": " << ls_last_error(); \
    EXPECT_NE(std::string(ls_last_error()).find(fragment), std::string::npos)                       \
        << #call << ": message '" << ls_last_error() << "' does not name '" << fragment << "'";    \
  } while (0)

TEST(CApiFlowBadInput, Create) {
  ls_flow* flow = nullptr;
  const ls_camera ok = camera_of(64, 48);
  EXPECT_STATUS(ls_flow_create("paper", &ok, nullptr, nullptr), LS_INVALID_ARGUMENT, "out is NULL");
  EXPECT_STATUS(ls_flow_create("paper", nullptr, nullptr, &flow), LS_INVALID_ARGUMENT, "camera is NULL");
  ls_camera c = camera_of(0, 48);
  EXPECT_STATUS(ls_flow_create("paper", &c, nullptr, &flow), LS_INVALID_ARGUMENT, "camera size 0x48");
  c = camera_of(64, 10);  // below the paper preset's LK window (21 px)
  EXPECT_STATUS(ls_flow_create("paper", &c, nullptr, &flow), LS_INVALID_ARGUMENT, "at least 21x21");
  c = camera_of(64, 48, kNaN);
  EXPECT_STATUS(ls_flow_create("paper", &c, nullptr, &flow), LS_INVALID_ARGUMENT, "camera->fx is nan");
  c = camera_of(64, 48, -5);
  EXPECT_STATUS(ls_flow_create("paper", &c, nullptr, &flow), LS_INVALID_ARGUMENT, "camera.fx");
  c = camera_of(64, 48);
  c.cy = INFINITY;
  EXPECT_STATUS(ls_flow_create("paper", &c, nullptr, &flow), LS_INVALID_ARGUMENT, "camera->cy is inf");
  EXPECT_STATUS(ls_flow_create("paper", &ok, "quantum", &flow), LS_INVALID_ARGUMENT, "quantum");
  EXPECT_STATUS(ls_flow_create("paprika", &ok, nullptr, &flow), LS_BAD_PRESET, "unknown preset 'paprika'");
  EXPECT_STATUS(ls_flow_create("", &ok, nullptr, &flow), LS_BAD_PRESET, "preset name is empty");
  EXPECT_STATUS(ls_flow_create("/no/such/dir/p.toml", &ok, nullptr, &flow), LS_IO_ERROR, "/no/such/dir/p.toml");
  test::TempDir tmp;
  test::write_text(tmp.path() / "typo.toml", "[fast]\nthreshhold = 20\n");
  EXPECT_STATUS(ls_flow_create((tmp / "typo.toml").c_str(), &ok, nullptr, &flow), LS_BAD_PRESET, "threshhold");
  test::write_text(tmp.path() / "syntax.toml", "[fast\n");
  EXPECT_STATUS(ls_flow_create((tmp / "syntax.toml").c_str(), &ok, nullptr, &flow), LS_BAD_PRESET, "syntax.toml");
  // A backend that is not here: one not compiled in, or compiled but unusable.
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    if (s.compiled && s.available) continue;
    const std::string name(backend_name(b));
    EXPECT_STATUS(ls_flow_create("paper", &ok, name.c_str(), &flow), LS_BACKEND_UNAVAILABLE, "'" + name + "'");
  }
  EXPECT_EQ(flow, nullptr) << "no failed create hands out a handle";
  // A good preset file works.
  test::write_text(tmp.path() / "good.toml", "[fast]\nthreshold = 25\n");
  ASSERT_EQ(ls_flow_create((tmp / "good.toml").c_str(), &ok, "scalar", &flow), LS_OK) << ls_last_error();
  EXPECT_STREQ(ls_last_error(), "");
  ls_flow_destroy(flow);
  ls_flow_destroy(nullptr);  // a no-op
}

TEST(CApiFlowBadInput, Feed) {
  const auto frames = moving_frames(3, 64, 48);
  FlowHandle h;
  const ls_camera cam = camera_of(64, 48);
  ASSERT_EQ(ls_flow_create("paper", &cam, "scalar", &h.flow), LS_OK);
  const ls_frame good = grey_frame(frames[0]);
  ls_flow_result r{};
  ASSERT_EQ(ls_flow_feed(h.flow, &good, 1.0, nullptr, kNaN, &r), LS_OK);

  auto feed = [&](const ls_frame& f) { return ls_flow_feed(h.flow, &f, 2.0, nullptr, kNaN, &r); };
  EXPECT_STATUS(ls_flow_feed(nullptr, &good, 2.0, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "flow is NULL");
  EXPECT_STREQ(ls_flow_last_error(nullptr), ls_last_error());
  EXPECT_STATUS(ls_flow_feed(h.flow, nullptr, 2.0, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "frame is NULL");
  EXPECT_NE(std::string(ls_flow_last_error(h.flow)).find("frame is NULL"), std::string::npos)
      << "the handle keeps the message too";
  ls_frame f = good;
  f.data = nullptr;
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "frame->data is NULL");
  f = good;
  f.width = 0;
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "size 0x48");
  f = good;
  f.height = -3;
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "size 64x-3");
  f = good;
  f.stride = 63;
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "stride 63 bytes is less than a row of 64 px");
  f = good;
  f.format = static_cast<ls_pixel_format>(7);
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "format 7 is unknown");
  f = good;
  f.format = LS_PIXEL_UYVY;  // 64 bytes per row cannot hold 64 UYVY pixels
  EXPECT_STATUS(feed(f), LS_INVALID_ARGUMENT, "stride 64 bytes is less than a row of 64 px (128 bytes)");
  f = good;
  f.width = 32;
  EXPECT_STATUS(feed(f), LS_BAD_FRAME, "frame is 32x48 px but the flow handle was created for 64x48");
  const UyvyBuffer odd = to_uyvy(moving_frames(1, 63, 48)[0], 2, 1);
  EXPECT_STATUS(feed(odd.frame), LS_BAD_FRAME, "width 63 is odd");

  const ls_frame next = grey_frame(frames[1]);
  const double nan_gyro[3] = {0.1, kNaN, 0.0};
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 2.0, nan_gyro, kNaN, &r), LS_INVALID_ARGUMENT, "gyro[1] is nan");
  const double inf_gyro[3] = {0.1, 0.0, -INFINITY};
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 2.0, inf_gyro, kNaN, &r), LS_INVALID_ARGUMENT, "gyro[2] is -inf");
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 1.0, nullptr, kNaN, &r), LS_INVALID_ARGUMENT,
                "time_s 1 is not after the previous frame's 1 s");
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 0.5, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "time_s 0.5");
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, INFINITY, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "time_s is inf");
  EXPECT_STATUS(ls_flow_feed_dt(h.flow, &next, 0.0, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "dt_s 0 is invalid");
  EXPECT_STATUS(ls_flow_feed_dt(h.flow, &next, -0.1, nullptr, kNaN, &r), LS_INVALID_ARGUMENT, "dt_s -0.1");
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 2.0, nullptr, 0.0, &r), LS_INVALID_ARGUMENT, "height_m 0 is invalid");
  EXPECT_STATUS(ls_flow_feed(h.flow, &next, 2.0, nullptr, -INFINITY, &r), LS_INVALID_ARGUMENT, "height_m -inf");
  EXPECT_STATUS(ls_flow_get_result(h.flow, nullptr), LS_INVALID_ARGUMENT, "result is NULL");
  EXPECT_STATUS(ls_flow_get_result(nullptr, &r), LS_INVALID_ARGUMENT, "flow is NULL");
  EXPECT_STATUS(ls_flow_reset(nullptr), LS_INVALID_ARGUMENT, "flow is NULL");

  // None of the failures moved the handle on: the next good frame pairs with frame 0, at the
  // interval from frame 0's time.
  EXPECT_EQ(r.has_result, 0) << "failed calls write no result";
  ASSERT_EQ(ls_flow_feed(h.flow, &next, 1.02, nullptr, kNaN, &r), LS_OK) << ls_flow_last_error(h.flow);
  EXPECT_STREQ(ls_flow_last_error(h.flow), "");
  Direct direct("paper", {64, 48}, 0, 0, Backend::scalar);
  expect_same(r, direct.pipeline.process(frames[0].view(), frames[1].view(), 1.02 - 1.0, std::nullopt, 0), 0,
              1.02 - 1.0);
}

TEST(CApiStatus, NamesEveryStatus) {
  EXPECT_STREQ(ls_status_name(LS_OK), "LS_OK");
  EXPECT_STREQ(ls_status_name(LS_BAD_FRAME), "LS_BAD_FRAME");
  EXPECT_STREQ(ls_status_name(LS_INTERNAL), "LS_INTERNAL");
  EXPECT_STREQ(ls_status_name(static_cast<ls_status>(99)), "LS_UNKNOWN_STATUS");
}

// ---------------------------------------------------------------------------------------------
// Appearance: the model handle against judge_frame.

// A model of `format` with textons spread over the byte range, a regression, and (optionally)
// a Naive Bayes classifier with the roughness threshold.
Model make_model(PixelFormat format, int textons, int patch, bool with_nb) {
  Model m;
  m.dictionary.format = format;
  m.dictionary.textons = textons;
  m.dictionary.patch_size = patch;
  m.dictionary.values.resize(m.dictionary.texton_length() * static_cast<std::size_t>(textons));
  std::mt19937 rng(5);
  for (float& v : m.dictionary.values) v = static_cast<float>(rng() % 256);
  for (int k = 0; k < textons; ++k) m.regression.weights.push_back(0.05 * (k % 7) + 0.01 * k);
  m.regression.intercept = 0.02;
  m.params.format = format;
  m.params.patches_per_image = 30;
  if (with_nb) {
    std::vector<std::vector<float>> h;
    std::vector<bool> obstacle;
    for (int r = 0; r < 40; ++r) {
      std::vector<float> row(static_cast<std::size_t>(textons));
      float sum = 0;
      for (float& v : row) v = static_cast<float>(rng() % 100) + 1.0f;
      if (r % 2 == 0) row[0] += 150.0f;  // obstacles: more of texton 0
      for (float v : row) sum += v;
      for (float& v : row) v /= sum;
      h.push_back(row);
      obstacle.push_back(r % 2 == 0);
    }
    m.naive_bayes = NaiveBayes::train(h, obstacle);
    m.params.roughness_threshold = 0.2;
  }
  m.validate();
  return m;
}

struct ModelHandle {
  ls_model* model = nullptr;
  ~ModelHandle() { ls_model_destroy(model); }
};

// A test frame: a ris-downward frame when the data is there, else a rendered texture.
Image still_frame() {
  auto frames = ris_frames(1);
  if (!frames.empty()) return std::move(frames[0]);
  return test::textured_image(320, 240, 3);
}

// UYVY of `grey` with chroma that varies (U with x, V with y), in a buffer of stride 2 w + pad.
UyvyBuffer colour_uyvy(const Image& grey, std::size_t pad) {
  UyvyBuffer b = to_uyvy(grey, pad, 9);
  const std::size_t stride = b.frame.stride;
  for (int y = 0; y < grey.height(); ++y)
    for (int x = 0; x < grey.width(); ++x)
      b.bytes[y * stride + 2 * x] = static_cast<std::uint8_t>(x % 2 == 0 ? 64 + (x * 3) % 128 : 96 + (y * 5) % 128);
  return b;
}

ls_judge_options options_3x3(double height = 2.0) {
  ls_judge_options o;
  EXPECT_EQ(ls_judge_options_init(&o), LS_OK);
  o.grid_rows = 3;
  o.grid_cols = 3;
  o.height_m = height;
  return o;
}

JudgeParams params_3x3(double height = 2.0) {
  JudgeParams p;
  p.grid_rows = 3;
  p.grid_cols = 3;
  p.height_m = height;
  p.camera = io::load_preset("paper").camera;  // what landsight predict uses
  return p;
}

int tri(const std::optional<bool>& b) { return b ? (*b ? 1 : 0) : LS_UNKNOWN; }

void expect_same_judgement(const ls_judgement& c, const Judgement& d, const char* what) {
  EXPECT_EQ(c.eps_hat, d.eps_hat) << what;
  EXPECT_EQ(c.entropy, d.entropy) << what;
  EXPECT_EQ(c.patches, static_cast<int>(d.patches)) << what;
  EXPECT_EQ(c.obstacle, tri(d.obstacle)) << what;
  if (d.novelty) {
    EXPECT_EQ(c.novelty, *d.novelty) << what;
  } else {
    EXPECT_TRUE(std::isnan(c.novelty)) << what;
  }
}

// Every field of the C result against the library's, cells included.
void expect_same(ls_model* model, const ls_frame_judgement& c, const FrameJudgement& d, const JudgeParams& p) {
  expect_same_judgement(c.whole, d.whole, "whole frame");
  if (d.threshold) {
    EXPECT_EQ(c.threshold, *d.threshold);
  } else {
    EXPECT_TRUE(std::isnan(c.threshold));
  }
  EXPECT_EQ(c.grid_rows, p.grid_rows);
  EXPECT_EQ(c.grid_cols, p.grid_cols);
  ASSERT_EQ(c.has_landing, d.landing ? 1 : 0);
  if (d.landing) {
    const GridChoice& g = *d.landing;
    EXPECT_EQ(c.landing.row, g.row);
    EXPECT_EQ(c.landing.col, g.col);
    EXPECT_EQ(c.landing.index, g.index);
    EXPECT_EQ(c.landing.safe, d.threshold ? (g.no_safe_cell ? 0 : 1) : LS_UNKNOWN);
    EXPECT_EQ(c.landing.eps_hat, g.value);
    EXPECT_EQ(c.landing.offset_x_px, g.offset_x_px);
    EXPECT_EQ(c.landing.offset_y_px, g.offset_y_px);
    EXPECT_EQ(c.landing.risk, g.risk);
    if (p.height_m) {
      EXPECT_EQ(c.landing.move_x_m, g.move_x_m);
      EXPECT_EQ(c.landing.move_y_m, g.move_y_m);
    } else {
      EXPECT_TRUE(std::isnan(c.landing.move_x_m));
      EXPECT_TRUE(std::isnan(c.landing.move_y_m));
    }
  }
  for (const CellJudgement& cell : d.cells) {
    ls_judgement cj{};
    ASSERT_EQ(ls_judge_cell(model, cell.row, cell.col, &cj), LS_OK) << ls_model_last_error(model);
    expect_same_judgement(cj, cell.judgement, "cell");
  }
}

ls_model* load(const Model& m, const test::TempDir& tmp, const char* backend = "scalar") {
  const fs::path path = tmp.path() / "m.lsm";
  save_model(m, path);
  ls_model* h = nullptr;
  EXPECT_EQ(ls_model_load(path.c_str(), backend, &h), LS_OK) << ls_last_error();
  return h;
}

TEST(CApiJudge, GreyModelEqualsJudgeFrameOnGreyAndOnUyvyLuma) {
  const Image img = still_frame();
  const Model m = make_model(PixelFormat::grey, 12, 5, true);
  test::TempDir tmp;
  ModelHandle h{load(m, tmp)};
  ASSERT_NE(h.model, nullptr);
  ls_model_info info{};
  ASSERT_EQ(ls_model_get_info(h.model, &info), LS_OK);
  EXPECT_EQ(info.format, LS_MODEL_GREY);
  EXPECT_EQ(info.textons, 12);
  EXPECT_EQ(info.patch_size, 5);
  EXPECT_EQ(info.patches_per_image, 30);
  EXPECT_EQ(info.has_classifier, 1);
  EXPECT_EQ(info.has_threshold, 1);
  EXPECT_EQ(info.threshold, 0.2);

  const FrameJudgement d = judge_frame(m, img.view(), params_3x3());
  EXPECT_GT(d.whole.entropy, 0.0) << "the classifier is used";
  const GreyBuffer g = padded_grey(img, 4);
  ls_frame_judgement c{};
  const ls_judge_options o = options_3x3();
  ASSERT_EQ(ls_judge(h.model, &g.frame, &o, &c), LS_OK) << ls_model_last_error(h.model);
  EXPECT_STREQ(ls_model_last_error(h.model), "");
  expect_same(h.model, c, d, params_3x3());

  const UyvyBuffer u = colour_uyvy(img, 10);
  ls_frame_judgement cu{};
  ASSERT_EQ(ls_judge(h.model, &u.frame, &o, &cu), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, cu, d, params_3x3());

  // The landing rule: 0.5 by default (the landsight preset's), 0 = the paper's lowest cell.
  EXPECT_EQ(o.neighbour_weight, 0.5);
  ls_judge_options paper = o;
  paper.neighbour_weight = 0.0;
  JudgeParams lowest = params_3x3();
  lowest.neighbour_weight = 0.0;
  ls_frame_judgement cp{};
  ASSERT_EQ(ls_judge(h.model, &g.frame, &paper, &cp), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, cp, judge_frame(m, img.view(), lowest), lowest);
  EXPECT_EQ(cp.landing.risk, cp.landing.eps_hat);
}

TEST(CApiJudge, UyvyModelTakesUyvyFramesAsTheyAre) {
  const Image img = still_frame();
  const Model m = make_model(PixelFormat::uyvy, 10, 6, true);
  test::TempDir tmp;
  ModelHandle h{load(m, tmp, nullptr)};
  ASSERT_NE(h.model, nullptr);
  const UyvyBuffer u = colour_uyvy(img, 6);
  const ImageView view{u.frame.data, u.frame.width, u.frame.height, 2, static_cast<std::ptrdiff_t>(u.frame.stride)};
  // Options beside the defaults: every position, another threshold, no height.
  JudgeParams p = params_3x3();
  p.every_position = true;
  p.threshold = 0.3;
  p.height_m.reset();
  ls_judge_options o = options_3x3(kNaN);
  o.patches = LS_EVERY_POSITION;
  o.threshold = 0.3;
  ls_frame_judgement c{};
  ASSERT_EQ(ls_judge(h.model, &u.frame, &o, &c), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, c, judge_frame(m, view, p), p);
  EXPECT_EQ(c.threshold, 0.3);
  // K patches with another seed.
  p = params_3x3();
  p.patches = 7;
  p.seed = 42;
  o = options_3x3();
  o.patches = 7;
  o.seed = 42;
  ASSERT_EQ(ls_judge(h.model, &u.frame, &o, &c), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, c, judge_frame(m, view, p), p);
  EXPECT_EQ(c.whole.patches, 7);
}

TEST(CApiJudge, YuvModelFromUyvyEqualsJudgeFrameOnTheConvertedFrame) {
  const Image img = still_frame();
  const Model m = make_model(PixelFormat::yuv, 8, 4, false);
  test::TempDir tmp;
  ModelHandle h{load(m, tmp)};
  ASSERT_NE(h.model, nullptr);
  const UyvyBuffer u = colour_uyvy(img, 2);
  const Image yuv = io::uyvy_to_yuv({u.frame.data, u.frame.width, u.frame.height, 2,
                                     static_cast<std::ptrdiff_t>(u.frame.stride)});
  ls_frame_judgement c{};
  // No grid, defaults (options NULL); no threshold in the model: obstacle unknown.
  ASSERT_EQ(ls_judge(h.model, &u.frame, nullptr, &c), LS_OK) << ls_model_last_error(h.model);
  JudgeParams p;
  p.camera = io::load_preset("paper").camera;
  const FrameJudgement d = judge_frame(m, yuv.view(), p);
  expect_same(h.model, c, d, p);
  EXPECT_EQ(c.whole.obstacle, LS_UNKNOWN);
  EXPECT_EQ(c.whole.entropy, 0.0) << "no classifier";
  EXPECT_EQ(c.has_landing, 0);
  ls_judgement cell{};
  EXPECT_EQ(ls_judge_cell(h.model, 0, 0, &cell), LS_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ls_model_last_error(h.model)).find("had no grid"), std::string::npos);
  // A grid without a threshold: the lowest cell, its safety unknown.
  const ls_judge_options o = options_3x3();
  ASSERT_EQ(ls_judge(h.model, &u.frame, &o, &c), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, c, judge_frame(m, yuv.view(), params_3x3()), params_3x3());
  EXPECT_EQ(c.landing.safe, LS_UNKNOWN);
}

TEST(CApiJudge, FlownOnBoardModelOnRealFrame) {
  const std::string ssl = test::shared_data("paparazzi-ssl");
  const auto frames = ris_frames(1);
  if (ssl.empty() || frames.empty()) GTEST_SKIP() << "shared/data/paparazzi-ssl or ris-downward is absent";
  const Model m = import_paparazzi(fs::path(ssl) / "Dictionary_00000.dat", fs::path(ssl) / "LinearMap_00000.dat");
  test::TempDir tmp;
  ModelHandle h{load(m, tmp, "auto")};
  ASSERT_NE(h.model, nullptr);
  const UyvyBuffer u = to_uyvy(frames[0], 0, 1);
  const ImageView view{u.frame.data, u.frame.width, u.frame.height, 2, static_cast<std::ptrdiff_t>(u.frame.stride)};
  ls_judge_options o = options_3x3(1.0);
  o.threshold = 0.5;
  JudgeParams p = params_3x3(1.0);
  p.threshold = 0.5;
  ls_frame_judgement c{};
  ASSERT_EQ(ls_judge(h.model, &u.frame, &o, &c), LS_OK) << ls_model_last_error(h.model);
  expect_same(h.model, c, judge_frame(m, view, p), p);
  std::cout << "on-board model, ris frame 600: eps_hat " << c.whole.eps_hat << ", landing cell (" << c.landing.row
            << ", " << c.landing.col << ")\n";
}

TEST(CApiJudgeBadInput, Load) {
  test::TempDir tmp;
  ls_model* model = nullptr;
  EXPECT_STATUS(ls_model_load(nullptr, nullptr, &model), LS_INVALID_ARGUMENT, "path is NULL");
  EXPECT_STATUS(ls_model_load("m.lsm", nullptr, nullptr), LS_INVALID_ARGUMENT, "out is NULL");
  EXPECT_STATUS(ls_model_load("", nullptr, &model), LS_INVALID_ARGUMENT, "path is empty");
  const std::string missing = tmp / "missing.lsm";
  EXPECT_STATUS(ls_model_load(missing.c_str(), nullptr, &model), LS_IO_ERROR, "cannot read model '" + missing + "'");
  test::write_text(tmp.path() / "text.lsm", "hello, not a model\n");
  EXPECT_STATUS(ls_model_load((tmp / "text.lsm").c_str(), nullptr, &model), LS_BAD_MODEL, "not a landsight model");
  const std::string bytes = serialize_model(make_model(PixelFormat::grey, 4, 3, false));
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x40);
  test::write_text(tmp.path() / "flipped.lsm", flipped);
  EXPECT_STATUS(ls_model_load((tmp / "flipped.lsm").c_str(), nullptr, &model), LS_BAD_MODEL, "checksum");
  test::write_text(tmp.path() / "short.lsm", bytes.substr(0, bytes.size() - 9));
  EXPECT_STATUS(ls_model_load((tmp / "short.lsm").c_str(), nullptr, &model), LS_BAD_MODEL, "truncated");
  test::write_text(tmp.path() / "good.lsm", bytes);
  EXPECT_STATUS(ls_model_load((tmp / "good.lsm").c_str(), "warp9", &model), LS_INVALID_ARGUMENT, "warp9");
  EXPECT_EQ(model, nullptr) << "no failed load hands out a handle";
  EXPECT_STATUS(ls_model_get_info(nullptr, nullptr), LS_INVALID_ARGUMENT, "model is NULL");
  EXPECT_STATUS(ls_judge_options_init(nullptr), LS_INVALID_ARGUMENT, "options is NULL");
  ls_model_destroy(nullptr);  // a no-op
}

TEST(CApiJudgeBadInput, Judge) {
  test::TempDir tmp;
  const Image img = test::textured_image(64, 48, 2);
  ModelHandle uyvy{load(make_model(PixelFormat::uyvy, 6, 6, false), tmp)};
  ModelHandle bgr{load(make_model(PixelFormat::bgr, 6, 6, false), tmp)};
  ModelHandle grey{load(make_model(PixelFormat::grey, 6, 6, true), tmp)};
  ASSERT_TRUE(uyvy.model && bgr.model && grey.model);
  const ls_frame g = grey_frame(img);
  const UyvyBuffer u = to_uyvy(img, 0, 3);
  ls_frame_judgement out{};
  ls_judge_options o = options_3x3();

  EXPECT_STATUS(ls_judge(nullptr, &g, &o, &out), LS_INVALID_ARGUMENT, "model is NULL");
  EXPECT_STATUS(ls_judge(grey.model, nullptr, &o, &out), LS_INVALID_ARGUMENT, "frame is NULL");
  EXPECT_STATUS(ls_judge(grey.model, &g, &o, nullptr), LS_INVALID_ARGUMENT, "out is NULL");
  ls_frame f = g;
  f.stride = 10;
  EXPECT_STATUS(ls_judge(grey.model, &f, &o, &out), LS_INVALID_ARGUMENT, "stride 10 bytes");
  EXPECT_STATUS(ls_judge(uyvy.model, &g, &o, &out), LS_BAD_FRAME, "uyvy model: a grey frame has no colour");
  EXPECT_STATUS(ls_judge(bgr.model, &g, &o, &out), LS_BAD_FRAME, "bgr model");
  EXPECT_STATUS(ls_judge(bgr.model, &u.frame, &o, &out), LS_BAD_FRAME, "a UYVY frame cannot feed it");
  EXPECT_NE(std::string(ls_model_last_error(bgr.model)).find("cannot feed"), std::string::npos);
  f = g;
  f.width = 4;  // below the 6 px patch
  EXPECT_STATUS(ls_judge(grey.model, &f, nullptr, &out), LS_BAD_FRAME, "smaller than the model's 6x6 px patch");
  f = g;
  f.width = 16;  // 3 columns of 5 px < 6 px
  EXPECT_STATUS(ls_judge(grey.model, &f, &o, &out), LS_BAD_FRAME, "cells of 5x16 px are smaller");

  // Good call first: failures after it leave its judgement readable.
  ASSERT_EQ(ls_judge(grey.model, &g, &o, &out), LS_OK) << ls_model_last_error(grey.model);
  ls_judgement cell{};
  ASSERT_EQ(ls_judge_cell(grey.model, 2, 1, &cell), LS_OK);
  const ls_judgement before = cell;

  auto bad_option = [&](ls_judge_options opt, const std::string& fragment) {
    ls_frame_judgement untouched{};
    untouched.whole.patches = -7;
    EXPECT_STATUS(ls_judge(grey.model, &g, &opt, &untouched), LS_INVALID_ARGUMENT, fragment);
    EXPECT_EQ(untouched.whole.patches, -7) << "a failed call writes no result";
  };
  ls_judge_options b = o;
  b.grid_cols = 0;
  bad_option(b, "grid 3x0 is invalid");
  b = o;
  b.neighbour_weight = -0.5;
  bad_option(b, "neighbour_weight -0.5 is invalid");
  b.neighbour_weight = std::numeric_limits<double>::quiet_NaN();
  bad_option(b, "neighbour_weight nan is invalid");
  b = o;
  b.grid_rows = -1;
  bad_option(b, "grid -1x3");
  b = o;
  b.patches = -2;
  bad_option(b, "patches -2 is invalid");
  b = o;
  b.threshold = INFINITY;
  bad_option(b, "threshold inf is invalid");
  b = o;
  b.height_m = -1;
  bad_option(b, "height_m -1 is invalid");
  b = o;
  b.fx = 0;
  bad_option(b, "camera.fx");
  b = o;
  b.cy = kNaN;
  bad_option(b, "camera.cy");

  ASSERT_EQ(ls_judge_cell(grey.model, 2, 1, &cell), LS_OK);
  EXPECT_EQ(std::memcmp(&cell, &before, sizeof cell), 0) << "the last good judgement is kept";
  EXPECT_STATUS(ls_judge_cell(grey.model, 3, 0, &cell), LS_INVALID_ARGUMENT, "cell (3, 0) is outside the last judgement's 3x3 grid");
  EXPECT_STATUS(ls_judge_cell(grey.model, 0, 0, nullptr), LS_INVALID_ARGUMENT, "out is NULL");
  EXPECT_STATUS(ls_judge_cell(uyvy.model, 0, 0, &cell), LS_INVALID_ARGUMENT, "no judgement yet");
}

}  // namespace
}  // namespace landsight
