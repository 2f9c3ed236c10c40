// segment/scalar — the reference sliding-window roughness map (landsight/segment.h).
//
// Mapping to loops:
//  - sampled: windows in raster order; per window its `patches` positions (drawn once, at
//    configure(), with draw_patch_positions(window rect, seed + w): they depend only on the
//    parameters, and drawing them in run() would allocate), labelled by the shared exact integer
//    kernel (scalar/texton_kernel.h), counted, normalised like texton/scalar (float count / n)
//    and passed through LinearRegression::predict.
//  - exact: one pass of the same kernel over every patch position (the label grid), then one
//    integral image of per-position weights, then one 4-corner box sum per window. Weights are
//    held in int64 fixed point (see quantise_weights): the box sums are then exact integers, so
//    the only error is the weight rounding (~2^-40 of the largest weight, independent of the
//    image size and of where the window sits), and any other backend (SIMD, or an OpenCL device
//    without fp64) can reproduce the sums bit for bit. A double integral image would instead
//    lose precision with the magnitude of the running sum and the cancellation of the corners.
// Borders: none. Windows exist only where they fit (cols = (W - window) / stride + 1; the right
// and bottom remainder of fewer than `stride` pixels is not covered by a window start); patch
// positions are those where the whole patch lies inside the window, so every pixel read is
// inside the image.
// Allocation: configure() sizes every buffer; run() allocates nothing (messages are built only
// when a check fails).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "scalar/texton_kernel.h"

namespace landsight::scalar {
namespace {

// Sampled mode keeps every window's positions; past this many (8 bytes each) the parameters are
// rejected rather than exhausting memory (default parameters at 320x240 need 163,200).
constexpr std::size_t kMaxSampledPositions = std::size_t{1} << 26;
// Largest |integral image entry| in fixed point: 2^60 leaves headroom so that the 4-corner box
// sum's intermediate differences cannot overflow int64 either.
constexpr double kIntegralLimit = 0x1.0p60;

std::string shape_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

class SegmentScalar final : public SegmentStage {
 public:
  std::string name() const override { return "segment/scalar"; }

  void configure(Shape shape, const TextonDictionary& dictionary,
                 const LinearRegression& regression, const SegmentParams& params) override {
    configured_ = false;
    params.validate();
    dictionary.validate();
    const int p = dictionary.patch_size;
    require(shape.width >= 1 && shape.height >= 1,
            "segment: image shape " + shape_text(shape.width, shape.height) + " is empty");
    require(params.window >= p, "segment.window = " + std::to_string(params.window) +
                                    " is smaller than the " + std::to_string(p) + "x" +
                                    std::to_string(p) + " texton patch");
    require(params.window <= shape.width && params.window <= shape.height,
            "segment.window = " + std::to_string(params.window) + " does not fit in the " +
                shape_text(shape.width, shape.height) + " image");
    require(regression.weights.size() == static_cast<std::size_t>(dictionary.textons),
            "segment: the regression has " + std::to_string(regression.weights.size()) +
                " weights, the dictionary " + std::to_string(dictionary.textons) + " textons");
    require(std::isfinite(regression.intercept),
            "segment: the regression intercept is not finite");
    for (std::size_t k = 0; k < regression.weights.size(); ++k) {
      require(std::isfinite(regression.weights[k]),
              "segment: regression weight " + std::to_string(k) + " is not finite");
    }

    kernel_.configure(dictionary);
    shape_ = shape;
    params_ = params;
    regression_ = regression;
    grid_.cols = (shape.width - params.window) / params.stride + 1;
    grid_.rows = (shape.height - params.window) / params.stride + 1;
    const std::size_t windows = static_cast<std::size_t>(grid_.rows) * grid_.cols;

    // Release the other mode's buffers: a stage reconfigured from one mode to the other keeps
    // only what it uses.
    positions_.clear();
    positions_.shrink_to_fit();
    window_labels_.clear();
    counts_.clear();
    histogram_.clear();
    label_grid_.clear();
    label_grid_.shrink_to_fit();
    integral_.clear();
    integral_.shrink_to_fit();
    fixed_weights_.clear();

    if (params.mode == SegmentMode::sampled) {
      const auto per_window = static_cast<std::size_t>(params.patches);
      require(windows <= kMaxSampledPositions / per_window,
              "segment: sampled mode needs " + std::to_string(windows) + " windows x " +
                  std::to_string(per_window) + " patches, more than the " +
                  std::to_string(kMaxSampledPositions) +
                  " positions allowed (raise segment.stride or lower segment.patches)");
      positions_.resize(windows * per_window);
      for (std::size_t w = 0; w < windows; ++w) {
        const int x0 = static_cast<int>(w % grid_.cols) * params.stride;
        const int y0 = static_cast<int>(w / grid_.cols) * params.stride;
        draw_patch_positions(x0, y0, params.window, params.window, p, params.seed + w,
                             std::span(positions_).subspan(w * per_window, per_window));
      }
      window_labels_.assign(per_window, 0);
      counts_.assign(static_cast<std::size_t>(dictionary.textons), 0);
      histogram_.assign(static_cast<std::size_t>(dictionary.textons), 0.0f);
    } else {
      label_cols_ = shape.width - p + 1;
      label_rows_ = shape.height - p + 1;
      label_grid_.assign(static_cast<std::size_t>(label_rows_) * label_cols_, 0);
      integral_.assign(static_cast<std::size_t>(label_rows_ + 1) * (label_cols_ + 1), 0);
      quantise_weights(label_grid_.size());
      const int m = params.window - p + 1;  // patch positions per window side
      inv_scale_n_ = 1.0 / (fixed_scale_ * static_cast<double>(m) * m);
    }
    configured_ = true;
  }

  SegmentGrid grid() const override { return grid_; }

  void run(const ImageView& image, std::span<float> map) override {
    if (!configured_) throw Error("segment: run() before configure()");
    check_inputs(image, map);
    if (params_.mode == SegmentMode::sampled) {
      run_sampled(image, map);
    } else {
      run_exact(image, map);
    }
  }

  std::span<const std::uint16_t> labels() const override { return label_grid_; }

 private:
  // Fixed point for the weights: q_k = round(w_k * 2^e) with the largest 2^e for which the
  // integral image, |sum of all positions' q| <= positions * max|q|, stays within
  // kIntegralLimit. A power of two so that dividing by it again is exact.
  void quantise_weights(std::size_t positions) {
    double max_abs = 0.0;
    for (double w : regression_.weights) max_abs = std::max(max_abs, std::fabs(w));
    fixed_scale_ = 1.0;
    if (max_abs > 0.0) {
      // Leave one position of slack for llround rounding each q up by at most 0.5.
      const double budget = kIntegralLimit / static_cast<double>(positions + 1);
      int exponent = 0;
      std::frexp(budget / max_abs, &exponent);  // budget / max_abs in [2^(e-1), 2^e)
      fixed_scale_ = std::ldexp(1.0, exponent - 1);
    }
    fixed_weights_.resize(regression_.weights.size());
    for (std::size_t k = 0; k < fixed_weights_.size(); ++k) {
      fixed_weights_[k] = std::llround(regression_.weights[k] * fixed_scale_);
    }
  }

  void run_sampled(const ImageView& image, std::span<float> map) {
    const auto per_window = static_cast<std::size_t>(params_.patches);
    const float n = static_cast<float>(per_window);
    const std::span<const PatchPosition> all(positions_);
    for (std::size_t w = 0; w < map.size(); ++w) {
      texton_kernel::label_positions(kernel_, image, all.subspan(w * per_window, per_window),
                                     window_labels_);
      std::fill(counts_.begin(), counts_.end(), 0u);
      for (std::uint16_t label : window_labels_) ++counts_[label];
      // The same normalisation as texton/scalar, so a window's value equals predict() on the
      // histogram the texton stage would give for these positions.
      for (std::size_t k = 0; k < counts_.size(); ++k) {
        histogram_[k] = static_cast<float>(counts_[k]) / n;
      }
      map[w] = static_cast<float>(regression_.predict(histogram_));
    }
  }

  void run_exact(const ImageView& image, std::span<float> map) {
    texton_kernel::label_grid(kernel_, image, label_grid_);

    // integral_[(y + 1) * stride + (x + 1)] = sum of q over label positions (<= x, <= y); row 0
    // and column 0 stay zero (set at configure), so a box needs no border cases.
    const std::size_t istride = static_cast<std::size_t>(label_cols_) + 1;
    for (int y = 0; y < label_rows_; ++y) {
      const std::uint16_t* row_labels = label_grid_.data() + static_cast<std::size_t>(y) * label_cols_;
      const std::int64_t* above = integral_.data() + static_cast<std::size_t>(y) * istride + 1;
      std::int64_t* out = integral_.data() + static_cast<std::size_t>(y + 1) * istride + 1;
      std::int64_t row_sum = 0;
      for (int x = 0; x < label_cols_; ++x) {
        row_sum += fixed_weights_[row_labels[x]];
        out[x] = above[x] + row_sum;
      }
    }

    const int m = params_.window - kernel_.patch_size() + 1;
    const double intercept = regression_.intercept;
    for (int i = 0; i < grid_.rows; ++i) {
      const std::size_t y0 = static_cast<std::size_t>(i) * params_.stride;
      const std::int64_t* top = integral_.data() + y0 * istride;
      const std::int64_t* bottom = top + static_cast<std::size_t>(m) * istride;
      float* out = map.data() + static_cast<std::size_t>(i) * grid_.cols;
      for (int j = 0; j < grid_.cols; ++j) {
        const std::size_t x0 = static_cast<std::size_t>(j) * params_.stride;
        const std::int64_t box = (bottom[x0 + m] - bottom[x0]) - (top[x0 + m] - top[x0]);
        out[j] = static_cast<float>(intercept + static_cast<double>(box) * inv_scale_n_);
      }
    }
  }

  void check_inputs(const ImageView& image, std::span<float> map) const {
    if (image.empty() || image.shape() != shape_ || image.channels != kernel_.channels() ||
        image.stride < static_cast<std::ptrdiff_t>(image.width) * image.channels) {
      throw Error("segment: image " + shape_text(image.width, image.height) + " with " +
                  std::to_string(image.channels) + " channels (stride " +
                  std::to_string(image.stride) + "), configured for " +
                  shape_text(shape_.width, shape_.height) + " with " +
                  std::to_string(kernel_.channels()) + " channels");
    }
    const std::size_t expected = static_cast<std::size_t>(grid_.rows) * grid_.cols;
    if (map.size() != expected) {
      throw Error("segment: map.size() = " + std::to_string(map.size()) + ", expected " +
                  std::to_string(expected) + " (" + std::to_string(grid_.rows) + " rows x " +
                  std::to_string(grid_.cols) + " cols)");
    }
  }

  texton_kernel::NearestTexton kernel_;
  Shape shape_;
  SegmentParams params_;
  LinearRegression regression_;
  SegmentGrid grid_;
  bool configured_ = false;

  // sampled mode
  std::vector<PatchPosition> positions_;  // [window][patch], raster order of windows
  std::vector<std::uint16_t> window_labels_;
  std::vector<std::uint32_t> counts_;
  std::vector<float> histogram_;

  // exact mode
  int label_cols_ = 0;
  int label_rows_ = 0;
  std::vector<std::uint16_t> label_grid_;    // (H - p + 1) x (W - p + 1)
  std::vector<std::int64_t> integral_;       // (label_rows_ + 1) x (label_cols_ + 1)
  std::vector<std::int64_t> fixed_weights_;  // round(weight * fixed_scale_) per texton
  double fixed_scale_ = 1.0;
  double inv_scale_n_ = 1.0;  // 1 / (fixed_scale_ * positions per window)
};

}  // namespace

std::unique_ptr<SegmentStage> make_segment_stage() { return std::make_unique<SegmentScalar>(); }

}  // namespace landsight::scalar
