#include "core/stage_checks.h"

#include <cmath>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {
std::string size_text(Shape shape) {
  return std::to_string(shape.width) + "x" + std::to_string(shape.height);
}
}  // namespace

void check_texton_configure(std::string_view stage, Shape shape, const TextonDictionary& dictionary,
                            int max_patches) {
  const std::string s(stage);
  dictionary.validate();
  require(shape.width >= 1 && shape.height >= 1, s + ": image shape " + size_text(shape) + " is empty");
  const std::string p = std::to_string(dictionary.patch_size);
  require(shape.width >= dictionary.patch_size && shape.height >= dictionary.patch_size,
          s + ": a " + p + "x" + p + " patch is larger than the " + size_text(shape) + " image");
  require(max_patches >= 1, s + ": max_patches = " + std::to_string(max_patches) + " (must be >= 1)");
}

void check_segment_configure(std::string_view stage, Shape shape, const TextonDictionary& dictionary,
                             const LinearRegression& regression, const SegmentParams& params) {
  const std::string s(stage);
  params.validate();
  dictionary.validate();
  const std::string p = std::to_string(dictionary.patch_size);
  require(shape.width >= 1 && shape.height >= 1, s + ": image shape " + size_text(shape) + " is empty");
  require(params.window >= dictionary.patch_size, "segment.window = " + std::to_string(params.window) +
                                                      " is smaller than the " + p + "x" + p + " texton patch");
  require(params.window <= shape.width && params.window <= shape.height,
          "segment.window = " + std::to_string(params.window) + " does not fit in the " + size_text(shape) +
              " image");
  require(regression.weights.size() == static_cast<std::size_t>(dictionary.textons),
          s + ": the regression has " + std::to_string(regression.weights.size()) + " weights, the dictionary " +
              std::to_string(dictionary.textons) + " textons");
  require(std::isfinite(regression.intercept), s + ": the regression intercept is not finite");
  for (std::size_t k = 0; k < regression.weights.size(); ++k) {
    require(std::isfinite(regression.weights[k]), s + ": regression weight " + std::to_string(k) + " is not finite");
  }
  try {
    check_regression_target(regression);
  } catch (const Error& e) {
    throw Error(s + ": " + e.what());
  }
}

}  // namespace landsight
