// The optical-flow half of the pipeline for one frame pair: FAST -> selection -> LK ->
// (de-rotation) -> fit. Each stage runs on its own backend; buffers are allocated once in
// configure(), process() allocates nothing.
//
// Device-resident mode: when fast, lk and fit are all opencl, FAST and LK run on frames kept on
// the device. process() stays stateless to its caller (any prev, next), but when `prev` has the
// very pixels of the last call's `next` (the usual call over a sequence), prev's pyramid and its
// selected corners are already on the device (computed during that call), so a frame pair
// costs one upload, one pyramid and at most two host waits (device_waits()). Results are those
// of the same stages run one by one.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "landsight/backend.h"
#include "landsight/camera.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/flow_geometry.h"
#include "landsight/lk.h"
#include "landsight/stage_times.h"

namespace landsight {

struct FlowConfig {
  Backend fast_backend = Backend::scalar;
  Backend lk_backend = Backend::scalar;
  Backend fit_backend = Backend::scalar;
  FastParams fast;
  SelectParams select;
  LkParams lk;
  FitParams fit;
  Intrinsics camera;
  std::uint64_t seed = 1;  // RANSAC seed; frame i uses seed + i
};

struct FramePairFlow {
  int corners = 0;       // selected corners in the first frame
  int tracked = 0;       // of those, tracked into the second
  FitResult fit;         // on the tracked (and de-rotated) flow
  double divergence = 0; // V_z / h in 1/s (fit.divergence_per_frame / dt); 0 when invalid
  std::span<const Corner> selected;     // valid until the next process()
  std::span<const FlowVector> flow;     // tracked flow vectors (after de-rotation)
};

// What `landsight flow` reports for a frame pair, one CSV row (and the Python bindings' dict):
// the columns of kFlowColumns after "frame", whose value (the pair's first frame) the caller
// knows.
struct FlowRow {
  int corners = 0;
  int tracked = 0;
  int inliers_u = 0;
  int inliers_v = 0;
  double eps_u = 0.0;  // px per frame
  double eps_v = 0.0;  // px per frame
  double eps = 0.0;    // eps_u + eps_v
  double div = 0.0;    // V_z / h in 1/s, positive when descending; 0 when the fit failed
  bool valid = false;  // the fit succeeded
};
inline constexpr std::array<std::string_view, 10> kFlowColumns = {
    "frame", "corners", "tracked", "inliers_u", "inliers_v", "eps_u", "eps_v", "eps", "div", "valid"};
FlowRow flow_row(const FramePairFlow& pair);

class DeviceFlow;  // core/backend_factories.h

class FlowPipeline {
 public:
  FlowPipeline();
  ~FlowPipeline();
  FlowPipeline(FlowPipeline&&) noexcept;
  FlowPipeline& operator=(FlowPipeline&&) noexcept;

  void configure(Shape shape, const FlowConfig& config);
  // dt: seconds between the frames (> 0). gyro: rates for de-rotation, if known.
  FramePairFlow process(const GreyView& prev, const GreyView& next, double dt,
                        const std::optional<GyroRates>& gyro, std::uint64_t frame_index);
  // Time per stage over every process() since configure() (flow half only).
  const StageTimes& times() const { return times_; }
  // Whether process() runs device-resident (see the top of this file).
  bool device_resident() const { return device_ != nullptr; }
  // Host waits for the device since configure() in device-resident mode (0 otherwise): per
  // frame pair one for LK + FAST of `next`, one for the fit's scores (counted for every fit run,
  // an upper bound), and one more when `prev` is not the last call's `next` or a frame has more
  // FAST corners than any before it had room for.
  std::uint64_t device_waits() const;

 private:
  FramePairFlow process_resident(const GreyView& prev, const GreyView& next, double dt,
                                 const std::optional<GyroRates>& gyro, std::uint64_t frame_index);
  // Selection of `corners` into resident slot `slot` and its points onto the device.
  void keep_selection(std::span<const Corner> corners, int slot);

  Shape shape_{};
  FlowConfig config_;
  Intrinsics camera_;
  std::unique_ptr<FastStage> fast_;
  CornerSelector selector_;
  std::unique_ptr<LkStage> lk_;
  std::unique_ptr<FitStage> fit_;
  std::vector<Point2f> points_;
  std::vector<Point2f> tracked_;
  std::vector<std::uint8_t> status_;
  std::vector<FlowVector> flow_;
  StageTimes times_;
  // Device-resident mode. The host arrays come before device_, so that device_ (whose
  // destructor waits for a pending write from them) is destroyed first.
  std::vector<std::uint8_t> last_next_;        // pixels of the last call's next, packed
  std::vector<Corner> resident_selected_[2];   // selected corners per slot
  std::vector<Point2f> resident_points_[2];    // the same as LK points
  std::size_t resident_count_[2] = {0, 0};
  int resident_slot_ = 0;       // the slot of the frame on the device (last call's next)
  bool continuous_ = false;     // last_next_ and that slot are valid
  std::uint64_t fit_waits_ = 0;
  std::unique_ptr<DeviceFlow> device_;
};

}  // namespace landsight
