// The exact-mode window map of a regression that is not linear in the histogram (features sqrt,
// landsight/regression.h), shared by every segment backend (the CPU driver, and the OpenCL
// backend on the label grid it reads back).
//
// With features = histogram the map is a box sum of per-position weights (one integral image:
// backends/scalar/segment_scalar.cpp). With sqrt(q) a window's value needs its whole histogram,
// so it is counted, in one sweep over the label grid:
//  - per band of windows (window row i: label rows y0 .. y0 + m - 1, y0 = i * stride), every
//    label column's counts of each texton over those m rows; moving to the next band removes the
//    `stride` rows that leave and adds those that enter;
//  - along the band, a window's counts are the sum of its m columns' counts; the next window
//    removes the `stride` columns that leave and adds those that enter;
//  - value = response(intercept + sum_k weights[k] * sqrt(count_k / n)) (n = m * m), with
//    sqrt(c / n) tabulated for c = 0 .. n at configure(), summed in texton order in double, and
//    the regression target's response (identity, or exp(.) - c of a log target).
// The counts are exact integers and the sums follow one order, so every backend that calls this
// gives the same map bit for bit; it equals predict() on the window's histogram to within float
// rounding of the bins (~1e-7 relative). Cost per frame: (2 * stride) column updates of K counts
// per window and per band row (~0.2 ms at 320x240, window 50, stride 4, 50 textons).
// configure() sizes everything; run() allocates nothing.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "landsight/regression.h"

namespace landsight {

class WindowCountMap {
 public:
  // label_cols x label_rows: the label grid; m: patch positions per window side; windows
  // cols x rows at `stride`. Throws Error when a window does not fit the grid.
  void configure(int label_cols, int label_rows, int m, int stride, int cols, int rows,
                 const LinearRegression& regression);
  // labels: label_rows x label_cols, row-major, each < textons; map: rows x cols.
  void run(const std::uint16_t* labels, std::span<float> map);

 private:
  int label_cols_ = 0, label_rows_ = 0, m_ = 0, stride_ = 0, cols_ = 0, rows_ = 0, textons_ = 0;
  LinearRegression regression_;
  std::vector<double> sqrt_share_;         // [n + 1] sqrt(c / n)
  std::vector<std::uint32_t> column_;      // [label_cols][textons] counts over the band's rows
  std::vector<std::uint32_t> window_;      // [textons] counts of the current window
};

}  // namespace landsight
