#include "io/segment_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::io {
namespace {

// Five control points of "inferno" (RGB), evenly spaced in t. Interpolating linearly between
// them keeps the lightness monotonic, which is what "light = obstacle" needs.
constexpr std::array<std::array<double, 3>, 5> kInfernoRgb = {{
    {0.0, 0.0, 4.0},
    {87.0, 16.0, 110.0},
    {188.0, 55.0, 84.0},
    {249.0, 142.0, 9.0},
    {252.0, 255.0, 164.0},
}};

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// The window index (along one axis) whose stride-wide block around its centre holds pixel v:
// block j covers [j * stride + (window - stride) / 2, ... + stride), clamped to the grid.
int window_of(int v, int window, int stride, int count) {
  const int offset = (window - stride) / 2;
  const int j = v >= offset ? (v - offset) / stride : -1;
  return std::clamp(j, 0, count - 1);
}

void check_map(std::span<const float> map, const SegmentMapGeometry& g) {
  g.validate();
  const std::size_t expected = static_cast<std::size_t>(g.grid.rows) * g.grid.cols;
  if (map.size() != expected) {
    throw Error("segment map: " + std::to_string(map.size()) + " values, expected " +
                std::to_string(expected) + " (" + std::to_string(g.grid.rows) + " rows x " +
                std::to_string(g.grid.cols) + " cols)");
  }
}

// Whether pixel v (along one axis) lies in some window's stride-wide block.
bool covered(int v, int window, int stride, int count) {
  const int offset = (window - stride) / 2;
  return v >= offset && v < offset + count * stride;
}

}  // namespace

double anchored_position(double value, double threshold) {
  if (!(value > 0.0) || !(threshold > 0.0)) return 0.0;
  return std::clamp(0.5 + std::log2(value / threshold) / (2.0 * kAnchoredOctaves), 0.0, 1.0);
}

cv::Vec3b no_data_colour(int x, int y) {
  return ((x + y) / 3) % 3 == 0 ? cv::Vec3b(90, 90, 90) : cv::Vec3b(160, 160, 160);
}

cv::Mat anchored_legend(double threshold, int width) {
  const int bar_h = 14, h = 52, left = 10, swatch = 60;
  const int bar_w = std::max(40, width - 2 * left - swatch - 20);
  cv::Mat out(h, width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int x = 0; x < bar_w; ++x) {
    const cv::Vec3b c = segment_colour(static_cast<double>(x) / (bar_w - 1));
    cv::line(out, {left + x, 4}, {left + x, 4 + bar_h}, cv::Scalar(c[0], c[1], c[2]));
  }
  const double octaves = kAnchoredOctaves;
  for (int k = -2; k <= 2; ++k) {
    const double t = 0.5 + k / (2.0 * octaves);
    const int x = left + static_cast<int>(std::lround(t * (bar_w - 1)));
    cv::line(out, {x, 4 + bar_h}, {x, 4 + bar_h + 4}, cv::Scalar(0, 0, 0));
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", threshold * std::pow(2.0, k));
    int base = 0;
    const cv::Size sz = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.35, 1, &base);
    const int tx = std::clamp(x - sz.width / 2, 0, width - sz.width);
    cv::putText(out, text, {tx, 4 + bar_h + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(out, "eps-hat (px/frame); threshold in the middle", {left, h - 4},
              cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const int sx = left + bar_w + 20;
  for (int y = 4; y < 4 + bar_h; ++y)
    for (int x = sx; x < std::min(width, sx + swatch); ++x) out.at<cv::Vec3b>(y, x) = no_data_colour(x, y);
  cv::putText(out, "no data", {sx, 4 + bar_h + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return out;
}

void SegmentMapGeometry::validate() const {
  require(image.width >= 1 && image.height >= 1,
          "segment map: image size " + size_text(image.width, image.height) + " is empty");
  require(window >= 1 && window <= image.width && window <= image.height,
          "segment map: window " + std::to_string(window) + " does not fit in the " +
              size_text(image.width, image.height) + " image");
  require(stride >= 1, "segment map: stride " + std::to_string(stride) + " must be >= 1");
  const int cols = (image.width - window) / stride + 1;
  const int rows = (image.height - window) / stride + 1;
  require(grid.rows == rows && grid.cols == cols,
          "segment map: grid " + std::to_string(grid.rows) + "x" + std::to_string(grid.cols) +
              " (rows x cols) does not match window " + std::to_string(window) + ", stride " +
              std::to_string(stride) + " on a " + size_text(image.width, image.height) +
              " image (expected " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
}

cv::Vec3b segment_colour(double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  const double pos = t * static_cast<double>(kInfernoRgb.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(pos), kInfernoRgb.size() - 2);
  const double f = pos - static_cast<double>(i);
  cv::Vec3b bgr;
  for (int c = 0; c < 3; ++c) {
    const double v = kInfernoRgb[i][static_cast<std::size_t>(c)] * (1.0 - f) +
                     kInfernoRgb[i + 1][static_cast<std::size_t>(c)] * f;
    bgr[2 - c] = cv::saturate_cast<std::uint8_t>(v);
  }
  return bgr;
}

cv::Mat render_segment_map(std::span<const float> map, const SegmentMapGeometry& geometry,
                           const SegmentMapRender& render, const cv::Mat& background) {
  check_map(map, geometry);
  require(std::isfinite(render.low) && std::isfinite(render.high),
          "segment map: value range [" + std::to_string(render.low) + ", " +
              std::to_string(render.high) + "] is not finite");
  require(render.alpha >= 0.0 && render.alpha <= 1.0,
          "segment map: alpha = " + std::to_string(render.alpha) + " (allowed: 0..1)");
  const int w = geometry.image.width, h = geometry.image.height;
  const bool blend = render.alpha < 1.0;
  if (blend) {
    require(!background.empty(), "segment map: alpha < 1 needs the input image to blend over");
    require(background.cols == w && background.rows == h,
            "segment map: background " + size_text(background.cols, background.rows) +
                " differs from the map's image size " + size_text(w, h));
    require(background.type() == CV_8UC1 || background.type() == CV_8UC3,
            "segment map: background must be 8-bit grey or BGR (type " +
                std::to_string(background.type()) + ")");
  }

  double low = render.low, high = render.high;
  const bool anchored = render.threshold > 0.0;
  require(!anchored || std::isfinite(render.threshold), "segment map: the threshold is not finite");
  if (!anchored && !(high > low)) {
    const auto [lo, hi] = std::minmax_element(map.begin(), map.end());
    low = *lo;
    high = *hi;
  }
  const double range = high - low;
  std::vector<cv::Vec3b> colours(map.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    colours[i] = segment_colour(anchored ? anchored_position(map[i], render.threshold)
                                : range > 0.0 ? (double(map[i]) - low) / range : 0.0);
  }

  std::vector<int> col_of(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    col_of[static_cast<std::size_t>(x)] =
        window_of(x, geometry.window, geometry.stride, geometry.grid.cols);
  }
  cv::Mat out(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    const int row = window_of(y, geometry.window, geometry.stride, geometry.grid.rows);
    const cv::Vec3b* line = colours.data() + static_cast<std::size_t>(row) * geometry.grid.cols;
    auto* dst = out.ptr<cv::Vec3b>(y);
    const bool row_covered = covered(y, geometry.window, geometry.stride, geometry.grid.rows);
    for (int x = 0; x < w; ++x) {
      cv::Vec3b c = line[col_of[static_cast<std::size_t>(x)]];
      if (render.mark_no_data &&
          !(row_covered && covered(x, geometry.window, geometry.stride, geometry.grid.cols))) {
        c = no_data_colour(x, y);
      }
      if (blend) {
        const cv::Vec3b b = background.type() == CV_8UC3
                                ? background.at<cv::Vec3b>(y, x)
                                : cv::Vec3b::all(background.at<std::uint8_t>(y, x));
        for (int k = 0; k < 3; ++k) {
          c[k] = cv::saturate_cast<std::uint8_t>(render.alpha * c[k] + (1.0 - render.alpha) * b[k]);
        }
      }
      dst[x] = c;
    }
  }
  return out;
}

void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image) {
  require(!image.empty(), "cannot write '" + path.string() + "': the image is empty");
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", image, png)) {
    throw Error("cannot write '" + path.string() + "': PNG encoding failed");
  }
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

std::string segment_map_csv(std::span<const float> map, const SegmentMapGeometry& geometry) {
  check_map(map, geometry);
  std::string out = "row,col,x,y,eps_hat\n";
  out.reserve(out.size() + map.size() * 32);
  const double centre = (geometry.window - 1) / 2.0;
  char line[96];
  for (int i = 0; i < geometry.grid.rows; ++i) {
    for (int j = 0; j < geometry.grid.cols; ++j) {
      const float v = map[static_cast<std::size_t>(i) * geometry.grid.cols + j];
      const int n = std::snprintf(line, sizeof line, "%d,%d,%.1f,%.1f,%.9g\n", i, j,
                                  j * geometry.stride + centre, i * geometry.stride + centre,
                                  static_cast<double>(v));
      out.append(line, static_cast<std::size_t>(n));
    }
  }
  return out;
}

void write_segment_map_csv(const std::filesystem::path& path, std::span<const float> map,
                           const SegmentMapGeometry& geometry) {
  write_file_atomic(path, segment_map_csv(map, geometry));
}

}  // namespace landsight::io
