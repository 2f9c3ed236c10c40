// Validation of every stage's parameters: one place, one message style
// ("<stage>.<field> = <value> is invalid: <what is allowed>").
#include <cmath>
#include <sstream>
#include <string>

#include "landsight/camera.h"
#include "landsight/error.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/flow_geometry.h"
#include "landsight/lk.h"

namespace landsight {
namespace {
template <typename T>
void check(bool ok, const char* field, T value, const char* allowed) {
  if (ok) return;
  std::ostringstream msg;
  msg << field << " = " << value << " is invalid: " << allowed;
  throw Error(msg.str());
}
}  // namespace

void FastParams::validate() const {
  check(threshold >= 1 && threshold <= 254, "fast.threshold", threshold, "must be in 1..254");
}

void SelectParams::validate() const {
  check(std::isfinite(min_distance) && min_distance >= 0, "select.min_distance", min_distance,
        "must be a finite distance >= 0 px");
  check(max_corners >= 0, "select.max_corners", max_corners, "must be >= 0 (0 = no limit)");
  check(grid_cols >= 1 && grid_cols <= 64, "select.grid_cols", grid_cols, "must be in 1..64");
  check(grid_rows >= 1 && grid_rows <= 64, "select.grid_rows", grid_rows, "must be in 1..64");
}

void LkParams::validate() const {
  check(window >= 3 && window % 2 == 1 && window <= 101, "lk.window", window,
        "must be odd, 3..101");
  check(levels >= 0 && levels <= 8, "lk.levels", levels, "must be in 0..8");
  check(max_iterations >= 1 && max_iterations <= 1000, "lk.max_iterations", max_iterations,
        "must be in 1..1000");
  check(std::isfinite(epsilon) && epsilon >= 0, "lk.epsilon", epsilon, "must be >= 0 px");
  check(std::isfinite(min_eigenvalue) && min_eigenvalue >= 0, "lk.min_eigenvalue",
        min_eigenvalue, "must be >= 0");
  check(max_points >= 1, "lk.max_points", max_points, "must be >= 1");
}

void FitParams::validate() const {
  check(hypotheses >= 1 && hypotheses <= 100000, "fit.hypotheses", hypotheses,
        "must be in 1..100000");
  check(std::isfinite(inlier_threshold) && inlier_threshold > 0, "fit.inlier_threshold",
        inlier_threshold, "must be > 0 px");
  check(max_points >= 1, "fit.max_points", max_points, "must be >= 1");
}

void Intrinsics::validate() const {
  check(std::isfinite(fx) && fx > 0, "camera.fx", fx, "must be > 0 px");
  check(std::isfinite(fy) && fy > 0, "camera.fy", fy, "must be > 0 px");
  check(std::isfinite(cx), "camera.cx", cx, "must be finite (negative = image centre)");
  check(std::isfinite(cy), "camera.cy", cy, "must be finite (negative = image centre)");
}

Intrinsics Intrinsics::resolved(int width, int height) const {
  validate();
  Intrinsics r = *this;
  if (r.cx < 0) r.cx = (width - 1) / 2.0;
  if (r.cy < 0) r.cy = (height - 1) / 2.0;
  return r;
}

void RoughnessThresholdParams::validate() const {
  check(std::isfinite(dh) && dh > 0, "threshold.dh", dh, "must be > 0 m");
}

std::string_view flow_model_name(FlowModel model) {
  return model == FlowModel::quadratic ? "quadratic" : "linear";
}

FlowModel parse_flow_model(std::string_view name) {
  if (name == "quadratic") return FlowModel::quadratic;
  if (name == "linear") return FlowModel::linear;
  throw Error("unknown flow model '" + std::string(name) + "' (valid: quadratic, linear)");
}

}  // namespace landsight
