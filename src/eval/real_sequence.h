// The evaluation's real-data part: a downward sequence over flat ground with motion capture
// (shared/data/ris-downward): the flow's divergence against the motion capture's -vz/z, and the
// obstacle detector's false-positive rate (the floor is flat: every detection is false).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/preset_file.h"

namespace landsight::eval {

struct RealSequenceOptions {
  std::filesystem::path folder;   // holds frames/ and mocap.csv
  double focal_px = 235.5;        // the source's own focal length
  double fps = 60.0;              // the frame interval (the mocap times jitter)
  int smooth_half_width = 4;      // centred moving average of vz over 2 * 4 + 1 frames
};

struct RealSequenceResult {
  bool available = false;
  std::string reason;             // why not, when !available
  int pairs = 0;
  int valid = 0;
  int compared = 0;               // pairs with a mocap row for the divergence
  double div_correlation = 0.0;   // Pearson, div vs smoothed -vz/z
  double div_gain = 0.0;          // least squares through the origin
  double eps_median = 0.0, eps_p95 = 0.0;  // px/frame
  int detections = 0;             // eps* > threshold (eq. 8 with the preset's floor)
  double fp_rate = 0.0;           // detections / valid
  int detections_eq8_only = 0;    // eps* > eq. 8 alone (no floor)
  double fp_rate_eq8_only = 0.0;
  double min_threshold = 0.0;     // the floor used
  std::vector<double> div, expected_div, eps, threshold;  // per compared pair (plots)
};

// Runs the flow half over the sequence with the preset's parameters (camera replaced by
// focal_px). A missing folder gives available = false with the reason; a broken one throws.
RealSequenceResult evaluate_real_sequence(const RealSequenceOptions& options,
                                          const io::Preset& preset);

}  // namespace landsight::eval
