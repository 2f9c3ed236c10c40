// The C API's flow handle: landsight::FlowPipeline over the frames fed one by one, configured
// and driven as `landsight flow` drives it over a sequence (src/cli/cmd_flow.cpp), so that the
// same frames, intervals and gyro rates give the same numbers.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "capi/capi_internal.h"
#include "io/preset_file.h"
#include "landsight/flow_pipeline.h"

struct ls_flow {
  std::string error;  // the last call's message
  landsight::FlowPipeline pipeline;
  landsight::Shape shape;
  double fps = 60.0;
  // The previous and the current frame, grey and packed: the caller's buffers are only read
  // during a call (an autopilot's camera reuses them), and a UYVY frame is reduced to its luma.
  std::vector<std::uint8_t> prev, next;
  bool have_prev = false;
  double prev_time = std::numeric_limits<double>::quiet_NaN();
  std::optional<landsight::GyroRates> prev_gyro;
  std::uint64_t next_index = 0;  // the index the next frame fed gets
  std::uint64_t prev_index = 0;
  ls_flow_result last{};
};

namespace landsight::capi {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool looks_like_path(const std::string& s) {
  return s.find('/') != std::string::npos || (s.size() > 5 && s.compare(s.size() - 5, 5, ".toml") == 0);
}

// The preset, its file checked first so that a missing file is an I/O error, not a bad preset.
io::Preset preset_of(const char* name) {
  const std::string arg = name == nullptr ? io::kDefaultPreset : name;
  if (arg.empty())
    fail(LS_BAD_PRESET, "preset name is empty (use \"landsight\", \"paper\", \"ardrone2\" or a .toml path)");
  if (looks_like_path(arg)) {
    std::ifstream in(arg, std::ios::binary);
    if (!in) fail(LS_IO_ERROR, "cannot read preset file '" + arg + "': " + std::strerror(errno));
  }
  return with_status(LS_BAD_PRESET, [&] {
    io::Preset p = io::load_preset(arg);
    p.validate();
    return p;
  });
}

// One intrinsic from the caller: 0 keeps the preset's value.
void override_intrinsic(double& field, double value, const char* name) {
  if (!std::isfinite(value)) {
    fail(LS_INVALID_ARGUMENT, std::string("camera->") + name + " is " + number_text(value) +
                                  ": must be finite (0 = the preset's value)");
  }
  if (value != 0) field = value;
}

void check_height(double height_m) {
  if (std::isnan(height_m)) return;
  if (!std::isfinite(height_m) || height_m <= 0) {
    fail(LS_INVALID_ARGUMENT, "height_m " + number_text(height_m) + " is invalid: must be > 0 m, or NaN = unknown");
  }
}

std::optional<GyroRates> gyro_of(const double* gyro) {
  if (gyro == nullptr) return std::nullopt;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(gyro[i])) {
      fail(LS_INVALID_ARGUMENT, "gyro[" + std::to_string(i) + "] is " + number_text(gyro[i]) +
                                    ": rates must be finite (rad/s), or pass NULL when unknown");
    }
  }
  return GyroRates{gyro[0], gyro[1], gyro[2]};
}

// The pair's rates from its two frames' (io::interval_gyro, what `landsight flow --log` uses).
std::optional<GyroRates> interval_gyro(const std::optional<GyroRates>& a, const std::optional<GyroRates>& b) {
  if (a && b) return GyroRates{(a->wx + b->wx) / 2, (a->wy + b->wy) / 2, (a->wz + b->wz) / 2};
  if (a) return a;
  return b;
}

// The frame's grey pixels, packed, into `out` (sized at create: no allocation here).
void copy_grey(const ls_frame& frame, std::vector<std::uint8_t>& out) {
  const auto w = static_cast<std::size_t>(frame.width);
  for (int y = 0; y < frame.height; ++y) {
    const std::uint8_t* s = frame.data + static_cast<std::size_t>(y) * frame.stride;
    std::uint8_t* d = out.data() + static_cast<std::size_t>(y) * w;
    if (frame.format == LS_PIXEL_GREY) {
      std::memcpy(d, s, w);
    } else {
      for (std::size_t x = 0; x < w; ++x) d[x] = s[2 * x + 1];
    }
  }
}

enum class Interval { timestamp, dt };

void feed(ls_flow& f, const ls_frame* frame, Interval kind, double t, const double* gyro_rates,
          double height_m, ls_flow_result* result) {
  check_frame(frame);
  if (frame->width != f.shape.width || frame->height != f.shape.height) {
    fail(LS_BAD_FRAME, "frame is " + std::to_string(frame->width) + "x" + std::to_string(frame->height) +
                           " px but the flow handle was created for " + std::to_string(f.shape.width) +
                           "x" + std::to_string(f.shape.height));
  }
  const std::optional<GyroRates> gyro = gyro_of(gyro_rates);
  check_height(height_m);
  double dt = 1.0 / f.fps;
  if (kind == Interval::timestamp) {
    if (std::isinf(t)) fail(LS_INVALID_ARGUMENT, "time_s is " + number_text(t) + ": must be finite s, or NaN = unknown");
    if (f.have_prev && !std::isnan(t) && !std::isnan(f.prev_time)) {
      dt = t - f.prev_time;
      if (!(dt > 0)) {
        fail(LS_INVALID_ARGUMENT, "time_s " + number_text(t) + " is not after the previous frame's " +
                                      number_text(f.prev_time) + " s (times must increase)");
      }
    }
  } else if (!std::isnan(t)) {
    if (!std::isfinite(t) || t <= 0) {
      fail(LS_INVALID_ARGUMENT, "dt_s " + number_text(t) + " is invalid: must be > 0 s, or NaN = 1/fps");
    }
    dt = t;
  }

  copy_grey(*frame, f.next);
  ls_flow_result r{};
  if (f.have_prev) {
    const int w = f.shape.width, h = f.shape.height;
    const GreyView prev{f.prev.data(), w, h, 1, w};
    const GreyView next{f.next.data(), w, h, 1, w};
    const FramePairFlow p = f.pipeline.process(prev, next, dt, interval_gyro(f.prev_gyro, gyro), f.prev_index);
    // The columns of `landsight flow`, from the function the command uses.
    const FlowRow row = flow_row(p);
    r.has_result = 1;
    r.valid = row.valid ? 1 : 0;
    r.frame = f.prev_index;
    r.corners = row.corners;
    r.tracked = row.tracked;
    r.inliers_u = row.inliers_u;
    r.inliers_v = row.inliers_v;
    r.eps_u = row.eps_u;
    r.eps_v = row.eps_v;
    r.eps = row.eps;
    r.divergence = row.div;
    r.dt = dt;
    r.approach_speed = row.valid && !std::isnan(height_m) ? r.divergence * height_m : kNaN;
  }
  // Nothing below throws: the handle moves on only when the call succeeds.
  f.prev.swap(f.next);
  f.have_prev = true;
  f.prev_time = kind == Interval::timestamp ? t : kNaN;
  f.prev_gyro = gyro;
  f.prev_index = f.next_index++;
  f.last = r;
  if (result != nullptr) *result = r;
}

}  // namespace
}  // namespace landsight::capi

using namespace landsight;
using namespace landsight::capi;

extern "C" {

ls_status ls_flow_create(const char* preset_name, const ls_camera* camera, const char* backend, ls_flow** out) {
  return guarded(nullptr, "ls_flow_create", [&] {
    require_pointer(out, "out");
    require_pointer(camera, "camera");
    io::Preset preset = preset_of(preset_name);
    const int min_side = std::max(7, preset.lk.window);  // FAST's border and the LK window
    if (camera->width < min_side || camera->height < min_side || camera->width > 65535 || camera->height > 65535) {
      fail(LS_INVALID_ARGUMENT, "camera size " + std::to_string(camera->width) + "x" + std::to_string(camera->height) +
                                    " px is invalid: the flow pipeline needs at least " + std::to_string(min_side) +
                                    "x" + std::to_string(min_side) + " px (FAST border and the LK window of preset '" +
                                    preset.name + "'), at most 65535 per side");
    }
    override_intrinsic(preset.camera.fx, camera->fx, "fx");
    override_intrinsic(preset.camera.fy, camera->fy, "fy");
    override_intrinsic(preset.camera.cx, camera->cx, "cx");
    override_intrinsic(preset.camera.cy, camera->cy, "cy");
    with_status(LS_INVALID_ARGUMENT, [&] { preset.camera.validate(); });

    FlowConfig config;
    config.fast_backend = stage_backend("fast", backend);
    config.lk_backend = stage_backend("lk", backend);
    config.fit_backend = stage_backend("fit", backend);
    config.fast = preset.fast;
    config.select = preset.select;
    config.lk = preset.lk;
    config.fit = preset.fit;
    config.seed = 1;
    const Shape shape{camera->width, camera->height};
    const int capacity = preset.select.max_corners > 0 ? preset.select.max_corners : shape.width * shape.height;
    config.lk.max_points = std::max(config.lk.max_points, capacity);
    config.fit.max_points = std::max(config.fit.max_points, capacity);
    config.camera = preset.camera.resolved(shape.width, shape.height);

    auto flow = std::make_unique<ls_flow>();
    // A backend that is compiled in and available but fails to start (an OpenCL device that
    // refuses the program) is reported as unavailable too.
    with_status(LS_BACKEND_UNAVAILABLE, [&] { flow->pipeline.configure(shape, config); });
    flow->shape = shape;
    flow->fps = preset.fps;
    const auto pixels = static_cast<std::size_t>(shape.width) * static_cast<std::size_t>(shape.height);
    flow->prev.assign(pixels, 0);
    flow->next.assign(pixels, 0);
    *out = flow.release();
  });
}

void ls_flow_destroy(ls_flow* flow) { delete flow; }

ls_status ls_flow_feed(ls_flow* flow, const ls_frame* frame, double time_s, const double* gyro, double height_m,
                       ls_flow_result* result) {
  return guarded(flow ? &flow->error : nullptr, "ls_flow_feed", [&] {
    require_pointer(flow, "flow");
    feed(*flow, frame, Interval::timestamp, time_s, gyro, height_m, result);
  });
}

ls_status ls_flow_feed_dt(ls_flow* flow, const ls_frame* frame, double dt_s, const double* gyro, double height_m,
                          ls_flow_result* result) {
  return guarded(flow ? &flow->error : nullptr, "ls_flow_feed_dt", [&] {
    require_pointer(flow, "flow");
    feed(*flow, frame, Interval::dt, dt_s, gyro, height_m, result);
  });
}

ls_status ls_flow_get_result(const ls_flow* flow, ls_flow_result* result) {
  ls_flow* f = const_cast<ls_flow*>(flow);  // only its message changes
  return guarded(f ? &f->error : nullptr, "ls_flow_get_result", [&] {
    require_pointer(flow, "flow");
    require_pointer(result, "result");
    *result = flow->last;
  });
}

ls_status ls_flow_reset(ls_flow* flow) {
  return guarded(flow ? &flow->error : nullptr, "ls_flow_reset", [&] {
    require_pointer(flow, "flow");
    flow->have_prev = false;
    flow->prev_time = kNaN;
    flow->prev_gyro.reset();
    flow->last = ls_flow_result{};
  });
}

const char* ls_flow_last_error(const ls_flow* flow) {
  return flow == nullptr ? ls_last_error() : flow->error.c_str();
}

}  // extern "C"
