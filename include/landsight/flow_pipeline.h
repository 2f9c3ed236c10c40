// The optical-flow half of the pipeline for one frame pair: FAST -> selection -> LK ->
// (de-rotation) -> fit. Each stage runs on its own backend; buffers are allocated once in
// configure(), process() allocates nothing.
#pragma once

#include <memory>
#include <optional>
#include <span>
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

class FlowPipeline {
 public:
  void configure(Shape shape, const FlowConfig& config);
  // dt: seconds between the frames (> 0). gyro: rates for de-rotation, if known.
  FramePairFlow process(const GreyView& prev, const GreyView& next, double dt,
                        const std::optional<GyroRates>& gyro, std::uint64_t frame_index);
  // Time per stage over every process() since configure() (flow half only).
  const StageTimes& times() const { return times_; }

 private:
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
};

}  // namespace landsight
