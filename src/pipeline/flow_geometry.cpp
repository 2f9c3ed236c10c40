// De-rotation (METHOD.md stage 3) and the roughness threshold from height (paper eq. 8).
#include "landsight/flow_geometry.h"

#include <cmath>
#include <sstream>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {
// Same message style as params.cpp: "<where>.<field> = <value> is invalid: <allowed>".
// `allowed` is a const char* so that a passing check builds no string: derotate() runs inside
// FlowPipeline::process(), which must not allocate.
void check(bool ok, const char* field, double value, const char* allowed) {
  if (ok) return;
  std::ostringstream msg;
  msg << field << " = " << value << " is invalid: " << allowed;
  throw Error(msg.str());
}
}  // namespace

void derotate(std::span<FlowVector> flow, const GyroRates& rates, double dt,
              const Intrinsics& camera) {
  check(std::isfinite(rates.wx), "derotate.wx", rates.wx, "must be a finite rate in rad/s");
  check(std::isfinite(rates.wy), "derotate.wy", rates.wy, "must be a finite rate in rad/s");
  check(std::isfinite(rates.wz), "derotate.wz", rates.wz, "must be a finite rate in rad/s");
  check(std::isfinite(dt) && dt > 0, "derotate.dt", dt, "must be > 0 s");
  camera.validate();
  check(camera.cx >= 0, "derotate.camera.cx", camera.cx,
        "must be resolved (>= 0; use Intrinsics::resolved)");
  check(camera.cy >= 0, "derotate.camera.cy", camera.cy,
        "must be resolved (>= 0; use Intrinsics::resolved)");
  // Angles per frame, so the loop below is the header's formula with dt folded in.
  const double ax = rates.wx * dt, ay = rates.wy * dt, az = rates.wz * dt;
  for (FlowVector& f : flow) {
    const double x = (f.x - camera.cx) / camera.fx;
    const double y = (f.y - camera.cy) / camera.fy;
    const double u_rot = (x * y * ax - (1.0 + x * x) * ay + y * az) * camera.fx;
    const double v_rot = ((1.0 + y * y) * ax - x * y * ay - x * az) * camera.fy;
    f.u = static_cast<float>(f.u - u_rot);
    f.v = static_cast<float>(f.v - v_rot);
  }
}

double roughness_threshold(double speed, double height, double focal_px, double fps,
                           const RoughnessThresholdParams& params) {
  params.validate();
  check(std::isfinite(speed) && speed >= 0, "threshold.speed", speed, "must be >= 0 m/s");
  if (!(std::isfinite(height) && height > params.dh)) {
    const std::string allowed = "must be finite and > dh = " + std::to_string(params.dh) + " m";
    check(false, "threshold.height", height, allowed.c_str());
  }
  check(std::isfinite(focal_px) && focal_px > 0, "threshold.focal", focal_px, "must be > 0 px");
  check(std::isfinite(fps) && fps > 0, "threshold.fps", fps, "must be > 0 frames/s");
  const double per_second = speed * focal_px * params.dh / (height * (height - params.dh));
  return per_second / fps;
}

}  // namespace landsight
