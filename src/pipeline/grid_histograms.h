// Histograms counted off an exact label grid (the segment stage's labels(): the nearest texton
// of the patch whose top-left corner is at each position, (H - p + 1) x (W - p + 1)), as
// judging every position needs them (judge_frame, the loop's appearance phase). Counts / n in
// float, the texton stage's formula, so a histogram is bit-identical to a texton run over the
// same positions.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "landsight/image.h"
#include "landsight/segment.h"
#include "landsight/texton.h"

namespace landsight::grid_histograms {

// The segment stage's parameters when only its label grid is wanted: exact mode, one window of
// one patch (the map, one value, is a by-product).
inline SegmentParams label_grid_params(int patch, Shape image) {
  SegmentParams p;
  p.mode = SegmentMode::exact;
  p.window = patch;
  p.stride = std::max(image.width, image.height);
  return p;
}

// counts / n into out (0 everywhere for n == 0).
inline void normalise(std::span<const std::uint32_t> counts, std::size_t n, float* out) {
  const float nf = static_cast<float>(n);
  for (std::size_t t = 0; t < counts.size(); ++t) out[t] = n == 0 ? 0.0f : static_cast<float>(counts[t]) / nf;
}

// Every position whose patch lies inside the rectangle (x0, y0, w, h) of the image; `counts`
// (one per texton) is scratch. Returns the number of positions.
inline std::size_t of_rectangle(std::span<const std::uint16_t> labels, int grid_width, int patch, int x0,
                                int y0, int w, int h, std::span<std::uint32_t> counts, float* out) {
  std::fill(counts.begin(), counts.end(), 0u);
  for (int y = y0; y + patch <= y0 + h; ++y) {
    const std::uint16_t* row = labels.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_width);
    for (int x = x0; x + patch <= x0 + w; ++x) ++counts[row[x]];
  }
  const std::size_t n = static_cast<std::size_t>(std::max(0, w - patch + 1)) *
                        static_cast<std::size_t>(std::max(0, h - patch + 1));
  normalise(counts, n, out);
  return n;
}

// The given positions (top-left corners).
inline void of_positions(std::span<const std::uint16_t> labels, int grid_width,
                         std::span<const PatchPosition> positions, std::span<std::uint32_t> counts,
                         float* out) {
  std::fill(counts.begin(), counts.end(), 0u);
  for (const PatchPosition& q : positions) {
    ++counts[labels[static_cast<std::size_t>(q.y) * static_cast<std::size_t>(grid_width) + static_cast<std::size_t>(q.x)]];
  }
  normalise(counts, positions.size(), out);
}

}  // namespace landsight::grid_histograms
