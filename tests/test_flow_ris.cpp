// The flow pipeline on real data: shared/data/ris-downward (600 frames of a downward camera over
// a flat checkerboard floor, 60 fps, with motion capture). Skipped when the data is absent.
//
// What is checked, and why these statistics:
//  - Flat floor: the roughness eps* must stay low on every pair. Statistic: the median and the
//    95th percentile of eps over valid pairs; "low" = median < 0.25 px and p95 < 1.0 px (the
//    strong, unmodelled lens distortion keeps it above the ~0.03 px of the rendered sample).
//    Measured with the scalar backends, paper preset: median 0.110 px, p95 0.393 px, all 599
//    pairs valid.
//  - Divergence: the fit's V_z/h must follow the motion capture's -vz/z. The mocap velocities
//    are central differences (noisy), so they are smoothed with a centred moving average over
//    9 frames. Measured: Pearson correlation 0.961, least-squares gain 1.12 (div = gain *
//    (-vz/z)); asserted: correlation > 0.9.
//  - The frame interval is 1/60 s, not the mocap's t_s differences: those jitter between 2 and
//    40 ms per frame (sync of 500 Hz samples to frames), and dividing the per-frame divergence
//    by them drops the correlation to ~0.77 (printed below for the record).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <vector>

#include "io/flight_log.h"
#include "io/image_io.h"
#include "io/preset_file.h"
#include "io/sequence.h"
#include "landsight/flow_pipeline.h"
#include "landsight/metrics.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

constexpr double kFocalPx = 235.5;  // from the data source's own script
constexpr double kFps = 60.0;
constexpr int kSmoothHalfWidth = 4;  // 9-frame centred moving average of the mocap velocity

struct Correlation {
  double pearson = 0;
  double gain = 0;  // least squares through the origin: measured ~ gain * expected
};

Correlation correlate(const std::vector<double>& expected, const std::vector<double>& measured) {
  return {pearson(expected, measured), gain_through_origin(expected, measured).slope};
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

TEST(FlowRis, FlatFloorRoughnessAndDivergenceFollowMocap) {
  const std::string dir = test::shared_data("ris-downward");
  if (dir.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  const io::FlightLog log = io::FlightLog::read(fs::path(dir) / "mocap.csv");
  io::Sequence seq = io::Sequence::open(fs::path(dir) / "frames");

  const io::Preset preset = io::load_preset("paper");
  FlowConfig config;
  config.fast = preset.fast;
  config.select = preset.select;
  config.lk = preset.lk;
  config.fit = preset.fit;

  // Smoothed -vz/z per frame number.
  std::map<long, const io::LogEntry*> by_frame;
  for (const auto& e : log.entries()) by_frame[*e.frame] = &e;
  auto expected_div = [&](long frame) -> std::optional<double> {
    const auto it = by_frame.find(frame);
    if (it == by_frame.end()) return std::nullopt;
    double sum = 0;
    int n = 0;
    for (long f = frame - kSmoothHalfWidth; f <= frame + kSmoothHalfWidth; ++f) {
      const auto jt = by_frame.find(f);
      if (jt == by_frame.end()) continue;
      sum += (*jt->second->velocity)[2];
      ++n;
    }
    return -(sum / n) / *it->second->height;
  };

  io::Frame prev, next;
  ASSERT_TRUE(seq.next(prev));
  const Shape shape{prev.grey.cols, prev.grey.rows};
  config.camera = Intrinsics{kFocalPx, kFocalPx, -1.0, -1.0}.resolved(shape.width, shape.height);
  FlowPipeline pipeline;
  pipeline.configure(shape, config);

  std::vector<double> eps, expected, measured, measured_log_dt;
  int pairs = 0, valid = 0;
  while (seq.next(next)) {
    const FramePairFlow r = pipeline.process(io::grey_view(prev.grey), io::grey_view(next.grey), 1.0 / kFps,
                                             std::nullopt, static_cast<std::uint64_t>(prev.index));
    ++pairs;
    if (r.fit.valid) {
      ++valid;
      eps.push_back(r.fit.eps);
      if (const auto e = expected_div(prev.number)) {
        expected.push_back(*e);
        measured.push_back(r.divergence);
        const auto* a = log.find(prev.index, prev.number, kFps);
        const auto* b = log.find(next.index, next.number, kFps);
        if (a && b && *b->time > *a->time) {
          measured_log_dt.push_back(r.fit.divergence_per_frame / (*b->time - *a->time));
        } else {
          measured_log_dt.push_back(r.divergence);
        }
      }
    }
    prev = std::move(next);
    next = io::Frame{};
  }
  ASSERT_EQ(pairs, 599);
  ASSERT_GT(expected.size(), 500u);
  const double median = percentile(eps, 50), p95 = percentile(eps, 95);
  const Correlation c = correlate(expected, measured);
  const Correlation c_log = correlate(expected, measured_log_dt);
  std::cout << "ris-downward: " << valid << "/" << pairs << " valid pairs; eps median " << median
            << " px, p95 " << p95 << " px, max " << *std::max_element(eps.begin(), eps.end())
            << " px\n"
            << "ris-downward: div vs smoothed -vz/z over " << expected.size()
            << " pairs: correlation " << c.pearson << ", gain " << c.gain
            << " (dt = 1/60 s); with dt from the mocap times: correlation " << c_log.pearson
            << ", gain " << c_log.gain << "\n";
  EXPECT_GE(valid, pairs * 95 / 100);
  EXPECT_LT(median, 0.25);
  EXPECT_LT(p95, 1.0);
  EXPECT_GT(c.pearson, 0.9);
  EXPECT_GT(c.gain, 0.0);
}

}  // namespace
}  // namespace landsight
