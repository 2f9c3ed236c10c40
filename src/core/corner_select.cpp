// CornerSelector: greedy min-distance selection of the strongest corners (see fast.h).
//
// Kept corners are hashed into a grid of square cells of side max(min_distance, 1) px, so a
// candidate only looks at the 3x3 cells around its own: anything strictly closer than
// min_distance lies there. Cells below 1 px would only grow the grid: integer positions closer
// than 1 px are equal, and a 1 px cell still finds them. The grid is reset by clearing only the
// cells that received a corner, so select() costs O(candidates log candidates), not O(cells).
//
// With a spatial budget (grid_cols x grid_rows > 1, see fast.h) the ranked list is walked twice:
// the budget pass keeps a cell's strongest corners up to its quota, the fill pass the strongest
// of the rest. Both passes apply the same min-distance rule against everything kept so far.
#include <algorithm>
#include <cmath>
#include <string>

#include "landsight/error.h"
#include "landsight/fast.h"

namespace landsight {

void CornerSelector::configure(Shape shape, const SelectParams& params) {
  params.validate();
  require(shape.width > 0 && shape.height > 0,
          "select: image shape " + std::to_string(shape.width) + "x" +
              std::to_string(shape.height) + " is invalid: both sides must be > 0");
  shape_ = shape;
  params_ = params;
  const auto pixels =
      static_cast<std::size_t>(shape.width) * static_cast<std::size_t>(shape.height);
  ranked_.clear();
  ranked_.reserve(pixels);
  kept_.clear();
  kept_.reserve(pixels);
  const double cell = std::max(params.min_distance, 1.0);
  grid_cols_ = static_cast<int>(std::floor(shape.width / cell)) + 1;
  grid_rows_ = static_cast<int>(std::floor(shape.height / cell)) + 1;
  grid_head_.assign(static_cast<std::size_t>(grid_cols_) * static_cast<std::size_t>(grid_rows_),
                    -1);
  grid_next_.assign(pixels, -1);
  decided_.clear();
  if (params.grid_cols * params.grid_rows > 1) decided_.reserve(pixels);
  cell_counts_.assign(static_cast<std::size_t>(params.grid_cols) * params.grid_rows, 0);
}

std::span<const Corner> CornerSelector::select(std::span<const Corner> candidates) {
  require(grid_cols_ > 0, [] { return std::string("select: select() called before configure()"); });
  require(candidates.size() <= ranked_.capacity(), [&] {
    return "select: " + std::to_string(candidates.size()) +
           " candidates exceed the configured capacity of " + std::to_string(ranked_.capacity()) +
           " (one per pixel)";
  });
  for (const Corner& c : candidates) {
    require(c.x >= 0 && c.y >= 0 && c.x < shape_.width && c.y < shape_.height, [&] {
      return "select: candidate (" + std::to_string(c.x) + ", " + std::to_string(c.y) +
             ") lies outside the configured " + std::to_string(shape_.width) + "x" +
             std::to_string(shape_.height) + " image";
    });
  }
  // Within capacity: assign() reuses the reserved buffer and never allocates.
  ranked_.assign(candidates.begin(), candidates.end());
  // A strict total order (positions are unique per image, and equal corners are
  // interchangeable), so the unstable, allocation-free std::sort is deterministic.
  std::sort(ranked_.begin(), ranked_.end(), [](const Corner& a, const Corner& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
  });

  kept_.clear();
  const std::size_t limit =
      params_.max_corners == 0 ? ranked_.size() : static_cast<std::size_t>(params_.max_corners);
  const double min_d = params_.min_distance;
  const double min_d2 = min_d * min_d;
  const double cell = std::max(min_d, 1.0);
  auto cell_of = [&](int v) { return static_cast<int>(std::floor(v / cell)); };

  // Keeps c unless a kept corner lies strictly closer than min_distance.
  auto try_keep = [&](const Corner& c) {
    if (min_d > 0) {
      const int cx = cell_of(c.x), cy = cell_of(c.y);
      for (int gy = std::max(cy - 1, 0); gy <= std::min(cy + 1, grid_rows_ - 1); ++gy) {
        for (int gx = std::max(cx - 1, 0); gx <= std::min(cx + 1, grid_cols_ - 1); ++gx) {
          for (std::int32_t k = grid_head_[static_cast<std::size_t>(gy) * grid_cols_ + gx]; k >= 0;
               k = grid_next_[static_cast<std::size_t>(k)]) {
            const Corner& o = kept_[static_cast<std::size_t>(k)];
            const double dx = o.x - c.x, dy = o.y - c.y;
            if (dx * dx + dy * dy < min_d2) return false;
          }
        }
      }
      const std::size_t head = static_cast<std::size_t>(cy) * grid_cols_ + cx;
      grid_next_[kept_.size()] = grid_head_[head];
      grid_head_[head] = static_cast<std::int32_t>(kept_.size());
    }
    kept_.push_back(c);
    return true;
  };

  const int budget_cols = params_.grid_cols, budget_rows = params_.grid_rows;
  const std::size_t cells = static_cast<std::size_t>(budget_cols) * budget_rows;
  // Only with a limit (max_corners 0 keeps every candidate) that leaves someone out.
  const bool budget = cells > 1 && limit < ranked_.size();
  if (budget) {
    const int quota = static_cast<int>((limit + cells - 1) / cells);
    std::fill(cell_counts_.begin(), cell_counts_.end(), 0);
    decided_.assign(ranked_.size(), 0);
    for (std::size_t i = 0; i < ranked_.size() && kept_.size() < limit; ++i) {
      const Corner& c = ranked_[i];
      const std::size_t cell =
          static_cast<std::size_t>(static_cast<long long>(c.y) * budget_rows / shape_.height) * budget_cols +
          static_cast<std::size_t>(static_cast<long long>(c.x) * budget_cols / shape_.width);
      if (cell_counts_[cell] >= quota) continue;
      // Kept, or too close to a kept corner (and so for good: the kept set only grows).
      decided_[i] = 1;
      if (try_keep(c)) ++cell_counts_[cell];
    }
  }
  for (std::size_t i = 0; i < ranked_.size() && kept_.size() < limit; ++i) {
    if (budget && decided_[i]) continue;
    try_keep(ranked_[i]);
  }

  if (min_d > 0) {
    for (const Corner& c : kept_)
      grid_head_[static_cast<std::size_t>(cell_of(c.y)) * grid_cols_ + cell_of(c.x)] = -1;
  }
  std::sort(kept_.begin(), kept_.end(),
            [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  return {kept_.data(), kept_.size()};
}

}  // namespace landsight
