// De-rotation of flow from gyro rates, and the roughness threshold from height (paper eq. 8).
#pragma once

#include <span>

#include "landsight/camera.h"
#include "landsight/fit.h"

namespace landsight {

// Body rates about the camera axes of camera.h, rad/s.
struct GyroRates {
  double wx = 0.0;
  double wy = 0.0;
  double wz = 0.0;
};

// Subtracts, in place, the rotational flow of Longuet-Higgins & Prazdny for rates `rates` over
// `dt` seconds: with (x, y) normalised,
//   u_rot = (x*y*wx - (1 + x^2)*wy + y*wz) * dt * fx,
//   v_rot = ((1 + y^2)*wx - x*y*wy - x*wz) * dt * fy.
// `camera` must be resolved. Throws Error for non-finite rates or dt <= 0.
void derotate(std::span<FlowVector> flow, const GyroRates& rates, double dt,
              const Intrinsics& camera);

struct RoughnessThresholdParams {
  double dh = 0.03;  // m: the smallest obstacle height to detect
  void validate() const;
};

// Paper eq. 8: du = V * f * dh / (h * (h - dh)) in px/s, divided by fps to give px per frame.
// speed V in m/s (>= 0), height h in m (> dh), focal length f in px, fps > 0. Throws Error
// naming the bad value otherwise.
double roughness_threshold(double speed, double height, double focal_px, double fps,
                           const RoughnessThresholdParams& params);

}  // namespace landsight
