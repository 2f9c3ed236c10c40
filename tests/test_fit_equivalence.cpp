// Every non-scalar fit backend (stage_ports("fit")) against fit/scalar on the same flow and seed:
// the same validity, the same winner and inlier sets (inlier counts equal, and the refitted
// parameters, which the inlier set determines, equal to 1e-9 relative), eps within 1e-4 px
// (DESIGN.md's OpenCL contract; the CPU contract, 1e-5 relative, is tighter for eps ~ 1 px). The
// cases aim at where float scoring could go wrong: residuals exactly at the threshold, exact
// data where every hypothesis ties on its inlier count and the sums differ by rounding only,
// degenerate samples, large and tiny point sets. Each test runs run() twice on one object and
// prints the worst deviation and how many results were bit-identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "core/rng.h"
#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/fit.h"
#include "test_support.h"

namespace landsight {
namespace {

class FitEquivalence : public ::testing::TestWithParam<Backend> {};

Intrinsics camera_320x240() { return Intrinsics{}.resolved(320, 240); }

struct Tally {
  int runs = 0;
  int bit_identical = 0;
  double worst_eps = 0;    // px
  double worst_param = 0;  // relative
};

void print(const Tally& t, Backend b) {
  std::cout << "[ info ] fit/" << backend_name(b) << ": " << t.runs << " fits, "
            << t.bit_identical << " bit-identical to scalar, worst |eps difference| " << t.worst_eps
            << " px, worst relative parameter difference " << t.worst_param << "\n";
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

void expect_same(const FitResult& want, const FitResult& got, Tally& tally, const std::string& what) {
  ++tally.runs;
  ASSERT_EQ(want.valid, got.valid) << what;
  EXPECT_EQ(want.points, got.points) << what;
  EXPECT_EQ(want.inliers_u, got.inliers_u) << what;
  EXPECT_EQ(want.inliers_v, got.inliers_v) << what;
  bool identical = same_bits(want.eps, got.eps) && same_bits(want.eps_u, got.eps_u) &&
                   same_bits(want.eps_v, got.eps_v) && want.inliers_u == got.inliers_u &&
                   want.inliers_v == got.inliers_v;
  const double de = std::abs(want.eps - got.eps);
  tally.worst_eps = std::max(tally.worst_eps, de);
  EXPECT_LE(de, 1e-4) << what;
  for (std::size_t k = 0; k < 5; ++k) {
    for (auto [a, b] : {std::pair{want.pu[k], got.pu[k]}, std::pair{want.pv[k], got.pv[k]}}) {
      identical = identical && same_bits(a, b);
      const double rel = std::abs(a - b) / std::max(1.0, std::abs(a));
      tally.worst_param = std::max(tally.worst_param, rel);
      EXPECT_LE(rel, 1e-9) << what << " parameter " << k;
    }
  }
  tally.bit_identical += identical ? 1 : 0;
}

// Fits `flow` with scalar and with `backend` (configured once, run twice).
void compare(Backend backend, const std::vector<FlowVector>& flow, const FitParams& params,
             std::uint64_t seed, Tally& tally, const std::string& what) {
  const Intrinsics cam = camera_320x240();
  auto reference = make_fit(Backend::scalar);
  reference->configure(cam, params);
  const FitResult want = reference->run(flow, seed);
  auto stage = make_fit(backend);
  stage->configure(cam, params);
  expect_same(want, stage->run(flow, seed), tally, what);
  expect_same(want, stage->run(flow, seed), tally, what + " (second run)");
}

FitParams params_for(FlowModel model, int points, int hypotheses = 30, double threshold = 0.5) {
  FitParams p;
  p.model = model;
  p.max_points = std::max(1, points);
  p.hypotheses = hypotheses;
  p.inlier_threshold = threshold;
  return p;
}

// A smooth flow field (quadratic in the normalised coordinates) with noise and a share of gross
// outliers, at random positions.
std::vector<FlowVector> noisy_field(int n, std::uint64_t seed, double noise, double outliers) {
  Rng rng(seed);
  const Intrinsics cam = camera_320x240();
  std::vector<FlowVector> flow(static_cast<std::size_t>(n));
  const double a = 2.0 * rng.uniform() - 1.0, b = 0.5 * rng.uniform(), c = -0.3 * rng.uniform();
  for (FlowVector& f : flow) {
    f.x = static_cast<float>(320.0 * rng.uniform());
    f.y = static_cast<float>(240.0 * rng.uniform());
    const double x = (f.x - cam.cx) / cam.fx, y = (f.y - cam.cy) / cam.fy;
    double u = a + 3.0 * b * x + c * y + 0.8 * x * x + 0.4 * x * y;
    double v = -a + c * x + 2.0 * b * y + 0.6 * y * y - 0.2 * x * y;
    u += noise * (2.0 * rng.uniform() - 1.0);
    v += noise * (2.0 * rng.uniform() - 1.0);
    if (rng.uniform() < outliers) {
      u += 6.0 * rng.uniform() - 3.0;
      v += 6.0 * rng.uniform() - 3.0;
    }
    f.u = static_cast<float>(u);
    f.v = static_cast<float>(v);
  }
  return flow;
}

TEST_P(FitEquivalence, NameIsSelfReported) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  EXPECT_EQ(make_fit(b)->name(), "fit/" + std::string(backend_name(b)));
}

TEST_P(FitEquivalence, NoisyFieldsWithOutliersAcrossSizesSeedsAndModels) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  std::uint64_t seed = 11;
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    for (int n : {5, 6, 9, 25, 26, 100, 333, 1024}) {
      for (double noise : {0.05, 0.3, 1.0}) {
        const auto flow = noisy_field(n, seed++, noise, 0.2);
        for (int hypotheses : {1, 30, 77})
          compare(b, flow, params_for(model, n, hypotheses), seed * 7 + 3, tally,
                  std::string(flow_model_name(model)) + " n " + std::to_string(n) + " noise " +
                      std::to_string(noise) + " hypotheses " + std::to_string(hypotheses));
      }
    }
  }
  print(tally, b);
}

// Residuals at the threshold: a smooth field whose outliers sit at the field plus or minus
// exactly the threshold (rounded to float like every flow value). Hypotheses drawn from the
// inliers predict the field to ~1e-7 px, so those points' residuals lie within float
// resolution of the threshold and float scoring alone flips some of them.
TEST_P(FitEquivalence, ResidualsAtTheThresholdMatchScalar) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const Intrinsics cam = camera_320x240();
  for (double threshold : {0.5, 0.25, 0.1}) {
    for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
      Rng rng(static_cast<std::uint64_t>(threshold * 1000) + (model == FlowModel::linear ? 1 : 0));
      std::vector<FlowVector> flow;
      for (int i = 0; i < 60; ++i) {
        FlowVector f{static_cast<float>(10 + rng.below(300)), static_cast<float>(10 + rng.below(220)),
                     0.f, 0.f};
        const double x = (f.x - cam.cx) / cam.fx, y = (f.y - cam.cy) / cam.fy;
        double u = 1.3 + 0.7 * x - 0.4 * y, v = -2.1 + 0.2 * x + 0.9 * y;
        if (model == FlowModel::quadratic) {
          u += 0.5 * x * x + 0.3 * x * y;
          v += -0.6 * y * y + 0.2 * x * y;
        }
        const double side = (i % 2 == 0) ? 1.0 : -1.0;
        if (i % 3 == 1) u += side * threshold;
        if (i % 3 == 2) v += side * threshold;
        f.u = static_cast<float>(u);
        f.v = static_cast<float>(v);
        flow.push_back(f);
      }
      for (std::uint64_t seed = 1; seed <= 8; ++seed)
        compare(b, flow, params_for(model, 60, 40, threshold), seed, tally,
                "threshold " + std::to_string(threshold) + " " + std::string(flow_model_name(model)));
    }
  }
  print(tally, b);
}

// Ties on the inlier count between hypotheses with different inlier sets, decided by the sums:
//  - two copies of one noisy field, the second shifted by 1.5 px in u and v (beyond twice the
//    threshold, so no model takes both): a sample from one copy and the mirrored sample from the
//    other tie on their counts, and their sums differ only by the rounding of the shifted flow
//    values; many hypotheses make such pairs common. The winner's copy shows in the refitted
//    constant term.
//  - an exact tie: u = 0 at three points and 2^-20 at a fourth, u = 5 at three and 5 + 2^-20 at
//    a fourth (exact in float and double): the best sample of either group has the same count
//    and the same sum bit for bit, so the earlier hypothesis must win.
//  - exact data: every hypothesis counts every point, sums at rounding level.
// (The noisy-field test above is the one that fails when winners are chosen by the float sums
// alone: 16 of its 288 fits, measured.)
TEST_P(FitEquivalence, TiesOnInlierCountsAreBrokenAsScalar) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  for (int n : {8, 12}) {
    for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
      for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        const auto flow = noisy_field(n, seed + static_cast<std::uint64_t>(n), 0.01, 0.0);
        std::vector<FlowVector> both = flow;
        for (FlowVector f : flow) {
          f.u += 1.5f;
          f.v += 1.5f;
          both.push_back(f);
        }
        compare(b, both, params_for(model, 2 * n, 3000), seed, tally,
                "two copies of " + std::to_string(n));
      }
    }
  }
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    const float e = 1.0f / (1 << 20);
    std::vector<FlowVector> tie;
    const int k = model == FlowModel::quadratic ? 5 : 3;
    for (int group = 0; group < 2; ++group)
      for (int i = 0; i <= k; ++i) {
        const float base = group == 0 ? 0.0f : 5.0f;
        const float px = static_cast<float>(20 + 37 * i + 11 * group);
        const float py = static_cast<float>(30 + 23 * ((i * 7 + group) % 9));
        tie.push_back({px, py, base + (i == k ? e : 0.0f), base});
      }
    for (std::uint64_t seed = 1; seed <= 10; ++seed)
      compare(b, tie, params_for(model, static_cast<int>(tie.size()), 500), seed, tally, "exact tie");
  }
  for (int n : {8, 40, 200})
    for (FlowModel model : {FlowModel::quadratic, FlowModel::linear})
      compare(b, noisy_field(n, static_cast<std::uint64_t>(n), 0.0, 0.0), params_for(model, n), 5,
              tally, "exact " + std::to_string(n));
  print(tally, b);
}

// Degenerate inputs: too few points, repeated points (rank-deficient samples, skipped), all on
// one line, all outliers to one another.
TEST_P(FitEquivalence, DegenerateInputsAsScalar) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    const auto few = noisy_field(2, 3, 0.1, 0.0);
    compare(b, few, params_for(model, 2), 1, tally, "two points");
    std::vector<FlowVector> same(12, FlowVector{100.f, 50.f, 1.f, 2.f});
    compare(b, same, params_for(model, 12), 1, tally, "one position");
    std::vector<FlowVector> line;
    for (int i = 0; i < 20; ++i)
      line.push_back({static_cast<float>(10 * i), 120.f, 0.1f * static_cast<float>(i), 0.f});
    compare(b, line, params_for(model, 20), 2, tally, "one line");
    std::vector<FlowVector> mixed = noisy_field(30, 8, 0.0, 0.0);
    for (int i = 0; i < 10; ++i) mixed[static_cast<std::size_t>(i)] = mixed[0];
    compare(b, mixed, params_for(model, 30, 50), 9, tally, "repeated points");
    const auto chaos = noisy_field(40, 10, 50.0, 1.0);
    compare(b, chaos, params_for(model, 40), 4, tally, "no structure");
  }
  print(tally, b);
}

TEST_P(FitEquivalence, OneObjectAcrossFlowsAndSeeds) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  Tally tally;
  const Intrinsics cam = camera_320x240();
  auto stage = make_fit(b);
  auto reference = make_fit(Backend::scalar);
  const FitParams params = params_for(FlowModel::quadratic, 500);
  stage->configure(cam, params);
  reference->configure(cam, params);
  for (int n : {500, 25, 7, 4, 300}) {
    const auto flow = noisy_field(n, static_cast<std::uint64_t>(n) + 100, 0.2, 0.3);
    for (std::uint64_t seed : {1u, 99u})
      expect_same(reference->run(flow, seed), stage->run(flow, seed), tally,
                  "n " + std::to_string(n) + " seed " + std::to_string(seed));
  }
  print(tally, b);
}

TEST_P(FitEquivalence, RejectsWhatScalarRejects) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  auto stage = make_fit(b);
  const auto flow = noisy_field(10, 1, 0.1, 0.0);
  EXPECT_THROW(stage->run(flow, 1), Error);  // not configured
  FitParams bad;
  bad.hypotheses = 0;
  EXPECT_THROW(stage->configure(camera_320x240(), bad), Error);
  EXPECT_THROW(stage->configure(Intrinsics{}, FitParams{}), Error);  // unresolved camera
  stage->configure(camera_320x240(), params_for(FlowModel::quadratic, 5));
  EXPECT_THROW(stage->run(flow, 1), Error);  // more than max_points
  std::vector<FlowVector> nan(5, FlowVector{1.f, 2.f, std::nanf(""), 0.f});
  EXPECT_THROW(stage->run(nan, 1), Error);
}

std::vector<Backend> fit_ports() {
  std::vector<Backend> out;
  for (Backend b : stage_ports("fit"))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Backends, FitEquivalence, ::testing::ValuesIn(fit_ports()),
                         test::BackendName());
// A build with no fit port besides scalar has nothing to instantiate.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FitEquivalence);

}  // namespace
}  // namespace landsight
