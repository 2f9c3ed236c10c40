// Reference tests of fit/scalar against flow fields known in closed form (DESIGN.md: "a known
// flow field plus outliers for the fit"), plus the shared RANSAC sample drawing; and every other
// CPU port (stage_ports("fit")) against scalar: the same winner, so identical inlier sets and
// (by design of the shared driver, simd/fit_driver.h) bit-identical numbers, which implies the
// contract's 1e-5 relative.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "core/ransac_samples.h"
#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/fit.h"
#include "simd/fit_driver.h"
#include "test_support.h"

namespace landsight {
namespace {

// Default AR.Drone 2 focal lengths, resolved for 320x240.
Intrinsics camera_320x240() { return Intrinsics{}.resolved(320, 240); }

// Motion of a downward camera over a (possibly tilted) ground plane, and the flow it causes.
// With 1/Z = c + a*x + b*y along the ray (x, y) (level ground at height h: c = 1/h, a = b = 0),
// the instantaneous translational flow in normalised units is ((x*Vz - Vx)/Z, (y*Vz - Vy)/Z);
// a yaw rate wz adds (y*wz, -x*wz). Multiplied by dt and by fx, fy this is the model of fit.h.
struct PlaneMotion {
  double vx = 0, vy = 0, vz = 0;  // m/s, camera frame
  double c = 0.5, a = 0, b = 0;   // inverse depth plane, 1/m
  double wz = 0;                  // rad/s
  double dt = 1.0 / 30.0;
};

// The parameters the model should recover, in the term order of fit.h.
void expected_params(const PlaneMotion& m, const Intrinsics& cam, std::array<double, 5>& pu,
                     std::array<double, 5>& pv) {
  const double su = cam.fx * m.dt, sv = cam.fy * m.dt;
  // u = (x Vz - Vx)(c + a x + b y) + y wz = -Vx c + x (Vz c - Vx a) + y (-Vx b + wz)
  //     + x^2 Vz a + xy Vz b
  pu = {-m.vx * m.c * su, (m.vz * m.c - m.vx * m.a) * su, (-m.vx * m.b + m.wz) * su,
        m.vz * m.a * su, m.vz * m.b * su};
  // v = (y Vz - Vy)(c + a x + b y) - x wz = -Vy c + x (-Vy a - wz) + y (Vz c - Vy b)
  //     + y^2 Vz b + xy Vz a
  pv = {-m.vy * m.c * sv, (-m.vy * m.a - m.wz) * sv, (m.vz * m.c - m.vy * m.b) * sv,
        m.vz * m.b * sv, m.vz * m.a * sv};
}

// The flow evaluated straight from the motion (not from the parameters above), so that the
// test also checks the term bookkeeping.
FlowVector plane_flow(const PlaneMotion& m, const Intrinsics& cam, float px, float py) {
  const double x = (px - cam.cx) / cam.fx, y = (py - cam.cy) / cam.fy;
  const double inv_z = m.c + m.a * x + m.b * y;
  const double un = ((x * m.vz - m.vx) * inv_z + y * m.wz) * m.dt;
  const double vn = ((y * m.vz - m.vy) * inv_z - x * m.wz) * m.dt;
  return {px, py, static_cast<float>(un * cam.fx), static_cast<float>(vn * cam.fy)};
}

// Integer pixel positions spread over the image (exact in float).
std::vector<FlowVector> positions(int n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<FlowVector> out(static_cast<std::size_t>(n));
  for (auto& f : out) {
    f.x = static_cast<float>(10 + rng.below(300));
    f.y = static_cast<float>(10 + rng.below(220));
  }
  return out;
}

struct Scene {
  std::vector<FlowVector> flow;
  std::vector<bool> outlier;
  double expected_eps_u = 0;  // mean |displacement| of the outliers over all N, computed here
  double expected_eps_v = 0;
  std::array<double, 5> pu{}, pv{};
};

// 40 points, every 5th displaced by 3..6 px in u and in v with random signs: 20 % outliers
// that no model through the inliers can take for inliers at a 0.5 px threshold.
Scene make_scene(const PlaneMotion& m, bool with_outliers, std::uint64_t seed = 7) {
  const Intrinsics cam = camera_320x240();
  Scene s;
  expected_params(m, cam, s.pu, s.pv);
  s.flow = positions(40, seed);
  s.outlier.assign(s.flow.size(), false);
  Rng rng(seed * 31 + 1);
  double sum_u = 0, sum_v = 0;
  for (std::size_t i = 0; i < s.flow.size(); ++i) {
    s.flow[i] = plane_flow(m, cam, s.flow[i].x, s.flow[i].y);
    if (!with_outliers || i % 5 != 2) continue;
    s.outlier[i] = true;
    const float du = static_cast<float>((3.0 + 3.0 * rng.uniform()) * (rng.below(2) ? 1 : -1));
    const float dv = static_cast<float>((3.0 + 3.0 * rng.uniform()) * (rng.below(2) ? 1 : -1));
    // The displacement actually stored, after float rounding, is what the fit sees.
    const float u0 = s.flow[i].u, v0 = s.flow[i].v;
    s.flow[i].u = u0 + du;
    s.flow[i].v = v0 + dv;
    sum_u += std::abs(static_cast<double>(s.flow[i].u) - u0);
    sum_v += std::abs(static_cast<double>(s.flow[i].v) - v0);
  }
  s.expected_eps_u = sum_u / static_cast<double>(s.flow.size());
  s.expected_eps_v = sum_v / static_cast<double>(s.flow.size());
  return s;
}

PlaneMotion quadratic_motion() {
  // Lateral and descending motion over ground tilted by ~8 degrees: every term is non-zero.
  PlaneMotion m;
  m.vx = 0.8;
  m.vy = -0.5;
  m.vz = 0.6;
  m.c = 0.5;
  m.a = 0.07;
  m.b = -0.1;
  return m;
}

PlaneMotion linear_motion() {
  // Level ground plus a yaw rate: the flow is exactly linear in (x, y).
  PlaneMotion m;
  m.vx = -0.6;
  m.vy = 0.9;
  m.vz = -0.4;
  m.c = 1.0 / 1.5;
  m.wz = 0.3;
  return m;
}

std::unique_ptr<FitStage> configured_fit(FlowModel model, int hypotheses = 30) {
  auto fit = make_fit(Backend::scalar);
  FitParams p;
  p.model = model;
  p.hypotheses = hypotheses;
  p.max_points = 64;
  fit->configure(camera_320x240(), p);
  return fit;
}

double model_value(FlowModel model, const std::array<double, 5>& p, double x, double y,
                   bool is_u) {
  double r = p[0] + p[1] * x + p[2] * y;
  if (model == FlowModel::quadratic) r += p[3] * (is_u ? x * x : y * y) + p[4] * x * y;
  return r;
}

// Parameter tolerance: the flow is stored in float (relative rounding 6e-8 on |u| <= ~15 px),
// which moves the least-squares solution by ~1e-5 px per unit term at most; 1e-4 px leaves
// margin and is far below what one wrong inlier would cause (> 0.05 px).
constexpr double kParamTolerance = 1e-4;

void expect_recovers(const FitResult& r, const Scene& s, FlowModel model, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(r.valid);
  const int terms = fit_terms(model);
  double worst = 0;
  for (int k = 0; k < 5; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double eu = k < terms ? s.pu[i] : 0.0, ev = k < terms ? s.pv[i] : 0.0;
    EXPECT_NEAR(r.pu[i], eu, kParamTolerance) << "pu[" << k << "]";
    EXPECT_NEAR(r.pv[i], ev, kParamTolerance) << "pv[" << k << "]";
    worst = std::max({worst, std::abs(r.pu[i] - eu), std::abs(r.pv[i] - ev)});
  }
  // The inlier sets, recomputed from the returned model, are exactly the non-outliers, and
  // their sizes are the reported counts.
  const Intrinsics cam = camera_320x240();
  int expected_inliers = 0;
  for (std::size_t i = 0; i < s.flow.size(); ++i) {
    const FlowVector& f = s.flow[i];
    const double x = (f.x - cam.cx) / cam.fx, y = (f.y - cam.cy) / cam.fy;
    const bool in_u = std::abs(f.u - model_value(model, r.pu, x, y, true)) < 0.5;
    const bool in_v = std::abs(f.v - model_value(model, r.pv, x, y, false)) < 0.5;
    EXPECT_EQ(in_u, !s.outlier[i]) << "point " << i;
    EXPECT_EQ(in_v, !s.outlier[i]) << "point " << i;
    expected_inliers += s.outlier[i] ? 0 : 1;
  }
  EXPECT_EQ(r.points, static_cast<int>(s.flow.size()));
  EXPECT_EQ(r.inliers_u, expected_inliers);
  EXPECT_EQ(r.inliers_v, expected_inliers);
  // Inliers have residual ~1e-6 px (float data), so eps is the outliers' mean displacement.
  EXPECT_NEAR(r.eps_u, s.expected_eps_u, 1e-5);
  EXPECT_NEAR(r.eps_v, s.expected_eps_v, 1e-5);
  EXPECT_DOUBLE_EQ(r.eps, r.eps_u + r.eps_v);
  std::printf("[ %s ] worst parameter deviation %.3g px, eps_u %.9f (expected %.9f)\n", what,
              worst, r.eps_u, s.expected_eps_u);
}

TEST(FitScalar, ReportsItsName) {
  EXPECT_EQ(make_fit(Backend::scalar)->name(), "fit/scalar");
}

TEST(FitScalar, RecoversQuadraticFieldWithOutliers) {
  const Scene s = make_scene(quadratic_motion(), true);
  auto fit = configured_fit(FlowModel::quadratic);
  expect_recovers(fit->run(s.flow, 1), s, FlowModel::quadratic, "quadratic");
}

TEST(FitScalar, RecoversLinearFieldWithOutliers) {
  const Scene s = make_scene(linear_motion(), true);
  auto fit = configured_fit(FlowModel::linear);
  expect_recovers(fit->run(s.flow, 1), s, FlowModel::linear, "linear");
}

TEST(FitScalar, ExactDataHasZeroRoughness) {
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    const Scene s =
        make_scene(model == FlowModel::quadratic ? quadratic_motion() : linear_motion(), false);
    auto fit = configured_fit(model);
    const FitResult r = fit->run(s.flow, 3);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.inliers_u, 40);
    EXPECT_EQ(r.inliers_v, 40);
    // Only the float rounding of the stored flow remains (~1e-7 px).
    EXPECT_LT(r.eps, 1e-5) << flow_model_name(model);
    std::printf("[ %s ] eps on exact data %.3g px\n", std::string(flow_model_name(model)).c_str(),
                r.eps);
  }
}

TEST(FitScalar, PureExpansionGivesDivergence) {
  // Camera descending at Vz over level ground at height h: u = (px - cx) * Vz dt / h. The values
  // are chosen so that Vz dt / h = 1/64 and px - cx is a half-integer: the flow is then exact in
  // float, and the divergence can be checked to 1e-9 rather than to float rounding.
  const double vz = 0.5, h = 2.0, dt = 1.0 / 16.0;
  const double expected = vz * dt / h;
  const Intrinsics cam = camera_320x240();
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    for (double sign : {1.0, -1.0}) {
      std::vector<FlowVector> flow = positions(30, 11);
      for (auto& f : flow) {
        f.u = static_cast<float>((f.x - cam.cx) * sign * expected);
        f.v = static_cast<float>((f.y - cam.cy) * sign * expected);
        ASSERT_EQ(static_cast<double>(f.u), (f.x - cam.cx) * sign * expected);
      }
      auto fit = configured_fit(model);
      const FitResult r = fit->run(flow, 5);
      ASSERT_TRUE(r.valid);
      EXPECT_NEAR(r.divergence_per_frame, sign * expected, 1e-9 * expected)
          << flow_model_name(model);
      // Approaching the ground (sign +1) expands the image: positive divergence.
      EXPECT_EQ(r.divergence_per_frame > 0, sign > 0);
      std::printf("[ %s ] divergence relative deviation %.3g\n",
                  std::string(flow_model_name(model)).c_str(),
                  std::abs(r.divergence_per_frame - sign * expected) / expected);
    }
  }
}

TEST(FitScalar, DegenerateInputsAreInvalidNotErrors) {
  const Intrinsics cam = camera_320x240();
  const Scene s = make_scene(quadratic_motion(), false);
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    SCOPED_TRACE(flow_model_name(model));
    auto fit = configured_fit(model);
    const std::size_t minimal = static_cast<std::size_t>(fit_terms(model));
    for (std::size_t n : {std::size_t{0}, std::size_t{2}, minimal - 1}) {
      const FitResult r = fit->run(std::span(s.flow.data(), n), 1);
      EXPECT_FALSE(r.valid) << n << " points";
      EXPECT_EQ(r.eps, 0.0);
      EXPECT_EQ(r.divergence_per_frame, 0.0);
    }
    // All points on one (diagonal) line: every sample is rank-deficient.
    std::vector<FlowVector> line;
    for (int k = 0; k < 30; ++k) {
      const float px = static_cast<float>(20 + 9 * k), py = static_cast<float>(10 + 7 * k);
      line.push_back(plane_flow(quadratic_motion(), cam, px, py));
    }
    EXPECT_FALSE(fit->run(line, 1).valid) << "collinear";
    // All points identical.
    const std::vector<FlowVector> same(30, s.flow[0]);
    EXPECT_FALSE(fit->run(same, 1).valid) << "identical";
  }
}

TEST(FitScalar, SameSeedSameResultAndRunTwiceIdentical) {
  const Scene s = make_scene(quadratic_motion(), true);
  auto fit = configured_fit(FlowModel::quadratic);
  auto other = configured_fit(FlowModel::quadratic);
  const FitResult a = fit->run(s.flow, 42);
  const FitResult b = fit->run(s.flow, 42);
  const FitResult c = other->run(s.flow, 42);
  for (const FitResult* r : {&b, &c}) {
    EXPECT_EQ(a.valid, r->valid);
    EXPECT_EQ(a.inliers_u, r->inliers_u);
    EXPECT_EQ(a.inliers_v, r->inliers_v);
    EXPECT_EQ(a.eps_u, r->eps_u);
    EXPECT_EQ(a.eps_v, r->eps_v);
    EXPECT_EQ(a.pu, r->pu);
    EXPECT_EQ(a.pv, r->pv);
    EXPECT_EQ(a.divergence_per_frame, r->divergence_per_frame);
  }
}

TEST(FitScalar, AnySeedRecoversTheModel) {
  // With 32 of 40 inliers a 5-point sample is clean with p = 0.31, so 30 hypotheses all miss
  // with p ~ 2e-5: every seed must find the model, whichever sample it picks.
  const Scene s = make_scene(quadratic_motion(), true);
  auto fit = configured_fit(FlowModel::quadratic);
  for (std::uint64_t seed = 100; seed < 120; ++seed) {
    const FitResult r = fit->run(s.flow, seed);
    ASSERT_TRUE(r.valid) << seed;
    EXPECT_EQ(r.inliers_u, 32) << seed;
    EXPECT_EQ(r.inliers_v, 32) << seed;
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_NEAR(r.pu[k], s.pu[k], kParamTolerance) << seed;
      EXPECT_NEAR(r.pv[k], s.pv[k], kParamTolerance) << seed;
    }
  }
}

TEST(FitScalar, ParamsAndInputErrorsNameTheField) {
  auto expect_error = [](const FitParams& p, const char* field) {
    auto fit = make_fit(Backend::scalar);
    try {
      fit->configure(camera_320x240(), p);
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  FitParams p;
  p.hypotheses = 0;
  expect_error(p, "fit.hypotheses");
  p = {};
  p.inlier_threshold = 0;
  expect_error(p, "fit.inlier_threshold");
  p.inlier_threshold = std::numeric_limits<double>::quiet_NaN();
  expect_error(p, "fit.inlier_threshold");
  p = {};
  p.max_points = 0;
  expect_error(p, "fit.max_points");

  auto fit = make_fit(Backend::scalar);
  EXPECT_THROW(fit->configure(Intrinsics{}, FitParams{}), Error);  // cx, cy not resolved
  EXPECT_THROW(fit->run({}, 1), Error);                            // run before configure
  FitParams small;
  small.max_points = 4;
  fit->configure(camera_320x240(), small);
  const Scene s = make_scene(linear_motion(), false);
  EXPECT_THROW(fit->run(s.flow, 1), Error);  // more points than max_points
  std::vector<FlowVector> bad(3, s.flow[0]);
  bad[1].u = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(fit->run(bad, 1), Error);
}

TEST(RansacSamples, DistinctInRangeAndReproducible) {
  std::vector<std::int32_t> a(200 * 5), b(200 * 5);
  draw_ransac_samples(9, 7, 5, 200, a);
  draw_ransac_samples(9, 7, 5, 200, b);
  EXPECT_EQ(a, b);
  for (int h = 0; h < 200; ++h) {
    std::set<std::int32_t> seen;
    for (int j = 0; j < 5; ++j) {
      const std::int32_t i = a[static_cast<std::size_t>(h * 5 + j)];
      EXPECT_GE(i, 0);
      EXPECT_LT(i, 7);
      seen.insert(i);
    }
    EXPECT_EQ(seen.size(), 5u) << "hypothesis " << h;
  }
  // Exactly as many points as a sample: each sample is a permutation, and it terminates.
  draw_ransac_samples(3, 5, 5, 10, a);
  EXPECT_THROW(draw_ransac_samples(3, 4, 5, 10, a), Error);
  EXPECT_THROW(draw_ransac_samples(3, 40, 5, 1000, a), Error);  // buffer too small
}

// ---- Every fit port against fit/scalar. ----

std::vector<Backend> fit_ports() {
  std::vector<Backend> out;
  for (Backend b : stage_ports("fit"))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

// n points of the model's field with `outliers` of them (every k-th) displaced by 2..6 px and
// every point perturbed by up to +-noise px: counts then vary between hypotheses.
std::vector<FlowVector> noisy_field(FlowModel model, int n, std::uint64_t seed, double outlier_rate,
                                    double noise) {
  const Intrinsics cam = camera_320x240();
  const PlaneMotion m = model == FlowModel::quadratic ? quadratic_motion() : linear_motion();
  std::vector<FlowVector> flow = positions(n, seed);
  Rng rng(seed * 7 + 3);
  for (auto& f : flow) {
    f = plane_flow(m, cam, f.x, f.y);
    f.u += static_cast<float>(noise * (2.0 * rng.uniform() - 1.0));
    f.v += static_cast<float>(noise * (2.0 * rng.uniform() - 1.0));
    if (rng.uniform() < outlier_rate) {
      f.u += static_cast<float>((2.0 + 4.0 * rng.uniform()) * (rng.below(2) ? 1 : -1));
      f.v += static_cast<float>((2.0 + 4.0 * rng.uniform()) * (rng.below(2) ? 1 : -1));
    }
  }
  return flow;
}

// Inlier set of one component, recomputed from returned parameters (the test's own arithmetic).
std::vector<bool> inlier_set(const std::vector<FlowVector>& flow, FlowModel model,
                             const std::array<double, 5>& p, bool is_u, double threshold) {
  const Intrinsics cam = camera_320x240();
  std::vector<bool> out;
  for (const FlowVector& f : flow) {
    const double x = (f.x - cam.cx) / cam.fx, y = (f.y - cam.cy) / cam.fy;
    out.push_back(std::abs((is_u ? f.u : f.v) - model_value(model, p, x, y, is_u)) < threshold);
  }
  return out;
}

double relative(double a, double b) {
  const double scale = std::max({std::abs(a), std::abs(b), 1e-300});
  return a == b ? 0.0 : std::abs(a - b) / scale;
}

struct FitTally {
  int runs = 0;
  int valid = 0;
  int differing = 0;     // runs whose numbers were not bit-identical
  double worst = 0.0;    // worst relative deviation of a parameter or eps
};

void expect_same_as_scalar(Backend backend, FlowModel model, const std::vector<FlowVector>& flow,
                           std::uint64_t seed, int hypotheses, const std::string& what,
                           FitTally& tally) {
  SCOPED_TRACE(what);
  FitParams params;
  params.model = model;
  params.hypotheses = hypotheses;
  params.max_points = 1024;
  auto reference = make_fit(Backend::scalar);
  reference->configure(camera_320x240(), params);
  const FitResult e = reference->run(flow, seed);
  auto stage = make_fit(backend);
  stage->configure(camera_320x240(), params);
  for (int pass = 0; pass < 2; ++pass) {
    const FitResult r = stage->run(flow, seed);
    ++tally.runs;
    tally.valid += r.valid ? 1 : 0;
    ASSERT_EQ(r.valid, e.valid) << "pass " << pass;
    EXPECT_EQ(r.points, e.points);
    EXPECT_EQ(r.inliers_u, e.inliers_u) << "pass " << pass;
    EXPECT_EQ(r.inliers_v, e.inliers_v) << "pass " << pass;
    EXPECT_EQ(inlier_set(flow, model, r.pu, true, params.inlier_threshold),
              inlier_set(flow, model, e.pu, true, params.inlier_threshold));
    EXPECT_EQ(inlier_set(flow, model, r.pv, false, params.inlier_threshold),
              inlier_set(flow, model, e.pv, false, params.inlier_threshold));
    double worst = std::max({relative(r.eps_u, e.eps_u), relative(r.eps_v, e.eps_v),
                             relative(r.eps, e.eps),
                             relative(r.divergence_per_frame, e.divergence_per_frame)});
    for (std::size_t k = 0; k < 5; ++k)
      worst = std::max({worst, relative(r.pu[k], e.pu[k]), relative(r.pv[k], e.pv[k])});
    tally.worst = std::max(tally.worst, worst);
    tally.differing += worst > 0.0 ? 1 : 0;
    EXPECT_LE(worst, 1e-5) << "pass " << pass;
    // The shared driver picks the scalar winner and refits with bit-identical residuals.
    EXPECT_EQ(r.pu, e.pu) << "pass " << pass;
    EXPECT_EQ(r.pv, e.pv) << "pass " << pass;
    EXPECT_EQ(r.eps_u, e.eps_u) << "pass " << pass;
    EXPECT_EQ(r.eps_v, e.eps_v) << "pass " << pass;
  }
}

void report(Backend b, const char* what, const FitTally& t) {
  std::printf("[fit/%s %s] %d runs (%d valid), %d not bit-identical, worst relative deviation %.3g\n",
              std::string(backend_name(b)).c_str(), what, t.runs, t.valid, t.differing, t.worst);
}

class FitCpuPortEquivalence : public ::testing::TestWithParam<Backend> {};

TEST_P(FitCpuPortEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_fit(b)->name(), "fit/" + std::string(backend_name(b)));
}

TEST_P(FitCpuPortEquivalence, NoisyFieldsWithOutliersManySizes) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  FitTally tally;
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    // Sizes around every lane count and unroll (1, 2, 4, 8 points) and the configured maximum.
    for (int n : {3, 5, 6, 7, 8, 9, 13, 33, 40, 201, 1024}) {
      if (n < fit_terms(model)) continue;
      for (std::uint64_t seed : {1u, 2u, 3u}) {
        const auto flow = noisy_field(model, n, seed + 10u * static_cast<std::uint64_t>(n), 0.25, 0.4);
        expect_same_as_scalar(b, model, flow, seed, 30, std::string(flow_model_name(model)) +
                              " n " + std::to_string(n) + " seed " + std::to_string(seed), tally);
      }
    }
  }
  report(b, "noisy", tally);
  EXPECT_GT(tally.valid, 0);
}

TEST_P(FitCpuPortEquivalence, TiesInTheInlierCount) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  // Exact fields: every clean sample has every point as an inlier, so the winner is decided by
  // sums that differ in the last bits; an all-zero field ties exactly (every sum 0: the earliest
  // hypothesis stays); a field given twice over (repeated points) makes samples that are the
  // same points in another order.
  FitTally tally;
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    const std::string name(flow_model_name(model));
    for (int n : {17, 40, 333}) {
      expect_same_as_scalar(b, model, noisy_field(model, n, 5, 0.0, 0.0), 9, 60, name + " exact", tally);
      std::vector<FlowVector> zero = positions(n, 4);
      expect_same_as_scalar(b, model, zero, 9, 30, name + " zero", tally);
      std::vector<FlowVector> twice = noisy_field(model, n, 6, 0.2, 0.0);
      const std::vector<FlowVector> copy = twice;
      twice.insert(twice.end(), copy.begin(), copy.end());
      expect_same_as_scalar(b, model, twice, 9, 200, name + " twice", tally);
    }
  }
  report(b, "ties", tally);
}

TEST_P(FitCpuPortEquivalence, DegenerateInputsAndManyHypotheses) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  FitTally tally;
  const Intrinsics cam = camera_320x240();
  std::vector<FlowVector> line;
  for (int k = 0; k < 30; ++k)
    line.push_back(plane_flow(quadratic_motion(), cam, static_cast<float>(20 + 9 * k),
                              static_cast<float>(10 + 7 * k)));
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    expect_same_as_scalar(b, model, {}, 1, 30, "empty", tally);
    expect_same_as_scalar(b, model, line, 1, 30, "collinear", tally);
    expect_same_as_scalar(b, model, noisy_field(model, 500, 8, 0.45, 0.45), 77, 500, "many", tally);
  }
  report(b, "degenerate", tally);
}

// The kernels themselves: residuals bit-identical to scalar's, the inlier count exact, and the
// lane-wise sum within the bound the driver relies on to order sums (simd/fit_driver.h).
const fit_driver::FitKernels* kernels_of(Backend b) {
  switch (b) {
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return sse41::fit_kernels();
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return avx2::fit_kernels();
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return neon::fit_kernels();
#endif
    default: return nullptr;
  }
}

TEST_P(FitCpuPortEquivalence, KernelsMatchTheScalarResidualsAndCount) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const fit_driver::FitKernels* k = kernels_of(b);
  ASSERT_NE(k, nullptr);
  const fit_driver::FitKernels* s = fit_driver::scalar_kernels();
  Rng rng(99);
  double worst_sum = 0.0;
  for (int n : {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 100, 1001}) {
    std::vector<double> cols[5], target(static_cast<std::size_t>(n));
    for (auto& c : cols) {
      c.resize(static_cast<std::size_t>(n));
      for (double& v : c) v = 2.0 * rng.uniform() - 1.0;
    }
    for (double& t : target) t = 4.0 * rng.uniform() - 2.0;
    fit_driver::Points points;
    for (int j = 1; j < 5; ++j) points.column[j] = cols[j].data();
    points.target = target.data();
    points.n = n;
    for (int terms : {3, 5}) {
      double params[5];
      for (double& p : params) p = 2.0 * rng.uniform() - 1.0;
      std::vector<double> want(static_cast<std::size_t>(n)), got(static_cast<std::size_t>(n));
      s->residuals(points, terms, params, want.data());
      k->residuals(points, terms, params, got.data());
      ASSERT_EQ(got, want) << "n " << n << " terms " << terms;
      for (double threshold : {0.1, 0.7, 5.0}) {
        int inliers = 0;
        double sum = 0.0;
        for (double r : want) {
          inliers += r < threshold ? 1 : 0;
          sum += r < threshold ? r : 0.0;
        }
        if (k->score == nullptr) continue;  // this build scores in point order (driver)
        const fit_driver::Score score = k->score(points, terms, params, threshold);
        EXPECT_EQ(score.inliers, inliers) << "n " << n << " threshold " << threshold;
        const double bound = 2.0 * n * 0x1p-53 * sum;
        EXPECT_LE(std::abs(score.error - sum), bound) << "n " << n;
        worst_sum = std::max(worst_sum, sum > 0 ? std::abs(score.error - sum) / sum : 0.0);
      }
    }
  }
  std::printf("[fit/%s kernels] worst relative difference of the lane-wise inlier sum %.3g\n",
              std::string(backend_name(b)).c_str(), worst_sum);
}

INSTANTIATE_TEST_SUITE_P(Ports, FitCpuPortEquivalence, ::testing::ValuesIn(fit_ports()),
                         test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FitCpuPortEquivalence);

}  // namespace
}  // namespace landsight
