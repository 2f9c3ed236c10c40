// segment/opencl: the sliding-window roughness map (landsight/segment.h) on the shared OpenCL
// queue (kernels/texton.cl + kernels/segment.cl as one program). The label grid is bit-exact
// with scalar and so is the map: the device computes labels and integer box sums, the host only
// applies the final affine step in double exactly as scalar does (devices need no fp64). A
// regression in sqrt(q) has no per-position weights: the host counts the windows of the label
// grid it reads back, with the CPU driver's code (core/window_count_map.h).
//
// Exact mode, per run(): the image is written into a padded device image (row pitch with zero
// values on the right, so every read is base + constant offset), then
//  - fast path (integer textons whose every intermediate the scalar driver's bounds prove to fit
//    int, and int16 texton values): seg_labels, one work-item per label row in work-groups of
//    one: it copies the row's patch rows into a ring of interleaved rows, forms the block sums,
//    labels every position (bounds of every texton, exact distance of the best bound, exact
//    distances of the few survivors) and then sums the fixed-point weights of the row's
//    labels over each window's columns. The per-position search branches on data, which PoCL
//    cannot vectorise across work-items, so the kernel vectorises inside a work-item instead
//    (over textons, and over patch values with 16-bit multiply-adds), like the scalar driver's
//    rows. One kernel for all of it because under load every extra launch costs a wake-up of
//    PoCL's threads. (A GPU would rather take one position per work-item; this kernel runs
//    there too, with little parallelism.)
//  - wide path (any other dictionary): seg_wide, every texton at every position in long (one
//    work-item per position, row-shaped groups), then seg_window_rows (the same row sums);
//  then seg_boxes (one work-item per window column: each window's sum of its m row sums). The
//  weights are the scalar driver's int64 fixed point (same scale, same rounding), so the window
//  sums are the same integers as scalar's box sums.
//  The label grid (device rows gpitch apart) is read into the host grid with scalar's layout
//  and the window sums into a host array; the second read is the one wait.
// Sampled mode: the positions of every window are drawn once at configure() exactly as scalar
// draws them (window w: draw_patch_positions(window rect, seed + w)) and uploaded once. On the
// fast path, per run() the label grid is computed as in exact mode (a patch's label is the grid
// entry at its corner; the grid costs less than brute force on the drawn positions, which
// outnumber the grid's at the paper's settings) and seg_sampled_counts counts each window's
// labels; on the wide path, one texton_label launch labels every drawn position. The counts
// (or labels) are read back (the wait) and the host normalises and predicts exactly as scalar
// does, so the map is bit-identical.
// Work-groups are rows of kLocal work-items where the kernel vectorises across work-items
// (seg_wide, sampled positions; global sizes are multiples of kLocal), and single work-items
// where it loops serially (seg_labels, seg_window_rows, seg_boxes).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/stage_checks.h"
#include "core/window_count_map.h"
#include "landsight/error.h"
#include "opencl/opencl_runtime.h"
#include "opencl/texton_opencl.h"

namespace landsight::opencl {
namespace {

constexpr int kLocal = 64;
// The scalar driver's limits (backends/scalar/segment_scalar.cpp), so the same weights and the
// same choice of which intermediates fit int.
constexpr double kIntegralLimit = 0x1.0p60;
constexpr double kFastLimit = 0x1.0p30 - 64.0;
// g of a padding lane: above every real bound plus the margin (< 2^30 + 2^12), exact in float and
// below INT_MAX, so a padding lane is never first and never survives.
constexpr cl_float kPadNorm = 0x1.8p30f;
constexpr int kLaneMultiple = 32;  // textons padded to a multiple (the kernels' 32-bit lane masks)
constexpr std::size_t kMaxSampledPositions = std::size_t{1} << 26;

std::string shape_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }
std::size_t round_up(std::size_t v, std::size_t m) { return (v + m - 1) / m * m; }

class SegmentOpenCl final : public SegmentStage {
 public:
  std::string name() const override { return "segment/opencl"; }

  void configure(Shape shape, const TextonDictionary& dictionary,
                 const LinearRegression& regression, const SegmentParams& params) override {
    configured_ = false;
    check_segment_configure("segment/opencl", shape, dictionary, regression, params);
    const int p = dictionary.patch_size;
    const TextonDeviceValues values = texton_device_values(dictionary);

    shape_ = shape;
    params_ = params;
    regression_ = regression;
    channels_ = dictionary.channels();
    patch_ = p;
    textons_ = dictionary.textons;
    grid_.cols = (shape.width - params.window) / params.stride + 1;
    grid_.rows = (shape.height - params.window) / params.stride + 1;
    const std::size_t windows = static_cast<std::size_t>(grid_.rows) * grid_.cols;

    // Drop the other mode's host buffers (device buffers are replaced below).
    positions_ = {};
    window_labels_ = {};
    window_counts_ = {};
    label_grid_ = {};
    boxes_ = {};
    counted_ = {};
    counts_.assign(static_cast<std::size_t>(textons_), 0);
    histogram_.assign(static_cast<std::size_t>(textons_), 0.0f);

    Runtime& rt = Runtime::get();
    queue_ = &rt.queue();
    const cl::Context& ctx = rt.context();
    const int a = p / 2;
    lanes_ = static_cast<int>(round_up(static_cast<std::size_t>(textons_), kLaneMultiple));
    fast_ = fast_path(dictionary);
    std::string options = texton_build_options(dictionary, values) +
                          " -DSEG_BLOCK=" + std::to_string(std::max(a, 1)) +
                          " -DSEG_LANES=" + std::to_string(lanes_) +
                          " -DSEG_MARGIN=" + std::to_string(fast_ ? bound_margin(dictionary) : 0);

    // Device image: rows padded with zero columns far enough for every kernel's reads.
    label_cols_ = shape.width - p + 1;
    label_rows_ = shape.height - p + 1;
    gpitch_ = static_cast<int>(round_up(static_cast<std::size_t>(label_cols_), kLocal));
    // Every kernel reads at most the values of gpitch_ + p columns of a row (the patches of
    // the gpitch_ positions; seg_labels copies exactly that span into its ring).
    pitch_ = static_cast<int>(round_up(std::max(static_cast<std::size_t>(gpitch_ + p),
                                                static_cast<std::size_t>(shape.width)) * channels_,
                                       kLocal));

    checked("segment/opencl configure", [&] {
      program_ = rt.program("kernels/texton.cl+segment.cl", kernel_source({"texton.cl", "segment.cl"}),
                            options);
      const std::size_t image_bytes = static_cast<std::size_t>(pitch_) * shape.height;
      image_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, image_bytes);
      const cl_uchar zero = 0;
      queue_->enqueueFillBuffer(image_, zero, 0, image_bytes);
      if (params.mode == SegmentMode::exact || fast_) configure_exact(ctx, dictionary, values);
      if (params.mode == SegmentMode::sampled) configure_sampled(ctx, values, windows);
      enqueue_work();  // warm-up: PoCL compiles per work-group size at the first launch
      queue_->finish();
    });
    configured_ = true;
  }

  SegmentGrid grid() const override { return grid_; }

  void run(const ImageView& image, std::span<float> map) override {
    if (!configured_) throw Error("segment/opencl: run() before configure()");
    check_inputs(image, map);
    checked("segment/opencl run", [&] {
      const cl::array<cl::size_type, 3> origin{0, 0, 0};
      const cl::array<cl::size_type, 3> region{
          static_cast<cl::size_type>(shape_.width) * channels_, static_cast<cl::size_type>(shape_.height), 1};
      queue_->enqueueWriteBufferRect(image_, CL_FALSE, origin, origin, region, pitch_, 0,
                                     static_cast<cl::size_type>(image.stride), 0, image.data);
      enqueue_work();
      if (params_.mode == SegmentMode::sampled && fast_) {
        queue_->enqueueReadBuffer(counts_buf_, CL_TRUE, 0, window_counts_.size() * sizeof(cl_uint),
                                  window_counts_.data());
      } else if (params_.mode == SegmentMode::sampled) {
        queue_->enqueueReadBuffer(sampled_labels_, CL_TRUE, 0, window_labels_.size() * sizeof(cl_ushort),
                                  window_labels_.data());
      } else {
        const cl::array<cl::size_type, 3> grid_region{
            static_cast<cl::size_type>(label_cols_) * sizeof(cl_ushort),
            static_cast<cl::size_type>(label_rows_), 1};
        queue_->enqueueReadBufferRect(labels_, CL_FALSE, origin, origin, grid_region,
                                      static_cast<cl::size_type>(gpitch_) * sizeof(cl_ushort), 0,
                                      static_cast<cl::size_type>(label_cols_) * sizeof(cl_ushort), 0,
                                      label_grid_.data());
        queue_->enqueueReadBuffer(boxes_buf_, CL_TRUE, 0, boxes_.size() * sizeof(cl_long), boxes_.data());
      }
    });
    if (params_.mode == SegmentMode::sampled) {
      finish_sampled(map);
    } else if (regression_.features != RegressionFeatures::histogram) {
      counted_.run(label_grid_.data(), map);
    } else {
      // scalar: intercept + double(box) * (1 / (scale * m^2)), in the same double operations,
      // then the target's response.
      for (std::size_t w = 0; w < map.size(); ++w) {
        map[w] = static_cast<float>(
            regression_.response(regression_.intercept + static_cast<double>(boxes_[w]) * inv_scale_n_));
      }
    }
  }

  std::span<const std::uint16_t> labels() const override { return label_grid_; }

 private:
  // The scalar driver's fast-path condition (segment_scalar.cpp, configure_labeller), without
  // its CPU-only limits (ring tables, row width): every bound, exact distance and threshold
  // fits int with margin.
  static bool fast_path(const TextonDictionary& d) {
    const int p = d.patch_size, ch = d.channels();
    const int a = p / 2, n = a * a, nb = 4 * ch;
    bool integer = true;
    double t_abs = 0.0;
    for (float v : d.values) {
      if (v != std::nearbyint(v)) integer = false;
      t_abs = std::max(t_abs, std::fabs(double(v)));
    }
    const double len = static_cast<double>(d.texton_length());
    const double g_max = nb * std::pow(n * t_abs, 2) + nb * (n * 255.0) * (2.0 * n * t_abs);
    const double e_max = len * t_abs * t_abs + len * 255.0 * 2.0 * t_abs;
    const double h_max = n * e_max + n * len * 255.0 * 255.0;
    return integer && a >= 1 && 2.0 * t_abs <= 32767.0 && g_max <= kFastLimit && h_max <= kFastLimit &&
           nb * std::pow(n * 255.0, 2) <= kFastLimit;
  }

  // Rounding error bound of a float-computed g_k (see kernels/segment.cl): 2 m u S / (1 - 2 m u)
  // with m = 4 * channels + 1 operations and S <= g_max the sum of the absolute terms, plus 1
  // for the conversion to int and 1 for safety.
  static int bound_margin(const TextonDictionary& d) {
    const int p = d.patch_size, ch = d.channels();
    const int a = p / 2, n = a * a, nb = 4 * ch;
    double t_abs = 0.0;
    for (float v : d.values) t_abs = std::max(t_abs, std::fabs(double(v)));
    const double g_max = nb * std::pow(n * t_abs, 2) + nb * (n * 255.0) * (2.0 * n * t_abs);
    const double gamma = 2.0 * (nb + 1) * 0x1.0p-24;
    return static_cast<int>(std::ceil(gamma * g_max / (1.0 - gamma))) + 2;
  }

  void configure_sampled(const cl::Context& ctx, const TextonDeviceValues& values, std::size_t windows) {
    const auto per_window = static_cast<std::size_t>(params_.patches);
    require(windows <= kMaxSampledPositions / per_window,
            "segment/opencl: sampled mode needs " + std::to_string(windows) + " windows x " +
                std::to_string(per_window) + " patches, more than the " +
                std::to_string(kMaxSampledPositions) +
                " positions allowed (raise segment.stride or lower segment.patches)");
    const std::size_t total = windows * per_window;
    // Room for every work-item of either kernel: one per position (texton_label) or one per
    // window (seg_sampled_counts), each rounded up to kLocal.
    const std::size_t slots = std::max(round_up(total, kLocal), round_up(windows, kLocal) * per_window);
    // Padding entries stay (0, 0): a valid patch for the surplus work-items.
    positions_.assign(slots, PatchPosition{});
    for (std::size_t w = 0; w < windows; ++w) {
      const int x0 = static_cast<int>(w % grid_.cols) * params_.stride;
      const int y0 = static_cast<int>(w / grid_.cols) * params_.stride;
      draw_patch_positions(x0, y0, params_.window, params_.window, patch_, params_.seed + w,
                           std::span(positions_).subspan(w * per_window, per_window));
    }
    positions_buf_ = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                positions_.size() * sizeof(PatchPosition), positions_.data());
    if (fast_) {
      // The label of a patch is the label grid's entry at its top-left corner, and the fast
      // path labels the whole grid for less than brute force costs on the drawn positions
      // (there are more of them than grid positions at the paper's settings: 163,200 against
      // 74,025 at 320x240). seg_sampled_counts then counts each window's labels.
      label_grid_ = {};  // labels() is the exact mode's; sampled mode keeps no grid
      boxes_ = {};
      const std::size_t window_slots = round_up(windows, kLocal);
      window_counts_.assign(windows * static_cast<std::size_t>(textons_), 0);
      counts_buf_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, window_slots * textons_ * sizeof(cl_uint));
      counts_kernel_ = cl::Kernel(program_, "seg_sampled_counts");
      counts_kernel_.setArg(0, labels_);
      counts_kernel_.setArg(1, gpitch_);
      counts_kernel_.setArg(2, positions_buf_);
      counts_kernel_.setArg(3, params_.patches);
      counts_kernel_.setArg(4, counts_buf_);
      sampled_global_ = window_slots;
      return;
    }
    window_labels_.assign(total, 0);
    sampled_global_ = slots;
    sampled_labels_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, slots * sizeof(cl_ushort));
    textons_buf_ = texton_value_buffer(ctx, values);
    label_kernel_ = cl::Kernel(program_, "texton_label");
    label_kernel_.setArg(0, image_);
    label_kernel_.setArg(1, pitch_);
    label_kernel_.setArg(2, positions_buf_);
    label_kernel_.setArg(3, textons_buf_);
    label_kernel_.setArg(4, sampled_labels_);
  }

  void configure_exact(const cl::Context& ctx, const TextonDictionary& d, const TextonDeviceValues& values) {
    const int p = patch_, a = p / 2, n = a * a, ch = channels_, nb = 4 * ch, k_count = textons_;
    const std::size_t grid_slots = static_cast<std::size_t>(gpitch_) * label_rows_;
    label_grid_.assign(static_cast<std::size_t>(label_rows_) * label_cols_, 0);
    boxes_.assign(static_cast<std::size_t>(grid_.rows) * grid_.cols, 0);
    labels_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, grid_slots * sizeof(cl_ushort));

    // The scalar driver's quantisation of the weights (quantise_weights): q_k = round(w_k 2^e)
    // with the largest 2^e that keeps the integral image within kIntegralLimit.
    double max_abs = 0.0;
    for (double w : regression_.weights) max_abs = std::max(max_abs, std::fabs(w));
    double fixed_scale = 1.0;
    if (max_abs > 0.0) {
      const double budget = kIntegralLimit / static_cast<double>(label_grid_.size() + 1);
      int exponent = 0;
      std::frexp(budget / max_abs, &exponent);
      fixed_scale = std::ldexp(1.0, exponent - 1);
    }
    std::vector<cl_long> weights(regression_.weights.size());
    for (std::size_t k = 0; k < weights.size(); ++k)
      weights[k] = static_cast<cl_long>(std::llround(regression_.weights[k] * fixed_scale));
    const int m = params_.window - p + 1;
    inv_scale_n_ = 1.0 / (fixed_scale * static_cast<double>(m) * m);
    // A regression in sqrt(q): the device labels, the host counts the windows of the label grid
    // it reads back anyway, with the CPU driver's code (core/window_count_map.h: the same map).
    if (regression_.features != RegressionFeatures::histogram) {
      counted_.configure(label_cols_, label_rows_, m, params_.stride, grid_.cols, grid_.rows, regression_);
    }
    weights_buf_ = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                              weights.size() * sizeof(cl_long), weights.data());
    // Per label row: its window sums, and cols + 1 longs of prefix-sum scratch.
    window_rows_ = cl::Buffer(ctx, CL_MEM_READ_WRITE,
                              static_cast<std::size_t>(label_rows_) * grid_.cols * sizeof(cl_long));
    long_scratch_ = cl::Buffer(ctx, CL_MEM_READ_WRITE,
                               static_cast<std::size_t>(label_rows_) * (label_cols_ + 1) * sizeof(cl_long));
    boxes_buf_ = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, boxes_.size() * sizeof(cl_long));

    if (fast_) {
      const int values_per_texton = static_cast<int>(d.texton_length());
      auto t_at = [&](int k, int row, int col, int c) {
        return static_cast<cl_int>(d.values[static_cast<std::size_t>(k) * values_per_texton +
                                            (static_cast<std::size_t>(row) * p + col) * ch + c]);
      };
      // Lanes: textons padded to lanes_; padding lanes have weights 0 and norm kPadNorm, so their
      // g is never the smallest and always above the threshold h (< kFastLimit).
      std::vector<cl_float> tb(static_cast<std::size_t>(nb) * lanes_, 0.0f), bnorm(lanes_, kPadNorm);
      std::vector<cl_int> tnorm(k_count);
      // [texton][values rounded up to 16], zero-padded (kernels/segment.cl, SEG_VALUES).
      const std::size_t padded = round_up(static_cast<std::size_t>(values_per_texton), 16);
      std::vector<cl_short> tv(padded * k_count, 0);  // |t| <= 16383 on the fast path
      for (int k = 0; k < k_count; ++k) {
        cl_int norm = 0;
        for (int b = 0; b < nb; ++b) {
          const int q = b / ch, c = b % ch;
          cl_int s = 0;
          for (int r = 0; r < a; ++r)
            for (int i = 0; i < a; ++i) s += t_at(k, (q / 2) * a + r, (q % 2) * a + i, c);
          tb[static_cast<std::size_t>(b) * lanes_ + k] = static_cast<cl_float>(-2 * s);  // |.| < 2^15: exact
          norm += s * s;
        }
        bnorm[k] = static_cast<cl_float>(norm);  // rounding covered by the margin
        cl_int sq = 0;
        // (value, row) order, as seg_labels reads its ring: value j of patch row r at j * p + r.
        const int row_values = p * ch;
        for (int r = 0; r < p; ++r) {
          for (int j = 0; j < row_values; ++j) {
            const cl_short v = static_cast<cl_short>(
                d.values[static_cast<std::size_t>(k) * values_per_texton + static_cast<std::size_t>(r) * row_values + j]);
            tv[static_cast<std::size_t>(k) * padded + static_cast<std::size_t>(j) * p + r] = v;
            sq += cl_int{v} * v;
          }
        }
        tnorm[k] = n * sq;
      }
      auto upload = [&](const std::vector<cl_int>& v) {
        return cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(cl_int),
                          const_cast<cl_int*>(v.data()));
      };
      auto upload_float = [&](const std::vector<cl_float>& v) {
        return cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(cl_float),
                          const_cast<cl_float*>(v.data()));
      };
      tb_ = upload_float(tb);
      bnorm_ = upload_float(bnorm);
      tv_ = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, tv.size() * sizeof(cl_short), tv.data());
      tnorm_ = upload(tnorm);
      // seg_labels' per-row scratch (kernels/segment.cl): the ring of the row's patch rows and
      // six int arrays over the values of gpitch_ + p columns.
      const int span = (gpitch_ + p) * ch;
      const int ring_stride = static_cast<int>(round_up(static_cast<std::size_t>(span) * p + 16, 64));
      const int int_stride = static_cast<int>(round_up(static_cast<std::size_t>(span), 16));
      ring_scratch_ = cl::Buffer(ctx, CL_MEM_READ_WRITE,
                                 static_cast<std::size_t>(label_rows_) * ring_stride * sizeof(cl_short));
      int_scratch_ = cl::Buffer(ctx, CL_MEM_READ_WRITE,
                                static_cast<std::size_t>(label_rows_) * 6 * int_stride * sizeof(cl_int));
      label_kernel_ = cl::Kernel(program_, "seg_labels");
      int arg = 0;
      label_kernel_.setArg(arg++, image_);
      label_kernel_.setArg(arg++, pitch_);
      label_kernel_.setArg(arg++, tb_);
      label_kernel_.setArg(arg++, bnorm_);
      label_kernel_.setArg(arg++, tv_);
      label_kernel_.setArg(arg++, tnorm_);
      label_kernel_.setArg(arg++, gpitch_);
      label_kernel_.setArg(arg++, label_cols_);
      label_kernel_.setArg(arg++, labels_);
      label_kernel_.setArg(arg++, ring_scratch_);
      label_kernel_.setArg(arg++, ring_stride);
      label_kernel_.setArg(arg++, int_scratch_);
      label_kernel_.setArg(arg++, int_stride);
      label_kernel_.setArg(arg++, weights_buf_);
      label_kernel_.setArg(arg++, params_.stride);
      label_kernel_.setArg(arg++, m);
      label_kernel_.setArg(arg++, grid_.cols);
      label_kernel_.setArg(arg++, long_scratch_);
      label_kernel_.setArg(arg++, window_rows_);
    } else {
      textons_buf_ = texton_value_buffer(ctx, values);
      wide_kernel_ = cl::Kernel(program_, "seg_wide");
      wide_kernel_.setArg(0, image_);
      wide_kernel_.setArg(1, pitch_);
      wide_kernel_.setArg(2, textons_buf_);
      wide_kernel_.setArg(3, gpitch_);
      wide_kernel_.setArg(4, labels_);
      rows_kernel_ = cl::Kernel(program_, "seg_window_rows");
      rows_kernel_.setArg(0, labels_);
      rows_kernel_.setArg(1, gpitch_);
      rows_kernel_.setArg(2, label_cols_);
      rows_kernel_.setArg(3, weights_buf_);
      rows_kernel_.setArg(4, params_.stride);
      rows_kernel_.setArg(5, m);
      rows_kernel_.setArg(6, grid_.cols);
      rows_kernel_.setArg(7, long_scratch_);
      rows_kernel_.setArg(8, window_rows_);
    }
    boxes_kernel_ = cl::Kernel(program_, "seg_boxes");
    boxes_kernel_.setArg(0, window_rows_);
    boxes_kernel_.setArg(1, grid_.cols);
    boxes_kernel_.setArg(2, grid_.rows);
    boxes_kernel_.setArg(3, params_.stride);
    boxes_kernel_.setArg(4, m);
    boxes_kernel_.setArg(5, boxes_buf_);
  }

  // The kernels of one run(), on the in-order queue (no wait).
  void enqueue_work() {
    const cl::CommandQueue& q = *queue_;
    const cl::NDRange row_group(kLocal, 1);
    if (params_.mode == SegmentMode::sampled && !fast_) {
      q.enqueueNDRangeKernel(label_kernel_, cl::NullRange, cl::NDRange(sampled_global_), cl::NDRange(kLocal));
      return;
    }
    // Groups of one where a work-item loops serially (a fixed group size, so PoCL compiles
    // each kernel once, not once per image height); see seg_labels in kernels/segment.cl.
    if (fast_) {
      q.enqueueNDRangeKernel(label_kernel_, cl::NullRange, cl::NDRange(label_rows_), cl::NDRange(1));
    } else {
      q.enqueueNDRangeKernel(wide_kernel_, cl::NullRange, cl::NDRange(gpitch_, label_rows_), row_group);
      q.enqueueNDRangeKernel(rows_kernel_, cl::NullRange, cl::NDRange(label_rows_), cl::NDRange(1));
    }
    if (params_.mode == SegmentMode::sampled) {
      q.enqueueNDRangeKernel(counts_kernel_, cl::NullRange, cl::NDRange(sampled_global_), cl::NDRange(kLocal));
    } else {
      q.enqueueNDRangeKernel(boxes_kernel_, cl::NullRange, cl::NDRange(grid_.cols), cl::NDRange(1));
    }
  }

  void finish_sampled(std::span<float> map) {
    const auto per_window = static_cast<std::size_t>(params_.patches);
    const float n = static_cast<float>(per_window);
    for (std::size_t w = 0; w < map.size(); ++w) {
      if (fast_) {
        std::copy_n(window_counts_.begin() + static_cast<std::ptrdiff_t>(w * counts_.size()), counts_.size(),
                    counts_.begin());
      } else {
        std::fill(counts_.begin(), counts_.end(), 0u);
        const std::uint16_t* labels = window_labels_.data() + w * per_window;
        for (std::size_t i = 0; i < per_window; ++i) ++counts_[labels[i]];
      }
      // The same normalisation and prediction as the CPU driver, so the values are identical.
      for (std::size_t k = 0; k < counts_.size(); ++k) {
        histogram_[k] = static_cast<float>(counts_[k]) / n;
      }
      map[w] = static_cast<float>(regression_.predict(histogram_));
    }
  }

  void check_inputs(const ImageView& image, std::span<float> map) const {
    if (image.empty() || image.shape() != shape_ || image.channels != channels_ ||
        image.stride < static_cast<std::ptrdiff_t>(image.width) * image.channels) {
      throw Error("segment/opencl: image " + shape_text(image.width, image.height) + " with " +
                  std::to_string(image.channels) + " channels (stride " +
                  std::to_string(image.stride) + "), configured for " +
                  shape_text(shape_.width, shape_.height) + " with " +
                  std::to_string(channels_) + " channels");
    }
    const std::size_t expected = static_cast<std::size_t>(grid_.rows) * grid_.cols;
    if (map.size() != expected) {
      throw Error("segment/opencl: map.size() = " + std::to_string(map.size()) + ", expected " +
                  std::to_string(expected) + " (" + std::to_string(grid_.rows) + " rows x " +
                  std::to_string(grid_.cols) + " cols)");
    }
  }

  bool configured_ = false;
  Shape shape_{};
  SegmentParams params_{};
  LinearRegression regression_;
  SegmentGrid grid_{};
  int channels_ = 1, patch_ = 0, textons_ = 0;
  bool fast_ = false;
  int lanes_ = 0;  // textons rounded up to kLaneMultiple
  int label_cols_ = 0, label_rows_ = 0;
  int pitch_ = 0;   // bytes per device image row
  int gpitch_ = 0;  // label positions per device grid row (multiple of kLocal)
  double inv_scale_n_ = 1.0;
  WindowCountMap counted_;  // exact mode, features other than histogram
  std::size_t sampled_global_ = 0;
  const cl::CommandQueue* queue_ = nullptr;

  cl::Program program_;
  cl::Kernel label_kernel_, wide_kernel_, rows_kernel_, boxes_kernel_, counts_kernel_;
  cl::Buffer image_, labels_, positions_buf_, textons_buf_, tb_, bnorm_, tv_, tnorm_, ring_scratch_,
      int_scratch_, weights_buf_, long_scratch_, window_rows_, boxes_buf_, sampled_labels_, counts_buf_;

  // Host side.
  std::vector<PatchPosition> positions_;       // sampled: [window][patch], padded
  std::vector<std::uint16_t> window_labels_;   // sampled, wide path: labels of every position
  std::vector<cl_uint> window_counts_;         // sampled, fast path: [window][texton] counts
  std::vector<std::uint16_t> label_grid_;      // exact: (H - p + 1) x (W - p + 1)
  std::vector<cl_long> boxes_;                 // exact: per window
  std::vector<std::uint32_t> counts_;
  std::vector<float> histogram_;
};

}  // namespace

std::unique_ptr<SegmentStage> make_segment_stage() { return std::make_unique<SegmentOpenCl>(); }

}  // namespace landsight::opencl
