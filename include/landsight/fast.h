// Stage `fast`: FAST-9 corner detection (16-pixel Bresenham circle of radius 3).
//
// Contract (every backend, bit-exact with each other and with cv::FAST(TYPE_9_16)):
//  - A pixel p is a corner when 9 contiguous circle pixels are all > I(p) + threshold or all
//    < I(p) - threshold. Pixels within 3 px of the image border are never tested.
//  - score: OpenCV's FAST score (cv::KeyPoint::response of cv::FAST with NMS) — the largest
//    threshold for which p is still a corner. cv::FAST without NMS reports 0 instead; this
//    stage always reports the score.
//  - nonmax: a corner is kept when its score is strictly greater than the score of each of its 8
//    neighbours (0 for neighbours that are not corners), as cv::FAST with nonmaxSuppression.
//  - run() returns the corners sorted by (y, x). The span stays valid until the next run() or
//    configure() on the same object.
//  - run() allocates nothing: configure() reserves room for every pixel of the shape.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "landsight/backend.h"
#include "landsight/image.h"

namespace landsight {

struct Corner {
  std::int32_t x = 0;
  std::int32_t y = 0;
  std::int32_t score = 0;
  friend bool operator==(const Corner&, const Corner&) = default;
};

struct FastParams {
  int threshold = 20;   // intensity difference, 1..254
  bool nonmax = true;   // 3x3 non-maximum suppression on the score
  void validate() const;  // throws Error naming the bad field
};

class FastStage {
 public:
  virtual ~FastStage() = default;
  // Self-reported implementation name, e.g. "fast/avx2".
  virtual std::string name() const = 0;
  // Validates params, allocates every buffer, builds kernels. Shape must be at least 7x7.
  virtual void configure(Shape shape, const FastParams& params) = 0;
  // Detects corners in `image` (grey, the configured shape, any stride). Throws Error if the
  // image does not match the configured shape or configure() was not called.
  virtual std::span<const Corner> run(const GreyView& image) = 0;
};

std::unique_ptr<FastStage> make_fast(Backend backend);

// Corner selection after detection (host side, shared by all backends).
//  - Candidates are ranked by score (descending), ties by smaller y, then smaller x.
//  - Greedily, a candidate is dropped when a kept corner lies within min_distance (Euclidean,
//    strictly closer than min_distance) of it; min_distance 0 keeps all.
//  - At most max_corners are kept (0 = no limit).
//  - Optional spatial budget (grid_cols x grid_rows > 1 cells, equal parts of the image, and a
//    max_corners limit): a first pass keeps, strongest first, at most ceil(max_corners / cells)
//    corners per cell; a second pass fills the remaining places with the strongest corners left,
//    wherever they are. Without it a strongly textured part of the view can take every place, and
//    the flow fit then sees only that part (an obstacle's top taken for the ground, or a weakly
//    textured obstacle missed). 1 x 1, the default, is plain "strongest first".
//  - The result is sorted by (y, x).
struct SelectParams {
  double min_distance = 10.0;  // px, >= 0
  int max_corners = 25;        // >= 0, 0 = unlimited
  int grid_cols = 1;           // 1..64: budget cells across the image
  int grid_rows = 1;           // 1..64: budget cells down the image
  void validate() const;
};

class CornerSelector {
 public:
  // Reserves buffers for up to width*height candidates; select() then allocates nothing.
  void configure(Shape shape, const SelectParams& params);
  std::span<const Corner> select(std::span<const Corner> candidates);

 private:
  Shape shape_{};
  SelectParams params_{};
  std::vector<Corner> ranked_;
  std::vector<Corner> kept_;
  std::vector<std::uint8_t> decided_;      // per ranked candidate: settled by the budget pass
  std::vector<int> cell_counts_;           // per budget cell: corners kept in the budget pass
  std::vector<std::int32_t> grid_head_;  // spatial hash of kept corners, cell = min_distance
  std::vector<std::int32_t> grid_next_;
  int grid_cols_ = 0;
  int grid_rows_ = 0;
};

}  // namespace landsight
