// FlowPipeline: FAST -> selection -> LK -> (de-rotation) -> fit for one frame pair.
#include "landsight/flow_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>

#include "core/backend_factories.h"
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

// Whether `image` has exactly the pixels packed in `packed` (its shape, rows back to back).
bool same_pixels(const GreyView& image, const std::vector<std::uint8_t>& packed) {
  const auto w = static_cast<std::size_t>(image.width);
  if (packed.size() != w * static_cast<std::size_t>(image.height)) return false;
  for (int y = 0; y < image.height; ++y)
    if (std::memcmp(image.row(y), packed.data() + w * static_cast<std::size_t>(y), w) != 0)
      return false;
  return true;
}

void require_frame(const GreyView& image, Shape shape, const char* which) {
  if (image.empty() || image.channels != 1 || image.stride < image.width)
    require_grey(image, (std::string("flow pipeline: ") + which).c_str());
  if (!(image.shape() == shape))
    throw Error(std::string("flow pipeline: ") + which + " image is " +
                std::to_string(image.width) + "x" + std::to_string(image.height) +
                " but the pipeline was configured for " + std::to_string(shape.width) + "x" +
                std::to_string(shape.height));
}

}  // namespace

FlowRow flow_row(const FramePairFlow& pair) {
  const FitResult& f = pair.fit;
  FlowRow row;
  row.corners = pair.corners;
  row.tracked = pair.tracked;
  row.inliers_u = f.inliers_u;
  row.inliers_v = f.inliers_v;
  row.eps_u = f.eps_u;
  row.eps_v = f.eps_v;
  row.eps = f.eps;
  row.div = f.valid ? pair.divergence : 0.0;
  row.valid = f.valid;
  return row;
}

FlowPipeline::FlowPipeline() = default;
FlowPipeline::~FlowPipeline() = default;
FlowPipeline::FlowPipeline(FlowPipeline&&) noexcept = default;
FlowPipeline& FlowPipeline::operator=(FlowPipeline&&) noexcept = default;

std::uint64_t FlowPipeline::device_waits() const {
  return device_ ? device_->waits() + fit_waits_ : 0;
}

void FlowPipeline::configure(Shape shape, const FlowConfig& config) {
  times_ = StageTimes{};
  device_.reset();
  continuous_ = false;
  fit_waits_ = 0;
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

  fast_.reset();
  lk_.reset();
  fit_.reset();
  shape_ = shape;
  const bool resident = config.fast_backend == Backend::opencl &&
                        config.lk_backend == Backend::opencl &&
                        config.fit_backend == Backend::opencl;
  // In device-resident mode fast_ and lk_ are made (make_* throws, naming the backend, when it
  // is not available) but neither configured nor run: the device flow has its own.
  fast_ = make_fast(config.fast_backend);
  if (!resident) fast_->configure(shape, config_.fast);
  selector_.configure(shape, config_.select);
  lk_ = make_lk(config.lk_backend);
  if (!resident) lk_->configure(shape, config_.lk);
  fit_ = make_fit(config.fit_backend);
  fit_->configure(camera_, config_.fit);
#if LANDSIGHT_HAVE_OPENCL
  if (resident) {
    auto device = opencl::make_device_flow();
    device->configure(shape, config_.fast, config_.lk);
    device_ = std::move(device);
  }
#endif

  const auto n = static_cast<std::size_t>(max_points);
  points_.assign(n, Point2f{});
  tracked_.assign(n, Point2f{});
  status_.assign(n, 0);
  flow_.assign(n, FlowVector{});
  if (device_) {
    last_next_.assign(static_cast<std::size_t>(shape.width) * shape.height, 0);
    for (int s = 0; s < 2; ++s) {
      resident_selected_[s].assign(n, Corner{});
      resident_points_[s].assign(n, Point2f{});
      resident_count_[s] = 0;
    }
    resident_slot_ = 0;
  }
}

void FlowPipeline::keep_selection(std::span<const Corner> corners, int slot) {
  const std::span<const Corner> selected = selector_.select(corners);
  // See process(): a guard against a selector that breaks its contract.
  if (selected.size() > points_.size()) {
    throw Error("flow pipeline: " + std::to_string(selected.size()) +
                " selected corners exceed the configured bound " +
                std::to_string(points_.size()));
  }
  const std::size_t n = selected.size();
  const auto s = static_cast<std::size_t>(slot);
  for (std::size_t i = 0; i < n; ++i) {
    resident_selected_[s][i] = selected[i];
    resident_points_[s][i] =
        Point2f{static_cast<float>(selected[i].x), static_cast<float>(selected[i].y)};
  }
  resident_count_[s] = n;
  device_->set_points(std::span<const Point2f>(resident_points_[s].data(), n));
}

// Device-resident process(). Host waits: (1) advance(): LK of prev's points into next and FAST
// of next, read back together; (2) the fit's scores (fit/opencl's one wait). Selection of
// next's corners (host, by contract) runs between them, and its points go to the device
// without a wait for the next call. A `prev` that is not the last call's `next` first costs
// start(prev): upload, pyramid, FAST and one more wait.
FramePairFlow FlowPipeline::process_resident(const GreyView& prev, const GreyView& next,
                                             double dt, const std::optional<GyroRates>& gyro,
                                             std::uint64_t frame_index) {
  require_frame(prev, shape_, "prev");
  require_frame(next, shape_, "next");
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  const bool continuous = continuous_ && same_pixels(prev, last_next_);
  continuous_ = false;  // until this call has succeeded
  const int cur = resident_slot_;
  if (!continuous) keep_selection(device_->start(prev), cur);
  const Clock::time_point t1 = Clock::now();

  const std::size_t n = resident_count_[static_cast<std::size_t>(cur)];
  const std::span<Point2f> tracked(tracked_.data(), n);
  const std::span<std::uint8_t> status(status_.data(), n);
  const std::span<const Corner> next_corners = device_->advance(next, tracked, status);
  const Clock::time_point t2 = Clock::now();

  const Point2f* points = resident_points_[static_cast<std::size_t>(cur)].data();
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (status[i] == 0) continue;
    flow_[m++] = FlowVector{points[i].x, points[i].y, tracked[i].x - points[i].x,
                            tracked[i].y - points[i].y};
  }
  const std::span<FlowVector> flow(flow_.data(), m);
  if (gyro) derotate(flow, *gyro, dt, camera_);
  // Next's selection, for the next call: the device now holds next as its current frame.
  keep_selection(next_corners, 1 - cur);
  const Clock::time_point t3 = Clock::now();

  FramePairFlow out;
  out.corners = static_cast<int>(n);
  out.tracked = static_cast<int>(m);
  out.fit = fit_->run(flow, config_.seed + frame_index);
  ++fit_waits_;
  const Clock::time_point t4 = Clock::now();

  for (int y = 0; y < next.height; ++y)
    std::memcpy(last_next_.data() + static_cast<std::size_t>(next.width) * y, next.row(y),
                static_cast<std::size_t>(next.width));
  resident_slot_ = 1 - cur;
  continuous_ = true;

  // FAST of next runs inside advance(); its selection is counted with corner detection.
  times_.corner_detection += std::chrono::duration<double>((t1 - t0) + (t3 - t2)).count();
  times_.tracking += std::chrono::duration<double>(t2 - t1).count();
  times_.flow_fitting += std::chrono::duration<double>(t4 - t3).count();
  ++times_.flow_frames;
  out.divergence = out.fit.valid ? out.fit.divergence_per_frame / dt : 0.0;
  out.selected = std::span<const Corner>(resident_selected_[static_cast<std::size_t>(cur)].data(), n);
  out.flow = flow;
  return out;
}

FramePairFlow FlowPipeline::process(const GreyView& prev, const GreyView& next, double dt,
                                    const std::optional<GyroRates>& gyro,
                                    std::uint64_t frame_index) {
  // Plain ifs so that nothing (not even an error message) is built on the normal path.
  if (!fast_ || !lk_ || !fit_) throw Error("flow pipeline: process() before configure()");
  if (!(std::isfinite(dt) && dt > 0)) {
    throw Error("flow pipeline: dt = " + std::to_string(dt) + " is invalid: must be > 0 s");
  }
  if (device_) return process_resident(prev, next, dt, gyro, frame_index);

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
