// Real frames for the benchmarks: consecutive frames of the ris-downward sequence (a real
// downward camera, 320x240) and the same frames resized to 640x480. When ../shared/data is
// absent, a rendered textured pair stands in and the benchmark context says so.
// With `landsight_bench --frames DIR` (use_frames_from) the first two images of DIR replace
// them: at their own size and resized to 320x240 and 640x480.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "landsight/image.h"

namespace landsight::bench {

struct FramePair {
  Image first;
  Image second;
  std::string source;  // where the frames came from
};

// width x height: 320x240 or 640x480 (any size works: real frames are resized to it).
const FramePair& frame_pair(int width, int height);

// The first two images of `dir` (sorted by file name; png, jpg, jpeg, bmp, pgm, ppm, tif, tiff),
// read as grey, become the frames of every benchmark. Throws landsight::Error naming the problem:
// no such folder, fewer than two images, an unreadable image, sizes that differ, or frames
// smaller than 64x48 px. Call before any frame_pair().
void use_frames_from(const std::filesystem::path& dir);
// Whether use_frames_from() was called.
bool user_frames();
// The sizes the per-resolution benchmarks run at: 320x240 and 640x480, and the user's frames'
// own size when it is neither.
std::vector<std::pair<int, int>> resolutions();

}  // namespace landsight::bench
