// Landing strategies (METHOD.md stage 11).
//
// (a) Flying a path: from the flow roughness eps* per frame, the longest run of consecutive
//     safe frames; the landing point is its middle frame's position (from the flight log).
//     Batch (longest_safe_run) and incremental (SafeRunTracker, O(1) amortised per frame) give
//     the same answer on the same frames.
// (b) Hovering: from eps-hat per cell of an R x C grid (the paper's 3x3), the lowest cell, and
//     the displacement in metres that brings the camera over it: d = d_c * h / f per axis.
//
// Image and displacement axes follow landsight/camera.h: +x to the right in the image, +y down
// in the image (camera frame; for a downward camera, turning this into a world or body
// displacement is up to the caller, who knows the mounting).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "landsight/camera.h"

namespace landsight {

// ---------------------------------------------------------------------------------------------
// (a) Longest safe run along a flown path.

struct PathFrame {
  double roughness = 0.0;  // eps* of the frame, px per frame; NaN = no valid fit (not safe)
  double threshold = 0.0;  // px per frame: safe when roughness < threshold (strict); per
                           // frame because paper eq. 8 depends on the frame's height and speed
  double speed = 0.0;      // m/s, horizontal speed (only compared with min_speed)
  std::array<double, 3> position{};  // m, world frame, from the flight log
};

struct SafeRunParams {
  // A frame counts as safe only if it also moves at >= min_speed m/s: eps* means nothing
  // without lateral motion (the flown code used 0.3 m/s). A slower frame breaks a run, like an
  // unsafe one. 0 = no speed condition.
  double min_speed = 0.0;
  void validate() const;  // throws Error: must be finite and >= 0
};

// frame is safe: roughness < threshold and speed >= min_speed (NaN roughness: not safe).
bool is_safe_frame(const PathFrame& frame, const SafeRunParams& params);

struct SafeRun {
  long first = -1;   // index of the run's first frame (0-based, in the order given); -1: none
  long last = -1;    // index of its last frame (inclusive)
  long middle = -1;  // (first + last) / 2, rounded down: the earlier of two middle frames
  std::array<double, 3> landing{};  // m: position of the middle frame
  bool found() const { return first >= 0; }
  long length() const { return found() ? last - first + 1 : 0; }
};

// The longest run of consecutive safe frames; ties between runs of equal length: the earliest
// wins (it was found first, and an incremental tracker has no reason to move away from it).
// No safe frame: found() is false. Throws Error for invalid params.
SafeRun longest_safe_run(std::span<const PathFrame> frames, const SafeRunParams& params);

// The same, one frame at a time as the flight goes on. update() is O(1) amortised: it keeps the
// positions of the current run only (to know its middle frame's position), cleared when the
// run breaks (capacity kept, so a steady flight stops allocating).
class SafeRunTracker {
 public:
  explicit SafeRunTracker(const SafeRunParams& params = {});  // throws Error for invalid params
  // Feeds the next frame (index = frames() before the call). Returns true when best() changed.
  bool update(const PathFrame& frame);
  const SafeRun& best() const { return best_; }
  // The run in progress (ending at the latest frame), found() false if the latest is unsafe.
  SafeRun current() const;
  long frames() const { return frames_; }
  void reset();

 private:
  SafeRunParams params_;
  SafeRun best_;
  long frames_ = 0;
  long current_first_ = -1;
  std::vector<std::array<double, 3>> current_positions_;
};

// ---------------------------------------------------------------------------------------------
// (b) Grid of cells while hovering.

struct CellRect {
  int x = 0, y = 0;           // px, top-left corner
  int width = 0, height = 0;  // px
  // Centre in pixel coordinates (pixel centres at integers): x + (width - 1) / 2.
  double centre_x() const { return x + (width - 1) * 0.5; }
  double centre_y() const { return y + (height - 1) * 0.5; }
};

// The rows x cols cells of an image, row-major (index = row * cols + col). Every cell is
// floor(width / cols) x floor(height / rows) px, except that the last column and the last row
// absorb the remainder, so the cells tile the image exactly. Throws Error unless
// 1 <= cols <= image_width and 1 <= rows <= image_height.
std::vector<CellRect> grid_cells(int image_width, int image_height, int rows, int cols);

struct GridLandingParams {
  int rows = 3;
  int cols = 3;
  double threshold = 0.0;  // eps-hat units: a cell is safe when its value < threshold (strict)
  // How much the roughest of a cell's (up to 8) neighbours counts against it: among the safe
  // cells the one with the lowest risk = value + neighbour_weight * (largest neighbour value)
  // is chosen. 0 = the paper's rule, the lowest cell. An obstacle next to a cell often reaches
  // into it while the cell's own histogram, mostly ground, still reads low; landsight's
  // default (SslParams::grid_neighbour_weight) is measured in results/paper-experiments.md.
  double neighbour_weight = 0.0;  // >= 0, finite
  void validate() const;   // throws Error naming the field
};

struct GridChoice {
  bool no_safe_cell = true;  // every cell >= threshold (or NaN): stay / keep searching
  int index = -1;            // the safe cell of lowest risk, row-major (ties: lowest index); with
                             // no safe cell the finite cell of lowest risk, for display; -1 if
                             // all NaN.
  int row = -1, col = -1;
  double value = 0.0;        // its eps-hat
  double risk = 0.0;         // value + neighbour_weight * its roughest neighbour's value
  double offset_x_px = 0.0;  // cell centre - principal point, px (+x right in the image)
  double offset_y_px = 0.0;  // px (+y down in the image)
  double move_x_m = 0.0;     // offset_x_px * height / fx, m; 0 when no_safe_cell
  double move_y_m = 0.0;     // offset_y_px * height / fy, m; 0 when no_safe_cell
};

// Picks the landing cell from eps-hat per cell (cell_values: rows * cols, row-major, as
// grid_cells orders them). image_width/height: px, the image the cells were cut from; camera:
// focal lengths fx, fy in px and principal point (negative cx/cy = image centre, as in
// Intrinsics::resolved); height_m: height above the ground, m (> 0, finite).
// The offset is taken from the principal point (the image centre by default): the ground point
// straight below a level camera. Throws Error for a size mismatch or invalid arguments.
GridChoice choose_landing_cell(std::span<const double> cell_values, const GridLandingParams& params,
                               int image_width, int image_height, const Intrinsics& camera,
                               double height_m);

}  // namespace landsight
