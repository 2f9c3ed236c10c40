// Stage `fit`: RANSAC fit of the flow field a flat ground plane produces, and surface roughness.
//
// Model (paper eqs. 3-4), in coordinates centred on the principal point and normalised by the
// focal length, x = (px - cx) / fx, y = (py - cy) / fy; flow (u, v) in pixels:
//   quadratic: u = pu . [1, x, y, x^2, xy],   v = pv . [1, x, y, y^2, xy]
//   linear:    u = pu . [1, x, y],            v = pv . [1, x, y]
// Each component is fitted on its own:
//  - `hypotheses` minimal samples (5 points quadratic, 3 linear) are drawn from one seeded RNG on
//    the host (SplitMix64, the seed given to run()), so every backend scores the same samples;
//  - each sample is solved exactly (least squares on the sample); a rank-deficient sample is
//    skipped; a point is an inlier when |residual| < inlier_threshold px;
//  - the hypothesis with most inliers wins (ties: lower sum of |residuals| over the inliers,
//    then the earlier hypothesis); the model is refitted by least squares on its inliers.
// Roughness (paper eq. 5): eps_u = sum over all N points of |u residual| / N, likewise eps_v;
// eps = eps_u + eps_v (px). Divergence: for a downward camera over flat ground the x-term of u
// and the y-term of v both equal V_z * dt / h (camera moving along +z, towards the ground, is
// positive); divergence_per_frame = (pu[1] / fx + pv[2] / fy) / 2 (1/frame).
// valid = false (all numbers 0) when there are fewer points than a minimal sample, when no
// sample was of full rank, or when the final refit is rank-deficient. Never throws for that.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "landsight/backend.h"
#include "landsight/camera.h"

namespace landsight {

enum class FlowModel { quadratic, linear };
std::string_view flow_model_name(FlowModel model);
FlowModel parse_flow_model(std::string_view name);  // "quadratic" | "linear"; throws Error

struct FlowVector {
  float x = 0.0f;  // position in the first frame, px
  float y = 0.0f;
  float u = 0.0f;  // displacement to the second frame, px
  float v = 0.0f;
};

struct FitParams {
  FlowModel model = FlowModel::quadratic;
  int hypotheses = 30;            // RANSAC samples, >= 1
  double inlier_threshold = 0.5;  // px, > 0
  int max_points = 1024;          // capacity reserved at configure()
  void validate() const;
};

struct FitResult {
  bool valid = false;
  int points = 0;
  int inliers_u = 0;
  int inliers_v = 0;
  double eps_u = 0.0;  // px
  double eps_v = 0.0;  // px
  double eps = 0.0;    // eps_u + eps_v, px
  // Parameters in the order of the model's terms above (linear: first 3 used, rest 0).
  std::array<double, 5> pu{};
  std::array<double, 5> pv{};
  double divergence_per_frame = 0.0;  // V_z / h * dt
};

class FitStage {
 public:
  virtual ~FitStage() = default;
  virtual std::string name() const = 0;  // e.g. "fit/scalar"
  // `camera` must be resolved (cx, cy >= 0).
  virtual void configure(const Intrinsics& camera, const FitParams& params) = 0;
  // flow.size() <= max_points. Same flow and seed give the same result.
  virtual FitResult run(std::span<const FlowVector> flow, std::uint64_t seed) = 0;
};

std::unique_ptr<FitStage> make_fit(Backend backend);

}  // namespace landsight
