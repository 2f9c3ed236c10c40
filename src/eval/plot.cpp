// Line charts with axes, ticks, a legend and shaded bands (see plot.h).
#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace landsight::eval {
namespace {

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks.
double tick_step(double span, int target) {
  const double raw = span / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

std::string tick_text(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void draw_dashed(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& c, int t) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int dashes = std::max(1, static_cast<int>(len / 6));
  for (int i = 0; i < dashes; i += 2) {
    const double s0 = static_cast<double>(i) / dashes, s1 = std::min(1.0, (i + 1.0) / dashes);
    cv::line(img, a + (b - a) * s0, a + (b - a) * s1, c, t, cv::LINE_AA);
  }
}

}  // namespace

cv::Scalar series_colour(int index) {
  static const cv::Scalar colours[] = {
      {180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
      {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  return colours[static_cast<std::size_t>(index) % (sizeof colours / sizeof colours[0])];
}

cv::Mat draw_chart(const Chart& chart, int width, int height) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 64, right = 16, top = 30, bottom = 46;
  const cv::Rect area(left, top, width - left - right, height - top - bottom);

  double x0 = chart.x_min, x1 = chart.x_max, y0 = chart.y_min, y1 = chart.y_max;
  if (x0 >= x1 || y0 >= y1) {
    double ax0 = std::numeric_limits<double>::infinity(), ax1 = -ax0, ay0 = ax0, ay1 = -ax0;
    for (const Series& s : chart.series) {
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        ax0 = std::min(ax0, s.x[i]);
        ax1 = std::max(ax1, s.x[i]);
        ay0 = std::min(ay0, s.y[i]);
        ay1 = std::max(ay1, s.y[i]);
      }
    }
    if (!(ax0 < ax1)) { ax0 = 0; ax1 = 1; }
    if (!(ay0 < ay1)) { ay0 = 0; ay1 = ay1 > 0 ? ay1 : 1; }
    if (chart.x_min >= chart.x_max) { x0 = ax0; x1 = ax1; }
    if (chart.y_min >= chart.y_max) { y0 = std::min(0.0, ay0); y1 = ay1 + 0.05 * (ay1 - ay0); }
  }
  const auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(area.x + (x - x0) / (x1 - x0) * area.width)),
                     static_cast<int>(std::lround(area.y + area.height -
                                                  (y - y0) / (y1 - y0) * area.height)));
  };

  for (const Band& b : chart.bands) {
    const cv::Point a = px(std::max(b.x0, x0), y1), c = px(std::min(b.x1, x1), y0);
    if (c.x > a.x) cv::rectangle(img, cv::Rect(a, c), b.colour, cv::FILLED);
  }
  // Grid and ticks.
  const double xs = tick_step(x1 - x0, 8), ys = tick_step(y1 - y0, 6);
  const double font = 0.38;
  for (double x = std::ceil(x0 / xs) * xs; x <= x1 + 1e-9 * xs; x += xs) {
    cv::line(img, px(x, y0), px(x, y1), cv::Scalar(235, 235, 235), 1);
    cv::putText(img, tick_text(x, xs), px(x, y0) + cv::Point(-10, 16), cv::FONT_HERSHEY_SIMPLEX,
                font, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  for (double y = std::ceil(y0 / ys) * ys; y <= y1 + 1e-9 * ys; y += ys) {
    cv::line(img, px(x0, y), px(x1, y), cv::Scalar(235, 235, 235), 1);
    cv::putText(img, tick_text(y, ys), px(x0, y) + cv::Point(-44, 4), cv::FONT_HERSHEY_SIMPLEX,
                font, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  cv::rectangle(img, area, cv::Scalar(80, 80, 80), 1);
  if (chart.diagonal) draw_dashed(img, px(x0, y0), px(x1, y1), cv::Scalar(150, 150, 150), 1);

  cv::Mat plot = img(area);
  for (const Series& s : chart.series) {
    bool have = false;
    cv::Point last;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have = false;
        continue;
      }
      const double yc = std::clamp(s.y[i], y0, y1);
      const cv::Point p = px(s.x[i], yc);
      if (have) {
        if (s.dashed) {
          draw_dashed(img, last, p, s.colour, s.thickness);
        } else {
          cv::line(img, last, p, s.colour, s.thickness, cv::LINE_AA);
        }
      }
      last = p;
      have = true;
    }
  }
  (void)plot;

  cv::putText(img, chart.title, cv::Point(left, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, chart.x_label, cv::Point(area.x + area.width / 2 - 40, height - 8),
              cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, chart.y_label, cv::Point(4, top - 6), cv::FONT_HERSHEY_SIMPLEX, 0.42,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // Legend, top right inside the plot.
  int row = 0;
  const auto legend = [&](const std::string& text, const cv::Scalar& c, bool box) {
    const cv::Point at(area.x + area.width - 190, area.y + 16 + 16 * row++);
    if (box) {
      cv::rectangle(img, cv::Rect(at.x, at.y - 8, 18, 10), c, cv::FILLED);
    } else {
      cv::line(img, at + cv::Point(0, -3), at + cv::Point(18, -3), c, 2, cv::LINE_AA);
    }
    cv::putText(img, text, at + cv::Point(24, 0), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  for (const Series& s : chart.series) {
    if (!s.label.empty()) legend(s.label, s.colour, false);
  }
  if (!chart.band_label.empty() && !chart.bands.empty()) {
    legend(chart.band_label, chart.bands.front().colour, true);
  }
  return img;
}

}  // namespace landsight::eval
