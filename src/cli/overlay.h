// The loop's decision drawn on a frame (run's overlays, demo's landing picture): the grid, the
// chosen landing cell in green, eps-hat per cell, the phase and the obstacle flag.
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include "landsight/image.h"
#include "landsight/model.h"
#include "landsight/ssl_loop.h"

namespace landsight::cli {

// `background`: CV_8UC1 or CV_8UC3, the frame; `appearance`: the frame in the model's format
// (may be empty: no per-cell values); `number`: the frame number (per-cell patch seeds).
cv::Mat overlay_image(const cv::Mat& background, const ImageView& appearance, long number,
                      const SslDecision& d, const std::optional<Model>& model,
                      const SslParams& params);

}  // namespace landsight::cli
