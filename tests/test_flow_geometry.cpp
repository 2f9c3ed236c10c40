// De-rotation against flow made by actually rotating 3D rays (an independent check of the sign
// and axis convention of camera.h), and the eq. 8 roughness threshold against hand values.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "landsight/error.h"
#include "landsight/flow_geometry.h"

namespace landsight {
namespace {

Intrinsics camera_320x240() { return Intrinsics{}.resolved(320, 240); }

std::vector<FlowVector> grid_points() {
  std::vector<FlowVector> out;
  for (int py = 0; py < 240; py += 20)
    for (int px = 0; px < 320; px += 20)
      out.push_back({static_cast<float>(px), static_cast<float>(py), 0.0f, 0.0f});
  return out;
}

// Flow of static ground points at height h for a camera that turns by rates*dt (rotation about
// the camera axes, the rotation vector integrated exactly with Eigen::AngleAxis) and moves by
// velocity*dt, both expressed in the first camera frame: a point P (camera 1) is at
// R^T (P - T) in camera 2. No small-angle formula is used here.
std::vector<FlowVector> rendered_flow(const GyroRates& w, const Eigen::Vector3d& velocity,
                                      double height, double dt) {
  const Intrinsics cam = camera_320x240();
  const Eigen::Vector3d omega(w.wx, w.wy, w.wz);
  const double angle = omega.norm() * dt;
  const Eigen::Matrix3d rot =
      angle > 0 ? Eigen::AngleAxisd(angle, omega.normalized()).toRotationMatrix()
                : Eigen::Matrix3d::Identity();
  std::vector<FlowVector> flow = grid_points();
  for (FlowVector& f : flow) {
    const double x = (f.x - cam.cx) / cam.fx, y = (f.y - cam.cy) / cam.fy;
    const Eigen::Vector3d p = Eigen::Vector3d(x, y, 1.0) * height;  // level ground, z = h
    const Eigen::Vector3d q = rot.transpose() * (p - velocity * dt);
    f.u = static_cast<float>((q.x() / q.z() - x) * cam.fx);
    f.v = static_cast<float>((q.y() / q.z() - y) * cam.fy);
  }
  return flow;
}

double max_abs_flow(const std::vector<FlowVector>& flow) {
  double m = 0;
  for (const auto& f : flow) m = std::max({m, std::abs(double{f.u}), std::abs(double{f.v})});
  return m;
}

double max_difference(const std::vector<FlowVector>& a, const std::vector<FlowVector>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max({m, std::abs(double{a[i].u} - b[i].u), std::abs(double{a[i].v} - b[i].v)});
  return m;
}

TEST(Derotate, PureRotationLeavesNoFlow) {
  const GyroRates w{0.4, -0.3, 0.5};  // rad/s: a brisk manoeuvre
  const double dt = 1.0 / 60.0;
  double previous = 0;
  for (double scale : {1.0, 0.5}) {
    std::vector<FlowVector> flow = rendered_flow(w, Eigen::Vector3d::Zero(), 2.0, dt * scale);
    const double before = max_abs_flow(flow);
    derotate(flow, w, dt * scale, camera_320x240());
    const double after = max_abs_flow(flow);
    std::printf("[ derotate ] dt %.4f: rotational flow up to %.3f px, residual %.2e px\n",
                dt * scale, before, after);
    // A wrong sign or axis would leave ~2x the flow; what remains is the second-order term of
    // the small-angle formula, ~(|w| dt)^2 * f ~ 0.02 px at the full rate.
    EXPECT_GT(before, 2.0);
    EXPECT_LT(after, 0.03);
    if (scale == 0.5) {
      // Halving the angle divides the residual by ~4: the formula is exact to first order.
      EXPECT_LT(after, previous / 3.0);
    }
    previous = after;
  }
}

TEST(Derotate, EachAxisAlone) {
  // One axis at a time so that a swapped axis cannot be compensated by another.
  const double dt = 1.0 / 60.0;
  for (const GyroRates& w : {GyroRates{0.5, 0, 0}, GyroRates{0, 0.5, 0}, GyroRates{0, 0, 0.5}}) {
    std::vector<FlowVector> flow = rendered_flow(w, Eigen::Vector3d::Zero(), 2.0, dt);
    derotate(flow, w, dt, camera_320x240());
    EXPECT_LT(max_abs_flow(flow), 0.02) << w.wx << " " << w.wy << " " << w.wz;
  }
}

TEST(Derotate, RotationPlusTranslationLeavesTranslation) {
  const GyroRates w{0.3, 0.4, -0.6};
  const Eigen::Vector3d velocity(1.0, -0.5, 0.4);  // m/s, sideways and descending
  const double h = 2.0;
  double previous = 0;
  for (double dt : {1.0 / 60.0, 1.0 / 120.0}) {
    std::vector<FlowVector> flow = rendered_flow(w, velocity, h, dt);
    const std::vector<FlowVector> translation = rendered_flow({}, velocity, h, dt);
    derotate(flow, w, dt, camera_320x240());
    const double deviation = max_difference(flow, translation);
    std::printf("[ derotate ] dt %.4f: translation up to %.3f px kept within %.2e px\n", dt,
                max_abs_flow(translation), deviation);
    EXPECT_GT(max_abs_flow(translation), 0.8);
    // What remains is second order: the rotation's own (|w| dt)^2 f term and the cross terms
    // rotation x translation, ~|w| dt * (translational flow) ~ 0.05 px at 60 fps here.
    EXPECT_LT(deviation, 0.1);
    if (dt < 1.0 / 60.0) {
      EXPECT_LT(deviation, previous / 3.0);  // shrinks as dt^2
    }
    previous = deviation;
  }
}

TEST(Derotate, ZeroRatesChangeNothingAndBadInputThrows) {
  std::vector<FlowVector> flow = rendered_flow({}, Eigen::Vector3d(1, 0, 0), 2.0, 0.02);
  const std::vector<FlowVector> copy = flow;
  derotate(flow, {}, 0.02, camera_320x240());
  EXPECT_EQ(max_difference(flow, copy), 0.0);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto expect_error = [&](const GyroRates& w, double dt, const Intrinsics& cam, const char* what) {
    try {
      derotate(flow, w, dt, cam);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error({nan, 0, 0}, 0.02, camera_320x240(), "wx");
  expect_error({0, std::numeric_limits<double>::infinity(), 0}, 0.02, camera_320x240(), "wy");
  expect_error({0, 0, nan}, 0.02, camera_320x240(), "wz");
  expect_error({}, 0.0, camera_320x240(), "dt");
  expect_error({}, -0.01, camera_320x240(), "dt");
  expect_error({}, 0.02, Intrinsics{}, "cx");  // not resolved
}

TEST(RoughnessThreshold, MatchesHandComputedValue) {
  // du = V f dh / (h (h - dh)) / fps = 1 * 343.1211 * 0.03 / (2 * 1.97) / 60
  //    = 10.293633 / 3.94 / 60 = 2.6125972081218274 / 60 = 0.04354328680203046 px/frame.
  const RoughnessThresholdParams params;  // dh = 0.03 m
  EXPECT_NEAR(roughness_threshold(1.0, 2.0, 343.1211, 60.0, params), 0.04354328680203046, 1e-15);
  // Linear in V and in 1/fps; zero at standstill.
  EXPECT_NEAR(roughness_threshold(2.0, 2.0, 343.1211, 30.0, params), 4 * 0.04354328680203046,
              1e-14);
  EXPECT_EQ(roughness_threshold(0.0, 2.0, 343.1211, 60.0, params), 0.0);
  // dh = 0.1 m at h = 1 m, V = 0.5 m/s, f = 300 px, 25 fps: 0.5*300*0.1/(1*0.9)/25 = 2/3 px.
  EXPECT_NEAR(roughness_threshold(0.5, 1.0, 300.0, 25.0, RoughnessThresholdParams{0.1}),
              2.0 / 3.0, 1e-15);
}

TEST(RoughnessThreshold, BadValuesNameTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const RoughnessThresholdParams params;
  auto expect_error = [&](double v, double h, double f, double fps,
                          const RoughnessThresholdParams& p, const char* field) {
    try {
      roughness_threshold(v, h, f, fps, p);
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_error(1, 0.03, 343, 60, params, "height");  // h == dh
  expect_error(1, 0.01, 343, 60, params, "height");  // h < dh
  expect_error(1, nan, 343, 60, params, "height");
  expect_error(nan, 2, 343, 60, params, "speed");
  expect_error(-1, 2, 343, 60, params, "speed");
  expect_error(1, 2, 343, 0, params, "fps");
  expect_error(1, 2, 343, -60, params, "fps");
  expect_error(1, 2, 0, 60, params, "focal");
  expect_error(1, 2, 343, 60, RoughnessThresholdParams{0.0}, "dh");
}

}  // namespace
}  // namespace landsight
