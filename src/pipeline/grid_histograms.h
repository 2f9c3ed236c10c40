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

// Counting scratch per texton: kCountWays counters, so that neighbouring positions, whose labels
// are often the same, increment different words (one counter per texton makes every repeat wait
// for the previous increment's store: judge_frame of every position on fine grass, 50 textons,
// avx512, measured 1.58 -> 1.44 ms).
inline constexpr std::size_t kCountWays = 4;

// Every position whose patch lies inside the rectangle (x0, y0, w, h) of the image; `counts`
// (kCountWays per texton) is scratch. Returns the number of positions.
inline std::size_t of_rectangle(std::span<const std::uint16_t> labels, int grid_width, int patch, int x0,
                                int y0, int w, int h, std::span<std::uint32_t> counts, float* out) {
  std::fill(counts.begin(), counts.end(), 0u);
  const std::size_t textons = counts.size() / kCountWays;
  std::uint32_t* c0 = counts.data();
  std::uint32_t* c1 = c0 + textons;
  std::uint32_t* c2 = c1 + textons;
  std::uint32_t* c3 = c2 + textons;
  const int x_end = x0 + w - patch + 1;
  for (int y = y0; y + patch <= y0 + h; ++y) {
    const std::uint16_t* row = labels.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_width);
    int x = x0;
    for (; x + 4 <= x_end; x += 4) {
      ++c0[row[x]];
      ++c1[row[x + 1]];
      ++c2[row[x + 2]];
      ++c3[row[x + 3]];
    }
    for (; x < x_end; ++x) ++c0[row[x]];
  }
  for (std::size_t t = 0; t < textons; ++t) c0[t] += c1[t] + c2[t] + c3[t];
  const std::size_t n = static_cast<std::size_t>(std::max(0, w - patch + 1)) *
                        static_cast<std::size_t>(std::max(0, h - patch + 1));
  normalise(counts.first(textons), n, out);
  return n;
}

// The given positions (top-left corners); `counts` as for of_rectangle (only its first
// counter per texton is used: random positions seldom repeat a label back to back).
inline void of_positions(std::span<const std::uint16_t> labels, int grid_width,
                         std::span<const PatchPosition> positions, std::span<std::uint32_t> counts,
                         float* out) {
  const std::span<std::uint32_t> first = counts.first(counts.size() / kCountWays);
  std::fill(first.begin(), first.end(), 0u);
  for (const PatchPosition& q : positions) {
    ++first[labels[static_cast<std::size_t>(q.y) * static_cast<std::size_t>(grid_width) + static_cast<std::size_t>(q.x)]];
  }
  normalise(first, positions.size(), out);
}

}  // namespace landsight::grid_histograms
