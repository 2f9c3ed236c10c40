#include "core/window_count_map.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "landsight/error.h"

namespace landsight {
namespace {

// The counts of one label column added to / taken from a window's (restrict: the two never
// overlap, so the loops vectorise).
void add_counts(std::uint32_t* __restrict window, const std::uint32_t* __restrict column, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) window[k] += column[k];
}
void remove_counts(std::uint32_t* __restrict window, const std::uint32_t* __restrict column, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) window[k] -= column[k];
}

}  // namespace

void WindowCountMap::configure(int label_cols, int label_rows, int m, int stride, int cols, int rows,
                               const LinearRegression& regression) {
  require(m >= 1 && stride >= 1 && cols >= 1 && rows >= 1 &&
              (cols - 1) * stride + m <= label_cols && (rows - 1) * stride + m <= label_rows,
          "segment: " + std::to_string(cols) + " x " + std::to_string(rows) + " windows of " +
              std::to_string(m) + " positions at stride " + std::to_string(stride) +
              " do not fit a label grid of " + std::to_string(label_cols) + " x " +
              std::to_string(label_rows));
  label_cols_ = label_cols;
  label_rows_ = label_rows;
  m_ = m;
  stride_ = stride;
  cols_ = cols;
  rows_ = rows;
  textons_ = static_cast<int>(regression.weights.size());
  regression_ = regression;
  const int n = m * m;
  sqrt_share_.resize(static_cast<std::size_t>(n) + 1);
  for (int c = 0; c <= n; ++c) {
    sqrt_share_[static_cast<std::size_t>(c)] =
        regression_feature(regression.features, static_cast<double>(c) / n);
  }
  column_.assign(static_cast<std::size_t>(label_cols) * textons_, 0);
  window_.assign(static_cast<std::size_t>(textons_), 0);
}

void WindowCountMap::run(const std::uint16_t* labels, std::span<float> map) {
  const std::size_t k_count = static_cast<std::size_t>(textons_);
  auto add_row = [&](int y, std::uint32_t delta) {
    const std::uint16_t* row = labels + static_cast<std::size_t>(y) * label_cols_;
    std::uint32_t* col = column_.data();
    for (int x = 0; x < label_cols_; ++x, col += k_count) col[row[x]] += delta;
  };
  // Band 0 from scratch; each later band by its leaving and entering rows (unsigned counts:
  // adding 2^32 - 1 subtracts 1, and no count is ever below what is removed).
  std::fill(column_.begin(), column_.end(), 0u);
  int band_top = 0;
  for (int y = 0; y < m_; ++y) add_row(y, 1u);
  for (int i = 0; i < rows_; ++i) {
    const int top = i * stride_;
    if (top - band_top >= m_) {
      std::fill(column_.begin(), column_.end(), 0u);
      for (int y = top; y < top + m_; ++y) add_row(y, 1u);
    } else {
      for (int y = band_top; y < top; ++y) add_row(y, ~0u);
      for (int y = band_top + m_; y < top + m_; ++y) add_row(y, 1u);
    }
    band_top = top;

    std::fill(window_.begin(), window_.end(), 0u);
    int left = 0;
    auto add_columns = [&](int x0, int x1, bool remove) {
      for (int x = x0; x < x1; ++x) {
        const std::uint32_t* col = column_.data() + static_cast<std::size_t>(x) * k_count;
        if (remove) {
          remove_counts(window_.data(), col, k_count);
        } else {
          add_counts(window_.data(), col, k_count);
        }
      }
    };
    add_columns(0, m_, false);
    float* out = map.data() + static_cast<std::size_t>(i) * cols_;
    for (int j = 0; j < cols_; ++j) {
      const int x0 = j * stride_;
      if (x0 - left >= m_) {
        std::fill(window_.begin(), window_.end(), 0u);
        add_columns(x0, x0 + m_, false);
      } else if (x0 > left) {
        add_columns(left, x0, true);
        add_columns(left + m_, x0 + m_, false);
      }
      left = x0;
      double value = regression_.intercept;
      for (std::size_t k = 0; k < k_count; ++k) value += regression_.weights[k] * sqrt_share_[window_[k]];
      out[j] = static_cast<float>(regression_.response(value));
    }
  }
}

}  // namespace landsight
