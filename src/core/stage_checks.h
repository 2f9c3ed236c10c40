// The configure() checks that every backend of a stage makes alike, so that a bad shape,
// dictionary or regression gets the same message whichever backend was asked for. `stage`
// prefixes the messages ("texton", "segment/opencl").
#pragma once

#include <string_view>

#include "landsight/image.h"
#include "landsight/regression.h"
#include "landsight/segment.h"
#include "landsight/texton.h"

namespace landsight {

// Validates the dictionary; the shape must be non-empty and hold one patch; max_patches >= 1.
void check_texton_configure(std::string_view stage, Shape shape, const TextonDictionary& dictionary,
                            int max_patches);

// Validates params and dictionary; the window must hold a patch and fit in the image; the
// regression must have one finite weight per texton and a finite intercept.
void check_segment_configure(std::string_view stage, Shape shape, const TextonDictionary& dictionary,
                             const LinearRegression& regression, const SegmentParams& params);

}  // namespace landsight
