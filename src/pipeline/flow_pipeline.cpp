// FlowPipeline: FAST -> selection -> LK -> (de-rotation) -> fit for one frame pair.
#include "landsight/flow_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {

// The most corners selection can keep, used to size LK and the fit when max_corners == 0.
// FAST never tests the 3 px border, so at most (w - 6)(h - 6) candidates exist. With a
// min_distance d > 0 the kept corners are pairwise >= d apart: discs of radius d/2 around them
// do not overlap and lie inside the (w + d) x (h + d) box, and no packing of equal discs is
// denser than the hexagonal one (density pi / (2 sqrt 3)), which bounds their number by
// (w + d)(h + d) * 2 / (sqrt(3) d^2).
int selection_bound(Shape shape, const SelectParams& select) {
  const long long candidates =
      static_cast<long long>(std::max(1, shape.width - 6)) * std::max(1, shape.height - 6);
  long long bound = candidates;
  if (select.min_distance > 0) {
    const double d = select.min_distance;
    const double packed = (shape.width + d) * (shape.height + d) * 2.0 / (std::sqrt(3.0) * d * d);
    bound = std::min(bound, static_cast<long long>(std::ceil(packed)) + 1);
  }
  if (select.max_corners > 0) bound = std::min<long long>(bound, select.max_corners);
  return static_cast<int>(std::max<long long>(1, bound));
}

}  // namespace

void FlowPipeline::configure(Shape shape, const FlowConfig& config) {
  times_ = StageTimes{};
  require(shape.width >= 7 && shape.height >= 7,
          "flow pipeline: image " + std::to_string(shape.width) + "x" +
              std::to_string(shape.height) + " is too small (at least 7x7)");
  config.fast.validate();
  config.select.validate();
  config.lk.validate();
  config.fit.validate();
  config_ = config;
  camera_ = config.camera.resolved(shape.width, shape.height);

  const int max_points = selection_bound(shape, config.select);
  // The stages are sized for what selection can produce, whatever max_points the caller left in
  // the lk/fit params: the pipeline owns that coupling.
  config_.lk.max_points = max_points;
  config_.fit.max_points = max_points;

  fast_ = make_fast(config.fast_backend);
  fast_->configure(shape, config_.fast);
  selector_.configure(shape, config_.select);
  lk_ = make_lk(config.lk_backend);
  lk_->configure(shape, config_.lk);
  fit_ = make_fit(config.fit_backend);
  fit_->configure(camera_, config_.fit);

  const auto n = static_cast<std::size_t>(max_points);
  points_.assign(n, Point2f{});
  tracked_.assign(n, Point2f{});
  status_.assign(n, 0);
  flow_.assign(n, FlowVector{});
}

FramePairFlow FlowPipeline::process(const GreyView& prev, const GreyView& next, double dt,
                                    const std::optional<GyroRates>& gyro,
                                    std::uint64_t frame_index) {
  // Plain ifs so that nothing (not even an error message) is built on the normal path.
  if (!fast_ || !lk_ || !fit_) throw Error("flow pipeline: process() before configure()");
  if (!(std::isfinite(dt) && dt > 0)) {
    throw Error("flow pipeline: dt = " + std::to_string(dt) + " is invalid: must be > 0 s");
  }

  FramePairFlow out;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  const std::span<const Corner> corners = fast_->run(prev);
  const std::span<const Corner> selected = selector_.select(corners);
  const Clock::time_point t1 = Clock::now();
  // The selector is bounded by max_corners; with max_corners == 0 selection_bound() is a proven
  // upper bound, so this only guards against a selector that breaks its contract.
  if (selected.size() > points_.size()) {
    throw Error("flow pipeline: " + std::to_string(selected.size()) +
                " selected corners exceed the configured bound " +
                std::to_string(points_.size()));
  }
  const std::size_t n = selected.size();
  for (std::size_t i = 0; i < n; ++i) {
    points_[i] = Point2f{static_cast<float>(selected[i].x), static_cast<float>(selected[i].y)};
  }
  const std::span<const Point2f> points(points_.data(), n);
  const std::span<Point2f> tracked(tracked_.data(), n);
  const std::span<std::uint8_t> status(status_.data(), n);
  if (n > 0) lk_->run(prev, next, points, tracked, status);
  const Clock::time_point t2 = Clock::now();

  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (status[i] == 0) continue;
    flow_[m++] = FlowVector{points[i].x, points[i].y, tracked[i].x - points[i].x,
                            tracked[i].y - points[i].y};
  }
  const std::span<FlowVector> flow(flow_.data(), m);
  if (gyro) derotate(flow, *gyro, dt, camera_);

  out.corners = static_cast<int>(n);
  out.tracked = static_cast<int>(m);
  out.fit = fit_->run(flow, config_.seed + frame_index);
  const Clock::time_point t3 = Clock::now();
  times_.corner_detection += std::chrono::duration<double>(t1 - t0).count();
  times_.tracking += std::chrono::duration<double>(t2 - t1).count();
  times_.flow_fitting += std::chrono::duration<double>(t3 - t2).count();
  ++times_.flow_frames;
  out.divergence = out.fit.valid ? out.fit.divergence_per_frame / dt : 0.0;
  out.selected = selected;
  out.flow = flow;
  return out;
}

}  // namespace landsight
