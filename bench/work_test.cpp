// The work counts of work.h at the paper's settings against the numbers worked out by hand from
// the formulas of bench/WORK.md (ctest bench.work_counts). Exits 1 naming the first that differs.
#include <cmath>
#include <cstdio>

#include "work.h"

namespace {

int failures = 0;

void expect(const char* what, double got, double want) {
  if (std::fabs(got - want) > 1e-9 * std::fabs(want)) {
    std::printf("%s: %.3f, expected %.3f\n", what, got, want);
    ++failures;
  }
}

}  // namespace

int main() {
  using namespace landsight::bench;
  // FAST, 320x240, 100 corners: 34 x 314 x 234 ops; 76,800 pixels + 12 bytes per corner.
  const Work fast = fast_work(320, 240, 100);
  expect("fast ops", fast.ops, 34.0 * 314 * 234);
  expect("fast bytes", fast.bytes, 76800 + 1200);
  // LK, 320x240, 3 levels, window 21, 25 points: pyramids 2 x 9 x (160x240 + 160x120 + 80x120 +
  // 80x60 + 40x60 + 40x30) = 1,360,800; tracking 25 x 4 levels x 441 x 40 = 1,764,000. Bytes:
  // levels written and read 4 x (19,200 + 4,800 + 1,200), both bases, 17 per point.
  const Work lk = lk_work(320, 240, 3, 21, 25);
  expect("lk ops", lk.ops, 1360800.0 + 1764000.0);
  expect("lk bytes", lk.bytes, 100800.0 + 153600.0 + 425.0);
  // Fit, 25 points, 30 hypotheses, quadratic: solve = 250/3 + 25; 175 + 60 (solve + 325) +
  // 2 (1000 + solve + 325).
  const double solve = 250.0 / 3.0 + 25.0;
  const Work fit = fit_work(25, 30, 5);
  expect("fit ops", fit.ops, 175.0 + 60.0 * (solve + 325.0) + 2.0 * (1000.0 + solve + 325.0));
  expect("fit bytes", fit.bytes, 528.0);
  // Textons, 25 patches of 108 values, 30 textons: 25 x (216 + 30 x 220 + 1) + 30.
  const Work tex = texton_work(25, 30, 108);
  expect("texton ops", tex.ops, 170455.0);
  expect("texton bytes", tex.bytes, 25.0 * 118 + 30.0 * 220);
  // Exact segmentation, 320x240x3, 6x6 patches, 30 textons, window 50, stride 4: 315 x 235 =
  // 74,025 positions, 68 x 48 = 3,264 windows.
  const Work seg = segment_exact_work(320, 240, 3, 6, 30, 50, 4);
  expect("segment ops", seg.ops, 74025.0 * 6816 + 2.0 * 74025 + 5.0 * 3264);
  expect("segment bytes", seg.bytes, 230400.0 + 74025.0 * 18 + 4.0 * 3264 + 6480.0);
  return failures == 0 ? 0 : 1;
}
