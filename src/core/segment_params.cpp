// Segment mode names and the checks of SegmentParams (landsight/segment.h). The checks that need
// the dictionary or the image (window >= patch size, window <= image) are the stage's, at
// configure().
#include <string>

#include "landsight/error.h"
#include "landsight/segment.h"

namespace landsight {

std::string_view segment_mode_name(SegmentMode mode) {
  switch (mode) {
    case SegmentMode::sampled: return "sampled";
    case SegmentMode::exact: return "exact";
  }
  return "unknown";
}

SegmentMode parse_segment_mode(std::string_view name) {
  for (SegmentMode m : {SegmentMode::sampled, SegmentMode::exact}) {
    if (segment_mode_name(m) == name) return m;
  }
  throw Error("unknown segment mode '" + std::string(name) + "' (valid: sampled, exact)");
}

void SegmentParams::validate() const {
  require(window >= 1, "segment.window = " + std::to_string(window) + " (must be >= 1 px)");
  require(stride >= 1, "segment.stride = " + std::to_string(stride) + " (must be >= 1 px)");
  require(patches >= 1,
          "segment.patches = " + std::to_string(patches) + " (must be >= 1 per window)");
  require(mode == SegmentMode::sampled || mode == SegmentMode::exact,
          "segment.mode = " + std::to_string(static_cast<int>(mode)) +
              " is not a SegmentMode (valid: sampled, exact)");
}

}  // namespace landsight
