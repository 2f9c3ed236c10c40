// Output of the segment stage's roughness map (landsight/segment.h): a colour image at the
// input's size (light = obstacle, high eps-hat; dark = safe), optionally blended over the input,
// written as PNG; and the map as CSV. Files are written atomically (io/atomic_file.h): on any
// error no partial file is left.
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "landsight/image.h"
#include "landsight/segment.h"

namespace landsight::io {

// Where the map's windows lie in the image: the stage's grid and the parameters it ran with.
struct SegmentMapGeometry {
  Shape image;       // the input's size, px
  SegmentGrid grid;  // rows x cols windows
  int window = 50;   // px
  int stride = 4;    // px
  // Throws Error unless grid == ((H - window) / stride + 1) x ((W - window) / stride + 1).
  void validate() const;
};

struct SegmentMapRender {
  // Values shown darkest and lightest; values outside are clamped. When high <= low (the
  // default, 0 and 0), the map's own minimum and maximum are used (a flat map is all dark).
  // A caller with a threshold typically passes [0, 2 * threshold].
  double low = 0.0;
  double high = 0.0;
  // Weight of the map over the background image, in [0, 1]; 1 = the map alone.
  double alpha = 1.0;
  // > 0: a scale anchored on this obstacle threshold, the same in every picture (low and high
  // are then ignored): log2(value / threshold) from -kAnchoredOctaves to +kAnchoredOctaves onto
  // [0, 1], so the threshold is the middle colour; values <= 0 are the darkest.
  double threshold = 0.0;
  // Pixels no window covers (the borders, where a window centred there would not fit) drawn as
  // "no data" (grey hatching) instead of the nearest window's value.
  bool mark_no_data = false;
};

inline constexpr double kAnchoredOctaves = 2.0;

// Position in [0, 1] of `value` on the anchored scale of `threshold` (> 0).
double anchored_position(double value, double threshold);
// The "no data" colour of pixel (x, y): grey diagonal hatching.
cv::Vec3b no_data_colour(int x, int y);

// A colour bar for the anchored scale, `width` px wide: the colours, ticks at threshold / 4,
// / 2, x 1, x 2, x 4 with their values, and a "no data" swatch.
cv::Mat anchored_legend(double threshold, int width);

// The colour of value t in [0, 1] (clamped) on landsight's fixed map: near-black blue-violet
// through red and orange to pale yellow, its lightness increasing monotonically (control points
// of matplotlib's "inferno"). BGR order, as OpenCV stores colour.
cv::Vec3b segment_colour(double t);

// Renders `map` (row-major grid.rows x grid.cols, as the stage writes it) as a CV_8UC3 image of
// geometry.image's size. Each pixel takes the value of the window whose centre is nearest along
// each axis: every window paints the stride x stride block around its centre, and the windows
// on the edge extend to the image border (no interpolation: the pixels show the computed values)
// unless render.mark_no_data says to hatch the pixels no block covers.
// `background` (CV_8UC1 or CV_8UC3, the input's size) is used when alpha < 1; it may be empty
// only when alpha == 1. Throws Error on size or type mismatch, non-finite range or alpha out of
// [0, 1].
cv::Mat render_segment_map(std::span<const float> map, const SegmentMapGeometry& geometry,
                           const SegmentMapRender& render, const cv::Mat& background = cv::Mat());

// Encodes `image` as PNG and writes it atomically. Throws Error naming the path.
void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image);

// The map as CSV: header "row,col,x,y,eps_hat", one line per window in raster order; x, y are
// the window centre in pixel coordinates (pixel k's centre is k, so a 50 px window starting at
// 0 has its centre at 24.5); eps_hat printed with 9 significant digits (round-trips a float).
std::string segment_map_csv(std::span<const float> map, const SegmentMapGeometry& geometry);
void write_segment_map_csv(const std::filesystem::path& path, std::span<const float> map,
                           const SegmentMapGeometry& geometry);

}  // namespace landsight::io
