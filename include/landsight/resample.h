// Resampling an 8-bit image to another size, for the ground-scale normalisation of the
// appearance half: a frame taken from k times the height of the training frames shows the
// ground k times smaller, so it is resampled k times larger before its patches are cut, and the
// textons see the ground at the scale they were learnt at.
//
// Separable, with per-axis tap tables: enlarging interpolates linearly between the two nearest
// pixel centres (as OpenCV's INTER_LINEAR: source coordinate (x + 0.5) / s - 0.5, clamped to the
// edge); shrinking averages the source pixels under each output pixel, weighted by overlap (as
// INTER_AREA), so that fine texture is not aliased into coarse texture. Rounds to nearest.
#pragma once

#include <vector>

#include "landsight/image.h"

namespace landsight {

// Resamples frame after frame without allocating once the sizes settle: the tap tables and the
// intermediate rows are kept while the source and target sizes stay the same.
class Resampler {
 public:
  // `source` resampled to `size` into `out` (any channel count; size.width, size.height >= 1;
  // `out` is reallocated only when its size or channel count differs). Throws Error for an
  // empty source or size.
  void run(const ImageView& source, Shape size, Image& out);

 private:
  struct Taps {
    std::vector<int> first;     // per output index: its first tap in index / weight
    std::vector<int> index;     // source indices
    std::vector<float> weight;  // their weights (sum 1 per output index)
  };
  static Taps axis_taps(int in, int out);
  Shape from_, to_;
  Taps tx_, ty_;
  std::vector<float> mid_, acc_;
};

// The same, once: `source` resampled to `size`.
Image resample_image(const ImageView& source, Shape size);

// The size of an image of `shape` scaled by `scale` (> 0): each side rounded to nearest, at
// least 1.
Shape scaled_shape(Shape shape, double scale);

}  // namespace landsight
