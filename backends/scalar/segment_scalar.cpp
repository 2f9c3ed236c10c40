// segment/scalar — the reference sliding-window roughness map (landsight/segment.h), and the
// CPU driver every CPU backend shares (simd/segment_driver.h).
//
// Mapping to loops:
//  - sampled: windows in raster order; per window its `patches` positions (drawn once, at
//    configure(), with draw_patch_positions(window rect, seed + w): they depend only on the
//    parameters, and drawing them in run() would allocate), labelled by the shared exact integer
//    kernel (scalar/texton_kernel.h), counted, normalised like texton/scalar (float count / n)
//    and passed through LinearRegression::predict. The same for every CPU backend.
//  - exact: the label grid (every patch position's nearest texton, exactly: the backend's dense
//    kernel where it has one and the textons are bytes, else with the block-sum bounds of
//    simd/segment_driver.h, the backend's kernel on the fast int32 path, the scalar int64 kernel
//    on the wide one), then one integral image of per-position weights, then one
//    4-corner box sum per window, through the target's response (LinearRegression::response:
//    the identity, or exp(.) - c of a log target). Weights are held in int64 fixed point (see quantise_weights):
//    the box sums are then exact integers, so the only error is the weight rounding (~2^-40 of
//    the largest weight, independent of the image size and of where the window sits), and any
//    other backend (SIMD, or an OpenCL device without fp64) can reproduce the sums bit for bit.
//    A double integral image would instead lose precision with the magnitude of the running sum
//    and the cancellation of the corners. A regression in sqrt(q) is not a sum of per-position
//    weights: its windows are counted instead (core/window_count_map.h).
// Borders: none. Windows exist only where they fit (cols = (W - window) / stride + 1; the right
// and bottom remainder of fewer than `stride` pixels is not covered by a window start); patch
// positions are those where the whole patch lies inside the window, so every pixel read is
// inside the image (the fast path's ring copy carries kValuePad readable values past its end).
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
#include "core/stage_checks.h"
#include "core/window_count_map.h"
#include "landsight/error.h"
#include "scalar/texton_kernel.h"
#include "simd/segment_driver.h"
#include "simd/segment_rows.h"

namespace landsight::segment_driver {
namespace {

// Sampled mode keeps every window's positions; past this many (8 bytes each) the parameters are
// rejected rather than exhausting memory (default parameters at 320x240 need 163,200).
constexpr std::size_t kMaxSampledPositions = std::size_t{1} << 26;
// Largest |integral image entry| in fixed point: 2^60 leaves headroom so that the 4-corner box
// sum's intermediate differences cannot overflow int64 either.
constexpr double kIntegralLimit = 0x1.0p60;
// Fast path: every bound, exact e and threshold stays below this (so kPadNorm exceeds them all
// and the argmin key (g & ~31) | lane of a real texton stays below a padding lane's).
constexpr double kFastLimit = 0x1.0p30 - 64.0;
// Fast path: the rotated texton tables stay below this size (else the wide path runs).
constexpr double kMaxRingTableBytes = 16.0 * 1024 * 1024;
// Wide path: |n * bound| and |n * distance| stay below this in int64.
constexpr double kWideLimit = 0x1.0p62;

std::string shape_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::size_t round_up(std::size_t v, std::size_t m) { return (v + m - 1) / m * m; }

// ------------------------------------------------------------------------------------------------
// The scalar kernels of the fast path: one output row (RowInputs from simd/segment_rows.h).

std::int32_t dot16(const std::int16_t* a, const std::int16_t* b, int n) {
  std::int32_t s = 0;
  for (int i = 0; i < n; ++i) s += static_cast<std::int32_t>(a[i]) * b[i];
  return s;
}

// The per-texton loops run over the lanes (textons padded to a multiple of kLaneGroup, padding
// lanes with weights 0 and bound kPadNorm), 32 at a time: constant trip counts the compiler
// vectorises without remainders.
constexpr int kGroup = kLaneGroup;

// g[k] += pb * w[k] (int16 x int16 products: the compiler's widening multiply).
void add_products(std::int32_t* __restrict g, const std::int16_t* __restrict w, std::int16_t pb) {
  for (int k = 0; k < kGroup; ++k) g[k] += static_cast<std::int32_t>(pb) * w[k];
}

// Index of a nearly smallest g: the smallest key (g with its low bits replaced by the index).
// Any texton would be a correct start; this one is the nearest ~95% of the time.
int argmin_key(const std::int32_t* __restrict g, int textons, int lanes, std::int32_t* __restrict keys) {
  int bits = 0;
  while ((1 << bits) < lanes) ++bits;
  const std::int32_t low = (std::int32_t{1} << bits) - 1;
  for (int k = 0; k < lanes; ++k) keys[k] = (g[k] & ~low) | k;
  for (int k = textons; k < lanes; ++k) keys[k] = std::numeric_limits<std::int32_t>::max();
  std::int32_t m = keys[0];
  for (int c = 0; c < lanes; c += kGroup) {
    for (int k = 0; k < kGroup; ++k) m = std::min(m, keys[c + k]);
  }
  return m & low;
}

int count_at_most(const std::int32_t* __restrict g, int lanes, std::int32_t h) {
  int n = 0;
  for (int c = 0; c < lanes; c += kGroup) {
    for (int k = 0; k < kGroup; ++k) n += g[c + k] <= h;
  }
  return n;
}

void scalar_row(const FastTables& t, const RowInputs& in, const RowScratch& scratch,
                std::uint16_t* out) {
  const int k_count = t.textons, lanes = t.lanes, nb = t.blocks, ch = t.channels;
  const int pv = t.padded_values, step = ch * t.patch;
  std::int32_t* g = scratch.bounds;
  std::int32_t* keys = scratch.bounds + lanes;
  for (int x = 0; x < in.cols; ++x) {
    // g_k = ||T_k||^2 - 2 P.T_k: n * (lower bound of the squared distance) - ||P||^2.
    for (int k = 0; k < lanes; ++k) g[k] = t.block_norms[k];
    for (int b = 0; b < nb; ++b) {
      const std::int16_t pb = in.block_base[b][x * ch];
      const std::int16_t* w = t.block_weights + static_cast<std::ptrdiff_t>(b) * lanes;
      for (int c = 0; c < lanes; c += kGroup) add_products(g + c, w + c, pb);
    }
    const int first = argmin_key(g, k_count, lanes, keys);
    const std::int16_t* patch = in.ring + static_cast<std::ptrdiff_t>(x) * step;
    // n e, e = ||t||^2 - 2 p.t = distance - ||p||^2 (the same ||p||^2 for every texton here).
    std::int32_t best_e =
        dot16(patch, in.textons + static_cast<std::ptrdiff_t>(first) * pv, pv) + t.texton_norms[first];
    int best = first;
    // Textons with g_k > n e_best + c0 have bound > distance of the best so far: skipped. Most
    // positions have none but `first` left (whose g never exceeds it).
    std::int32_t h = best_e + in.c0[x];
    if (count_at_most(g, lanes, h) > 1) {
      for (int k = 0; k < k_count; ++k) {
        if (k == first || g[k] > h) continue;
        const std::int32_t e =
            dot16(patch, in.textons + static_cast<std::ptrdiff_t>(k) * pv, pv) + t.texton_norms[k];
        if (e < best_e || (e == best_e && k < best)) {
          best_e = e;
          best = k;
          h = best_e + in.c0[x];
        }
      }
    }
    out[x] = static_cast<std::uint16_t>(best);
  }
}

void scalar_label_grid(const GridJob& job) {
  const FastTables& t = *job.tables;
  segment_rows::run_rows(job, [&](const RowInputs& in, std::uint16_t* out) {
    scalar_row(t, in, job.scratch, out);
  });
}

constexpr SegmentKernels kScalarKernels = {"scalar", std::numeric_limits<int>::max(),
                                           &scalar_label_grid};

// ------------------------------------------------------------------------------------------------
// The wide path (int64, any dictionary the texton kernel accepts): per position the same
// block-sum bounds (from per-channel summed-area tables, uint32 modulo 2^32: every box sum is
// below 2^32, so the modular differences are exact), the exact distance of the texton with the
// smallest bound, then of every texton whose bound does not exceed the best distance so far,
// each with an early exit per patch row once it exceeds that distance.
struct WideLabeller {
  int textons = 0, patch = 0, channels = 0, block = 0, area = 0, fraction_bits = 0;
  bool bounds = false;
  std::vector<std::int64_t> values;        // [texton][value] fixed point
  std::vector<std::int64_t> block_sums;    // [texton][block], block = quadrant * channels + c
  std::vector<std::int64_t> lower;         // [texton] n * bound of the current position
  std::vector<std::uint32_t> sat;          // [channel][(W + 1) * (H + 1)]

  void configure(const TextonDictionary& d, int fraction, Shape shape) {
    textons = d.textons;
    patch = d.patch_size;
    channels = d.channels();
    block = patch / 2;
    area = block * block;
    fraction_bits = fraction;
    const std::size_t len = d.texton_length();
    const double scale = std::ldexp(1.0, fraction);
    values.resize(d.values.size());
    double max_abs = 0.0;
    for (std::size_t i = 0; i < values.size(); ++i) {
      values[i] = std::llround(double(d.values[i]) * scale);
      max_abs = std::max(max_abs, std::fabs(double(values[i])));
    }
    const int nb = 4 * channels;
    const double diff = 255.0 * scale + max_abs;
    bounds = block >= 1 && double(nb) * std::pow(double(area) * diff, 2) < kWideLimit &&
             double(area) * double(len) * diff * diff < kWideLimit;
    block_sums.assign(bounds ? static_cast<std::size_t>(textons) * nb : 0, 0);
    if (bounds) {
      for (int k = 0; k < textons; ++k) {
        for (int b = 0; b < nb; ++b) {
          const int q = b / channels, c = b % channels;
          std::int64_t s = 0;
          for (int r = 0; r < block; ++r)
            for (int i = 0; i < block; ++i)
              s += values[static_cast<std::size_t>(k) * len +
                          (static_cast<std::size_t>((q / 2) * block + r) * patch + (q % 2) * block + i) * channels + c];
          block_sums[static_cast<std::size_t>(k) * nb + b] = s;
        }
      }
    }
    lower.assign(static_cast<std::size_t>(textons), 0);
    sat.assign(bounds ? static_cast<std::size_t>(channels) * (shape.width + 1) * (shape.height + 1) : 0, 0);
  }

  void release() {
    values = {};
    block_sums = {};
    lower = {};
    sat = {};
  }

  // Sum of channel c over the size x size square with top-left (x, y), from the summed-area
  // table (row stride w1 = W + 1).
  std::uint32_t box(int c, int w1, int x, int y, int size) const {
    const std::uint32_t* s = sat.data() + static_cast<std::size_t>(c) * (sat.size() / channels);
    const std::size_t top = static_cast<std::size_t>(y) * w1, bottom = static_cast<std::size_t>(y + size) * w1;
    return s[bottom + x + size] - s[bottom + x] - s[top + x + size] + s[top + x];
  }

  // Squared distance of texton k to the patch at (x, y), or any value > limit once it exceeds it.
  std::int64_t distance(const ImageView& image, int x, int y, int k, std::int64_t limit) const {
    const int row_values = patch * channels;
    const std::int64_t* t = values.data() + static_cast<std::size_t>(k) * patch * row_values;
    std::int64_t s = 0;
    for (int r = 0; r < patch; ++r, t += row_values) {
      const std::uint8_t* src = image.row(y + r) + static_cast<std::ptrdiff_t>(x) * channels;
      for (int j = 0; j < row_values; ++j) {
        const std::int64_t d = (static_cast<std::int64_t>(src[j]) << fraction_bits) - t[j];
        s += d * d;
      }
      if (s > limit) return s;
    }
    return s;
  }

  void label_grid(const ImageView& image, std::uint16_t* labels) {
    const int cols = image.width - patch + 1, rows = image.height - patch + 1;
    const int w1 = image.width + 1, nb = 4 * channels;
    if (bounds) {
      const std::size_t plane = sat.size() / channels;
      for (int c = 0; c < channels; ++c) {
        std::uint32_t* s = sat.data() + static_cast<std::size_t>(c) * plane;
        for (int x = 0; x < w1; ++x) s[x] = 0;
        for (int y = 0; y < image.height; ++y) {
          const std::uint8_t* src = image.row(y);
          std::uint32_t* above = s + static_cast<std::size_t>(y) * w1;
          std::uint32_t* out = above + w1;
          out[0] = 0;
          std::uint32_t run = 0;
          for (int x = 0; x < image.width; ++x) {
            run += src[x * channels + c];
            out[x + 1] = above[x + 1] + run;
          }
        }
      }
    }
    std::int64_t p_blocks[4 * 3] = {};
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        int first = 0;
        if (bounds) {
          for (int b = 0; b < nb; ++b) {
            const int q = b / channels, c = b % channels;
            p_blocks[b] = static_cast<std::int64_t>(box(c, w1, x + (q % 2) * block, y + (q / 2) * block, block))
                          << fraction_bits;
          }
          for (int k = 0; k < textons; ++k) {
            const std::int64_t* tb = block_sums.data() + static_cast<std::size_t>(k) * nb;
            std::int64_t s = 0;
            for (int b = 0; b < nb; ++b) {
              const std::int64_t d = p_blocks[b] - tb[b];
              s += d * d;
            }
            lower[static_cast<std::size_t>(k)] = s;
            if (s < lower[static_cast<std::size_t>(first)]) first = k;
          }
        }
        std::int64_t best_d = distance(image, x, y, first, std::numeric_limits<std::int64_t>::max());
        int best = first;
        for (int k = 0; k < textons; ++k) {
          if (k == first) continue;
          if (bounds && lower[static_cast<std::size_t>(k)] > area * best_d) continue;
          const std::int64_t d = distance(image, x, y, k, best_d);
          if (d < best_d || (d == best_d && k < best)) {
            best_d = d;
            best = k;
          }
        }
        labels[static_cast<std::size_t>(y) * cols + x] = static_cast<std::uint16_t>(best);
      }
    }
  }
};

// ------------------------------------------------------------------------------------------------

class SegmentCpu final : public SegmentStage {
 public:
  explicit SegmentCpu(const SegmentKernels* kernels) : kernels_(kernels) {}

  std::string name() const override { return std::string("segment/") + kernels_->name; }

  void configure(Shape shape, const TextonDictionary& dictionary,
                 const LinearRegression& regression, const SegmentParams& params) override {
    configured_ = false;
    check_segment_configure("segment", shape, dictionary, regression, params);
    const int p = dictionary.patch_size;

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
    counted_ = {};
    release_labeller();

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
      const int m = params.window - p + 1;  // patch positions per window side
      if (regression.features == RegressionFeatures::histogram) {
        integral_.assign(static_cast<std::size_t>(label_rows_ + 1) * (label_cols_ + 1), 0);
        quantise_weights(label_grid_.size());
        inv_scale_n_ = 1.0 / (fixed_scale_ * static_cast<double>(m) * m);
      } else {
        counted_.configure(label_cols_, label_rows_, m, params.stride, grid_.cols, grid_.rows, regression);
      }
      configure_labeller(shape, dictionary);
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

  void release_labeller() {
    kernel_path_ = false;
    dense_words_.clear();
    dense_words_.shrink_to_fit();
    dense_keys_.clear();
    dense_keys_.shrink_to_fit();
    dense_plan_.clear();
    dense_plan_.shrink_to_fit();
    phases_.clear();
    phases_.shrink_to_fit();
    for (auto* v : {&pair_weights_, &block_norms_, &texton_norms_, &c0_, &patch_norm_, &colsq_,
                    &pixsq_, &opair_, &bnorm_, &best_, &bounds_}) {
      v->clear();
      v->shrink_to_fit();
    }
    for (auto* v : {&block_weights_, &ring_textons_, &ring_, &hsum_, &bsum_}) {
      v->clear();
      v->shrink_to_fit();
    }
    list_.clear();
    list_.shrink_to_fit();
    wide_.release();
  }

  // The dense path (simd/segment_driver.h) applies: the backend has it, every texton value is
  // an integer in 0..255, and every key and dot product stays within kFastLimit.
  bool dense_applies(const TextonDictionary& d) const {
    if (kernels_->dense_label_grid == nullptr) return false;
    for (float v : d.values) {
      if (!(v >= 0.0f && v <= 255.0f) || v != std::nearbyint(v)) return false;
    }
    const int ch = d.channels(), p = d.patch_size;
    const double len = static_cast<double>(d.texton_length());
    return ch <= kMaxChannels && p <= kDenseMaxPatch && p * ((p * ch + 3) / 4) <= kDenseMaxWords &&
           len * (255.0 * 255.0 + 2.0 * 255.0 * 128.0) <= kFastLimit;
  }

  // The dense path's word plan (simd/segment_driver.h): per word, its four bytes as (patch row,
  // byte of the row) or -1 for a pad, and where a kernel reads it.
  struct PlannedWord {
    DenseWord read;
    int row[4];
    int byte[4];
  };
  static std::vector<PlannedWord> dense_plan(int p, int ch) {
    const int row_bytes = p * ch;
    std::vector<PlannedWord> plan;
    // Bytes j .. j + 3 of patch row dy (bytes past the row: pads).
    auto row_word = [&](int dy, int j) {
      PlannedWord w{{static_cast<std::int16_t>(dy), static_cast<std::int16_t>(j % ch), static_cast<std::int16_t>(j / ch)}, {}, {}};
      for (int i = 0; i < 4; ++i) {
        w.row[i] = dy;
        w.byte[i] = j + i < row_bytes ? j + i : -1;
      }
      plan.push_back(w);
    };
    if (p % 2 == 0 && row_bytes % 4 == 2) {
      for (int a = 0; a < p; a += 2) {
        for (int j = 0; j + 4 <= row_bytes - 2; j += 4) row_word(a, j);
        PlannedWord w{{static_cast<std::int16_t>(a), static_cast<std::int16_t>(ch), 0},
                      {a, a, a + 1, a + 1}, {row_bytes - 2, row_bytes - 1, 0, 1}};
        plan.push_back(w);
        for (int j = 2; j + 4 <= row_bytes; j += 4) row_word(a + 1, j);
      }
    } else {
      for (int dy = 0; dy < p; ++dy)
        for (int j = 0; j < row_bytes; j += 4) row_word(dy, j);
    }
    return plan;
  }

  void configure_dense(Shape shape, const TextonDictionary& d) {
    const int k_count = d.textons, p = d.patch_size, ch = d.channels();
    const int padded = static_cast<int>(round_up(static_cast<std::size_t>(k_count), kDenseTextonPad));
    const std::size_t row_values = static_cast<std::size_t>(p) * ch;
    const std::vector<PlannedWord> plan = dense_plan(p, ch);
    const std::size_t words = plan.size();
    dense_plan_.clear();
    for (const PlannedWord& w : plan) dense_plan_.push_back(w.read);
    dense_words_.assign(static_cast<std::size_t>(padded) * words, 0);
    dense_keys_.assign(static_cast<std::size_t>(padded), kPadNorm);
    for (int k = 0; k < k_count; ++k) {
      const float* t = d.values.data() + static_cast<std::size_t>(k) * d.texton_length();
      for (std::size_t j = 0; j < words; ++j) {
        std::uint32_t& out = dense_words_[j * static_cast<std::size_t>(padded) + static_cast<std::size_t>(k)];
        for (int i = 0; i < 4; ++i) {
          if (plan[j].byte[i] < 0) continue;
          const auto v = static_cast<std::uint32_t>(t[plan[j].row[i] * row_values + plan[j].byte[i]]);
          out |= v << (8 * i);
        }
      }
      std::int32_t key = 0;
      for (std::size_t i = 0; i < d.texton_length(); ++i) {
        const auto v = static_cast<std::int32_t>(t[i]);
        key += v * v - 256 * v;
      }
      dense_keys_[static_cast<std::size_t>(k)] = key;
    }
    const bool seam = std::any_of(plan.begin(), plan.end(), [ch](const PlannedWord& w) { return w.read.buffer == ch; });
    const int buffers = ch + (seam ? 1 : 0);
    dense_ = DenseTables{k_count, padded, p, ch, buffers, static_cast<int>(words), dense_plan_.data(),
                         dense_words_.data(), dense_keys_.data()};
    const int cols = shape.width - p + 1;
    const int stride = static_cast<int>(
        round_up(round_up(static_cast<std::size_t>(cols), kDenseBlock) + static_cast<std::size_t>(p) + 1, 16));
    phases_.assign(static_cast<std::size_t>(p) * buffers * stride, 0);
    job_ = GridJob{};
    job_.width = shape.width;
    job_.height = shape.height;
    job_.dense = &dense_;
    job_.phases = phases_.data();
    job_.phase_stride = stride;
    job_.labels = label_grid_.data();
    label_fn_ = kernels_->dense_label_grid;
    kernel_path_ = true;
  }

  // Decides the path (simd/segment_driver.h) and builds its tables and buffers.
  void configure_labeller(Shape shape, const TextonDictionary& d) {
    if (dense_applies(d)) {
      configure_dense(shape, d);
      return;
    }
    const int k_count = d.textons, p = d.patch_size, ch = d.channels();
    const int a = p / 2, n = a * a, nb = 4 * ch;
    const int pairs = 4 * (ch / 2) + 2 * (ch % 2);
    const int values = static_cast<int>(d.texton_length());
    const int padded = static_cast<int>(round_up(static_cast<std::size_t>(values), kValuePad));
    const int lanes = static_cast<int>(round_up(static_cast<std::size_t>(k_count), kLaneGroup));

    // Fast path: integers whose every intermediate fits (see kFastLimit).
    bool integer = true;
    double t_abs = 0.0;
    for (float v : d.values) {
      if (v != std::nearbyint(v)) integer = false;
      t_abs = std::max(t_abs, std::fabs(double(v)));
    }
    const double len = values;
    const double g_max = nb * std::pow(n * t_abs, 2) + nb * (n * 255.0) * (2.0 * n * t_abs);
    const double e_max = len * t_abs * t_abs + len * 255.0 * 2.0 * t_abs;
    const double h_max = n * e_max + n * len * 255.0 * 255.0;
    kernel_path_ = integer && a >= 1 && ch <= kMaxChannels && 2.0 * t_abs <= 32767.0 &&
            n * 255.0 <= 32767.0 && 2.0 * n * t_abs <= 32767.0 && g_max <= kFastLimit &&
            h_max <= kFastLimit && shape.width < (1 << 23) &&
            double(p) * k_count * padded * 2.0 <= kMaxRingTableBytes;
    if (!kernel_path_) {
      wide_.configure(d, kernel_.fraction_bits(), shape);
      return;
    }

    // Texton block sums, block b = quadrant * ch + channel.
    auto t_at = [&](int k, int row, int col, int c) {
      return static_cast<std::int32_t>(
          d.values[static_cast<std::size_t>(k) * values + (static_cast<std::size_t>(row) * p + col) * ch + c]);
    };
    std::vector<std::int32_t> tb(static_cast<std::size_t>(k_count) * nb, 0);
    for (int k = 0; k < k_count; ++k) {
      for (int b = 0; b < nb; ++b) {
        const int q = b / ch, c = b % ch;
        std::int32_t s = 0;
        for (int r = 0; r < a; ++r)
          for (int i = 0; i < a; ++i) s += t_at(k, (q / 2) * a + r, (q % 2) * a + i, c);
        tb[static_cast<std::size_t>(k) * nb + b] = s;
      }
    }
    auto pack = [](std::int32_t lo, std::int32_t hi) {
      return static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::uint16_t>(lo)) |
                                       (static_cast<std::uint32_t>(static_cast<std::uint16_t>(hi)) << 16));
    };
    pair_weights_.assign(static_cast<std::size_t>(pairs) * lanes, 0);
    block_weights_.assign(static_cast<std::size_t>(nb) * lanes, 0);
    block_norms_.assign(static_cast<std::size_t>(lanes), kPadNorm);
    for (int k = 0; k < k_count; ++k) {
      const std::int32_t* t = tb.data() + static_cast<std::size_t>(k) * nb;
      auto at = [&](int q, int c) { return t[q * ch + c]; };
      int i = 0;
      for (int c = 0; c + 1 < ch; c += 2) {
        for (int q = 0; q < 4; ++q, ++i) {
          pair_weights_[static_cast<std::size_t>(i) * lanes + k] = pack(-2 * at(q, c), -2 * at(q, c + 1));
        }
      }
      if (ch % 2 == 1) {
        pair_weights_[static_cast<std::size_t>(i) * lanes + k] = pack(-2 * at(0, ch - 1), -2 * at(1, ch - 1));
        pair_weights_[static_cast<std::size_t>(i + 1) * lanes + k] = pack(-2 * at(2, ch - 1), -2 * at(3, ch - 1));
      }
      std::int32_t norm = 0;
      for (int b = 0; b < nb; ++b) {
        block_weights_[static_cast<std::size_t>(b) * lanes + k] = static_cast<std::int16_t>(-2 * t[b]);
        norm += t[b] * t[b];
      }
      block_norms_[static_cast<std::size_t>(k)] = norm;
    }
    // Ring order: value jj of patch row i sits at jj * p + slot, slot = (y + i) % p for output
    // row y; rotation rho = y % p holds texton row i = (slot - rho) mod p there.
    const int row_values = p * ch;
    ring_textons_.assign(static_cast<std::size_t>(p) * k_count * padded, 0);
    texton_norms_.assign(static_cast<std::size_t>(k_count), 0);
    for (int rho = 0; rho < p; ++rho) {
      for (int k = 0; k < k_count; ++k) {
        std::int16_t* out = ring_textons_.data() + (static_cast<std::size_t>(rho) * k_count + k) * padded;
        for (int slot = 0; slot < p; ++slot) {
          const int row = ((slot - rho) % p + p) % p;
          for (int jj = 0; jj < row_values; ++jj) {
            out[jj * p + slot] = static_cast<std::int16_t>(-2 * n * t_at(k, row, jj / ch, jj % ch));
          }
        }
      }
    }
    for (int k = 0; k < k_count; ++k) {
      std::int32_t s = 0;
      for (int i = 0; i < values; ++i) {
        const std::int32_t v = static_cast<std::int32_t>(d.values[static_cast<std::size_t>(k) * values + i]);
        s += v * v;
      }
      texton_norms_[static_cast<std::size_t>(k)] = n * s;
    }
    tables_.textons = k_count;
    tables_.lanes = lanes;
    tables_.patch = p;
    tables_.channels = ch;
    tables_.block = a;
    tables_.block_area = n;
    tables_.blocks = nb;
    tables_.pairs = pairs;
    tables_.patch_values = values;
    tables_.padded_values = padded;
    tables_.pair_weights = pair_weights_.data();
    tables_.block_weights = block_weights_.data();
    tables_.block_norms = block_norms_.data();
    tables_.ring_textons = ring_textons_.data();
    tables_.texton_norms = texton_norms_.data();

    // Row buffers (simd/segment_rows.h).
    const int w = shape.width, cols = w - p + 1, bw = w - a + 1;
    const int hstride = static_cast<int>(round_up(static_cast<std::size_t>(bw) * ch + kValuePad, 16));
    ring_.assign(static_cast<std::size_t>(w) * ch * p + kValuePad, 0);
    hsum_.assign(static_cast<std::size_t>(p) * hstride, 0);
    bsum_.assign(static_cast<std::size_t>(a + 1) * hstride, 0);
    opair_.assign(static_cast<std::size_t>(a + 1) * cols, 0);
    bnorm_.assign(static_cast<std::size_t>(a + 1) * bw, 0);
    colsq_.assign(static_cast<std::size_t>(w) * ch, 0);
    pixsq_.assign(static_cast<std::size_t>(w), 0);
    c0_.assign(static_cast<std::size_t>(cols), 0);
    patch_norm_.assign(static_cast<std::size_t>(cols), 0);
    best_.assign(static_cast<std::size_t>(cols), 0);
    list_.assign(static_cast<std::size_t>(cols) * lanes + 8, 0);
    bounds_.assign(2 * static_cast<std::size_t>(lanes), 0);

    job_ = GridJob{};
    job_.width = shape.width;
    job_.height = shape.height;
    job_.tables = &tables_;
    job_.prep.ring = ring_.data();
    job_.prep.hsum = hsum_.data();
    job_.prep.bsum = bsum_.data();
    job_.prep.opair = opair_.data();
    job_.prep.bnorm = bnorm_.data();
    job_.prep.colsq = colsq_.data();
    job_.prep.pixsq = pixsq_.data();
    job_.prep.c0 = c0_.data();
    job_.prep.patch_norm = patch_norm_.data();
    job_.prep.hsum_stride = hstride;
    job_.prep.bsum_stride = hstride;
    job_.scratch.best = best_.data();
    job_.scratch.list = list_.data();
    job_.scratch.bounds = bounds_.data();
    job_.labels = label_grid_.data();
    label_fn_ = k_count <= kernels_->max_textons ? kernels_->label_grid : kScalarKernels.label_grid;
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
    if (kernel_path_) {
      GridJob job = job_;
      job.image = image.data;
      job.stride = image.stride;
      label_fn_(job);
    } else {
      wide_.label_grid(image, label_grid_.data());
    }
    if (regression_.features != RegressionFeatures::histogram) {
      counted_.run(label_grid_.data(), map);
      return;
    }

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
        out[j] = static_cast<float>(regression_.response(intercept + static_cast<double>(box) * inv_scale_n_));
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

  const SegmentKernels* kernels_;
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
  WindowCountMap counted_;                   // exact mode, features other than histogram
  double fixed_scale_ = 1.0;
  double inv_scale_n_ = 1.0;  // 1 / (fixed_scale_ * positions per window)

  // exact mode's label grid: the job handed to label_fn_ (kernel_path_), on the fast path
  // (tables, row buffers) or the dense one (tables, phase ring) ...
  bool kernel_path_ = false;
  GridJob job_;
  LabelGridFn label_fn_ = nullptr;
  DenseTables dense_;
  std::vector<DenseWord> dense_plan_;
  std::vector<std::uint32_t> dense_words_, phases_;
  std::vector<std::int32_t> dense_keys_;
  FastTables tables_;
  std::vector<std::int32_t> pair_weights_, block_norms_, texton_norms_, c0_, patch_norm_, colsq_,
      pixsq_, opair_, bnorm_, best_, bounds_;
  std::vector<std::int16_t> block_weights_, ring_textons_, ring_, hsum_, bsum_;
  std::vector<std::uint32_t> list_;
  // ... or the wide path.
  WideLabeller wide_;
};

}  // namespace

const SegmentKernels* scalar_kernels() { return &kScalarKernels; }

std::unique_ptr<SegmentStage> make_cpu_segment_stage(const SegmentKernels* kernels) {
  return std::make_unique<SegmentCpu>(kernels);
}

}  // namespace landsight::segment_driver

namespace landsight::scalar {

std::unique_ptr<SegmentStage> make_segment_stage() {
  return segment_driver::make_cpu_segment_stage(segment_driver::scalar_kernels());
}

}  // namespace landsight::scalar
