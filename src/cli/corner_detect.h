// Corner detection + selection as the CLI's corners and track commands use it.
#pragma once

#include <string>
#include <vector>

#include "io/preset_file.h"
#include "landsight/backend.h"
#include "landsight/fast.h"
#include "landsight/image.h"

namespace landsight::cli {

// FAST on `image` with preset.fast, then the selection of preset.select unless it is a no-op
// (max_corners 0 and min_distance 0: every FAST corner). Sorted by (y, x).
std::vector<Corner> detect_corners(const GreyView& image, const io::Preset& preset, Backend backend);

}  // namespace landsight::cli
