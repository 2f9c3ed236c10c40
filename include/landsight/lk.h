// Stage `lk`: pyramidal Lucas-Kanade tracking (Bouguet), pyramid construction included.
//
// Contract:
//  - The pyramid has `levels` levels above the base (OpenCV's maxLevel); each level is the
//    previous one blurred with the 5x5 Gaussian [1 4 6 4 1]^2/256 and halved (cv::pyrDown,
//    border reflect-101), size ((w+1)/2, (h+1)/2). Levels too small for the window are skipped.
//  - Per point, coarse to fine, the iterative LK on a window x window neighbourhood with
//    Scharr gradients of the previous image, bilinear interpolation, at most max_iterations
//    iterations or until the update is below epsilon px (OpenCV's calcOpticalFlowPyrLK).
//  - status 1 = tracked; 0 = lost: the window left the image, the gradient matrix's minimum
//    eigenvalue (normalised by the window area) was below min_eigenvalue, or a non-finite value.
//  - Accuracy against cv::calcOpticalFlowPyrLK on the same inputs is stated in the tests.
//  - Positions are in pixels of the base image, (0, 0) at the centre of the top-left pixel.
//  - run() allocates nothing after configure() (max_points sizes the buffers).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "landsight/backend.h"
#include "landsight/image.h"

namespace landsight {

struct Point2f {
  float x = 0.0f;
  float y = 0.0f;
};

struct LkParams {
  int window = 21;            // odd, >= 3: window side in px at every level
  int levels = 3;             // pyramid levels above the base, 0..8
  int max_iterations = 30;    // per level, >= 1
  double epsilon = 0.01;      // px: stop when the update is smaller
  double min_eigenvalue = 1e-4;
  int max_points = 1024;      // capacity reserved at configure()
  void validate() const;
};

class LkStage {
 public:
  virtual ~LkStage() = default;
  virtual std::string name() const = 0;  // e.g. "lk/scalar"
  virtual void configure(Shape shape, const LkParams& params) = 0;
  // Tracks `points` from `prev` to `next` (both grey, the configured shape). `tracked` and
  // `status` must have points.size() elements; points.size() <= max_points.
  virtual void run(const GreyView& prev, const GreyView& next, std::span<const Point2f> points,
                   std::span<Point2f> tracked, std::span<std::uint8_t> status) = 0;
};

std::unique_ptr<LkStage> make_lk(Backend backend);

}  // namespace landsight
