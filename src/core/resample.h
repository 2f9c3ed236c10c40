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

#include "landsight/image.h"

namespace landsight {

// `source` resampled to `size` (any channel count; size.width, size.height >= 1). Throws Error
// for an empty source or size.
Image resample_image(const ImageView& source, Shape size);

// The size of an image of `shape` scaled by `scale` (> 0): each side rounded to nearest, at
// least 1.
Shape scaled_shape(Shape shape, double scale);

}  // namespace landsight
