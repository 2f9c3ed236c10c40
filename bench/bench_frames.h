// Real frames for the benchmarks: consecutive frames of the ris-downward sequence (a real
// downward camera, 320x240) and the same frames resized to 640x480. When ../shared/data is
// absent, a rendered textured pair stands in and the benchmark context says so.
#pragma once

#include <string>

#include "landsight/image.h"

namespace landsight::bench {

struct FramePair {
  Image first;
  Image second;
  std::string source;  // where the frames came from
};

// width x height: 320x240 or 640x480 (any size works: real frames are resized to it).
const FramePair& frame_pair(int width, int height);

}  // namespace landsight::bench
