// Landing strategies; see landsight/landing.h for the contracts.
#include "landsight/landing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "landsight/error.h"

namespace landsight {

void SafeRunParams::validate() const {
  require(std::isfinite(min_speed) && min_speed >= 0,
          "landing.min_speed: " + std::to_string(min_speed) + " must be finite and >= 0 m/s");
}

bool is_safe_frame(const PathFrame& frame, const SafeRunParams& params) {
  // Written so that NaN in roughness, threshold or speed compares false: not safe.
  return frame.roughness < frame.threshold && frame.speed >= params.min_speed;
}

SafeRun longest_safe_run(std::span<const PathFrame> frames, const SafeRunParams& params) {
  params.validate();
  SafeRun best;
  const long n = static_cast<long>(frames.size());
  long i = 0;
  while (i < n) {
    if (!is_safe_frame(frames[static_cast<std::size_t>(i)], params)) {
      ++i;
      continue;
    }
    long j = i;
    while (j + 1 < n && is_safe_frame(frames[static_cast<std::size_t>(j + 1)], params)) ++j;
    // Strictly longer only: an equal-length later run does not displace the earlier one.
    if (j - i + 1 > best.length()) {
      best.first = i;
      best.last = j;
      best.middle = i + (j - i) / 2;
      best.landing = frames[static_cast<std::size_t>(best.middle)].position;
    }
    i = j + 1;
  }
  return best;
}

SafeRunTracker::SafeRunTracker(const SafeRunParams& params) : params_(params) {
  params_.validate();
}

bool SafeRunTracker::update(const PathFrame& frame) {
  const long index = frames_++;
  if (!is_safe_frame(frame, params_)) {
    current_first_ = -1;
    current_positions_.clear();
    return false;
  }
  if (current_first_ < 0) current_first_ = index;
  current_positions_.push_back(frame.position);
  const long length = index - current_first_ + 1;
  if (length <= best_.length()) return false;
  // The current run is now the longest: it is best_ extended (or a new run just overtaking).
  best_.first = current_first_;
  best_.last = index;
  best_.middle = current_first_ + (length - 1) / 2;
  best_.landing = current_positions_[static_cast<std::size_t>((length - 1) / 2)];
  return true;
}

SafeRun SafeRunTracker::current() const {
  SafeRun run;
  if (current_first_ < 0) return run;
  const long length = static_cast<long>(current_positions_.size());
  run.first = current_first_;
  run.last = current_first_ + length - 1;
  run.middle = current_first_ + (length - 1) / 2;
  run.landing = current_positions_[static_cast<std::size_t>((length - 1) / 2)];
  return run;
}

void SafeRunTracker::reset() {
  best_ = SafeRun{};
  frames_ = 0;
  current_first_ = -1;
  current_positions_.clear();
}

std::vector<CellRect> grid_cells(int image_width, int image_height, int rows, int cols) {
  require(cols >= 1 && cols <= image_width, "grid: cols = " + std::to_string(cols) +
                                                " must be in [1, image width " +
                                                std::to_string(image_width) + "]");
  require(rows >= 1 && rows <= image_height, "grid: rows = " + std::to_string(rows) +
                                                 " must be in [1, image height " +
                                                 std::to_string(image_height) + "]");
  const int cell_w = image_width / cols;
  const int cell_h = image_height / rows;
  std::vector<CellRect> cells;
  cells.reserve(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      CellRect cell;
      cell.x = c * cell_w;
      cell.y = r * cell_h;
      cell.width = c + 1 == cols ? image_width - cell.x : cell_w;
      cell.height = r + 1 == rows ? image_height - cell.y : cell_h;
      cells.push_back(cell);
    }
  }
  return cells;
}

void GridLandingParams::validate() const {
  require(rows >= 1, "landing.grid.rows: " + std::to_string(rows) + " must be >= 1");
  require(cols >= 1, "landing.grid.cols: " + std::to_string(cols) + " must be >= 1");
  require(!std::isnan(threshold), "landing.grid.threshold: must not be NaN");
  require(std::isfinite(neighbour_weight) && neighbour_weight >= 0,
          "landing.grid.neighbour_weight: " + std::to_string(neighbour_weight) + " must be finite and >= 0");
}

GridChoice choose_landing_cell(std::span<const double> cell_values, const GridLandingParams& params,
                               int image_width, int image_height, const Intrinsics& camera,
                               double height_m) {
  params.validate();
  const std::size_t cells_expected =
      static_cast<std::size_t>(params.rows) * static_cast<std::size_t>(params.cols);
  require(cell_values.size() == cells_expected,
          "landing.grid: " + std::to_string(cell_values.size()) + " cell values for a " +
              std::to_string(params.rows) + "x" + std::to_string(params.cols) + " grid (need " +
              std::to_string(cells_expected) + ")");
  require(std::isfinite(height_m) && height_m > 0,
          "landing.grid: height " + std::to_string(height_m) + " must be finite and > 0 m");
  const std::vector<CellRect> cells =
      grid_cells(image_width, image_height, params.rows, params.cols);
  const Intrinsics cam = camera.resolved(image_width, image_height);

  // Risk of cell i: its value plus the weighted value of its roughest finite neighbour (none: 0).
  auto risk_of = [&](int i) {
    const double v = cell_values[static_cast<std::size_t>(i)];
    if (params.neighbour_weight == 0) return v;
    const int r0 = i / params.cols, c0 = i % params.cols;
    double worst = -std::numeric_limits<double>::infinity();
    for (int r = std::max(0, r0 - 1); r <= std::min(params.rows - 1, r0 + 1); ++r) {
      for (int c = std::max(0, c0 - 1); c <= std::min(params.cols - 1, c0 + 1); ++c) {
        const double n = cell_values[static_cast<std::size_t>(r * params.cols + c)];
        if ((r != r0 || c != c0) && !std::isnan(n)) worst = std::max(worst, n);
      }
    }
    return worst == -std::numeric_limits<double>::infinity() ? v : v + params.neighbour_weight * worst;
  };
  GridChoice choice;
  bool chosen_safe = false;
  for (int i = 0; i < static_cast<int>(cell_values.size()); ++i) {
    const double v = cell_values[static_cast<std::size_t>(i)];
    if (std::isnan(v)) continue;  // no estimate for this cell: never chosen
    const bool safe = v < params.threshold;
    const double risk = risk_of(i);
    // A safe cell beats an unsafe one; then the lower risk (strict: ties keep the lowest index).
    if (choice.index < 0 || (safe && !chosen_safe) || (safe == chosen_safe && risk < choice.risk)) {
      choice.index = i;
      choice.value = v;
      choice.risk = risk;
      chosen_safe = safe;
    }
  }
  if (choice.index < 0) return choice;  // every cell NaN
  choice.row = choice.index / params.cols;
  choice.col = choice.index % params.cols;
  const CellRect& cell = cells[static_cast<std::size_t>(choice.index)];
  choice.offset_x_px = cell.centre_x() - cam.cx;
  choice.offset_y_px = cell.centre_y() - cam.cy;
  choice.no_safe_cell = !(choice.value < params.threshold);
  if (!choice.no_safe_cell) {
    // Similar triangles for a level pinhole camera at height h over flat ground: an image
    // offset of d_c px is d_c / f rad off-axis, i.e. d_c * h / f metres on the ground.
    choice.move_x_m = choice.offset_x_px * height_m / cam.fx;
    choice.move_y_m = choice.offset_y_px * height_m / cam.fy;
  }
  return choice;
}

}  // namespace landsight
