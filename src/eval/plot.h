// Small line charts as PNG (OpenCV drawing): the evaluation's ROC curves and roughness traces.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace landsight::eval {

struct Series {
  std::vector<double> x, y;  // NaN points break the line
  cv::Scalar colour{0, 0, 0};
  int thickness = 1;
  bool dashed = false;
  std::string label;         // in the legend when not empty
};

struct Band {
  double x0 = 0, x1 = 0;     // shaded x range (e.g. frames with an obstacle in view)
  cv::Scalar colour{220, 220, 255};
};

struct Chart {
  std::string title, x_label, y_label;
  // Axis ranges; when min >= max the range is taken from the data.
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  std::vector<Series> series;
  std::vector<Band> bands;
  bool diagonal = false;     // the chance line y = x (ROC)
  std::string band_label;    // legend text of the bands
};

cv::Mat draw_chart(const Chart& chart, int width = 720, int height = 420);

// A distinct colour per index (BGR), for several series in one chart.
cv::Scalar series_colour(int index);

}  // namespace landsight::eval
