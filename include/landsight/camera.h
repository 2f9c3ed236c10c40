// Pinhole camera intrinsics and the geometry helpers that use them.
//
// Axis convention (camera frame, right-handed): x to the right in the image, y down in the
// image, z along the optical axis, away from the camera (towards the ground for a downward
// camera). Gyro rates (wx, wy, wz) are about these axes in rad/s.
#pragma once

namespace landsight {

struct Intrinsics {
  double fx = 343.1211;  // px
  double fy = 348.5053;  // px
  double cx = -1.0;      // px; negative = image centre ((width - 1) / 2)
  double cy = -1.0;      // px; negative = image centre ((height - 1) / 2)
  void validate() const;
  // With cx/cy resolved for an image of the given size.
  Intrinsics resolved(int width, int height) const;
};

}  // namespace landsight
