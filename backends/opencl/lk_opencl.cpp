// lk/opencl: pyramidal Lucas-Kanade on the shared OpenCL queue (kernels/lk.cl), pyramids built
// on the device. Same contract as lk/scalar (landsight/lk.h); the kernels repeat the scalar
// arithmetic operation for operation (integer pyramid, 14-bit bilinear weights, int16 template,
// float sums in the scalar order, the same float solve and stopping tests, no fused
// multiply-adds), so positions agree with lk/scalar bit for bit except where the scalar
// stopping test, evaluated in double, and the kernel's float test disagree (a squared update
// within a few ulps of epsilon^2; see lk.cl). The tests measure the agreement.
//
// Work-item mapping:
//  - Every level, the base included, is stored with a reflect-101 margin of window + 1 px. The
//    base image is uploaded straight into the interior of level 0.
//  - lk_pyr_down: one work-item per interior pixel of a level 1.. (rows of kLocalX
//    work-items), read from the padded level below; bit-exact cv::pyrDown.
//  - lk_margin: one work-item per margin pixel of a level, in two launches (the rows above and
//    below, rows of kLocalX work-items; the columns beside the interior, one row per group), a
//    copy of the interior pixel it mirrors. PoCL spends a few ns per work-item on these small
//    kernels, so no kernel visits pixels it does not compute (measured: a padding pass over
//    the whole padded base level cost ~0.3 ms per image at 320x240, the margins alone ~0.14).
//  - lk_track: one work-item per point (groups of kTrackLocal), all levels coarse to fine; the
//    Scharr block and the template of the current level live in a global scratch buffer,
//    contiguous per work-item on CPU devices and interleaved across work-items on GPUs (see
//    lk.cl; both layouts are tested).
// Borders need no code in the tracker: every level has a margin as wide as any read reaches.
//
// One run(): write prev and next (clEnqueueWriteBufferRect straight from the caller's rows, any
// stride, into level 0's interior), per image 2 + 3 x levels pyramid kernels, write the points
// (straight from the caller's span), lk_track, read the positions (non-blocking) and the status
// (blocking) straight into the caller's spans: one wait. The in-order queue orders everything.
//
// Speed on PoCL (CPU): slower than lk/scalar. PoCL vectorises across work-items only for
// straight-line kernels; lk_track's work-items each run their own loops (levels, iterations of
// different lengths), so each point is tracked by plain scalar code, and the per-pixel pyramid
// kernels cost a few ns per work-item. The mapping is meant for GPUs, where one point per
// work-item with coalesced scratch is the usual LK layout; it was not measured on one here.
//
// Pyramids live in two slots. run() builds prev into one and next into the other and tracks
// between them; enqueue_pyramid() and enqueue_track() take slots, so a frame pipeline that keeps
// the device copy of `next` for the following frame only has to build the new image into the
// other slot and track with the slots swapped (both track kernels are prepared at configure()).
//
// configure() sizes every buffer, builds the program for the window (cached by the runtime per
// window, as the window is a compile-time constant of the kernel) and runs every kernel once,
// because PoCL compiles a kernel for its work-group size at its first launch.
#include <algorithm>
#include <cfloat>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/pyramid.h"
#include "landsight/error.h"
#include "opencl/flow_resident.h"
#include "opencl/opencl_runtime.h"

namespace landsight::opencl {
namespace {

static_assert(sizeof(Point2f) == 2 * sizeof(cl_float), "the device writes Point2f as 2 floats");

constexpr int kLocalX = 64;     // row-shaped work-groups for the per-pixel kernels
constexpr int kTrackLocal = 8;  // points per work-group

int round_up(int value, int multiple) { return (value + multiple - 1) / multiple * multiple; }

std::string shape_text(Shape s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

struct Level {
  int offset = 0;  // bytes from the start of a pyramid buffer to the padded level
  int pitch = 0;   // bytes per padded row
  int width = 0;   // the level itself
  int height = 0;
  int padded_height = 0;
};

class LkOpenCl final : public LkDevice {
 public:
  std::string name() const override { return "lk/opencl"; }

  void configure(Shape shape, const LkParams& params) override {
    configured_ = false;
    params.validate();
    require(shape.width >= 1 && shape.height >= 1,
            "lk/opencl: image shape " + shape_text(shape) + " is empty");
    shape_ = shape;
    params_ = params;
    win_ = params.window;
    border_ = win_ + 1;
    levels_ = Pyramid::usable_levels(shape, params.levels, win_);
    levels_info_.assign(static_cast<std::size_t>(levels_) + 1, Level{});
    std::size_t total = 0;
    Shape s = shape;
    for (int i = 0; i <= levels_; ++i) {
      if (i > 0) s = pyr_down_shape(s);
      Level& l = levels_info_[static_cast<std::size_t>(i)];
      l.width = s.width;
      l.height = s.height;
      l.pitch = s.width + 2 * border_;
      l.padded_height = s.height + 2 * border_;
      l.offset = static_cast<int>(total);
      total += static_cast<std::size_t>(l.pitch) * l.padded_height;
      require(total < (std::size_t{1} << 31), "lk/opencl: image " + shape_text(shape) +
                                                  " is too large for 32-bit level offsets");
    }
    std::vector<cl_int> info;
    for (const Level& l : levels_info_) {
      info.push_back(l.offset);
      info.push_back(l.pitch);
      info.push_back(l.width);
      info.push_back(l.height);
    }
    track_global_ = static_cast<std::size_t>(round_up(params.max_points, kTrackLocal));

    Runtime& rt = Runtime::get();
    queue_ = &rt.queue();
    checked("lk/opencl configure", [&] {
      const cl::Context& ctx = rt.context();
      // Scratch values interleaved across work-items on GPUs (coalesced), contiguous per
      // work-item on CPUs (see lk_track).
      const bool cpu = (rt.device().getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
      std::string options = "-cl-std=CL1.2 -DLK_WIN=" + std::to_string(win_) +
                            " -DLK_INTERLEAVE=" + (cpu ? "0" : "1");
      // The scalar reference divides and takes square roots correctly rounded; OpenCL allows a
      // few ulps unless asked (and the device supports it; PoCL on CPUs is exact either way).
      const cl_device_fp_config fp = rt.device().getInfo<CL_DEVICE_SINGLE_FP_CONFIG>();
      if ((fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0)
        options += " -cl-fp32-correctly-rounded-divide-sqrt";
      program_ = rt.program("kernels/lk.cl", kernel_source("lk.cl"), options);
      const std::size_t points = static_cast<std::size_t>(params.max_points);
      const std::size_t area = static_cast<std::size_t>(win_) * win_;
      info_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, info.size() * sizeof(cl_int));
      points_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, points * sizeof(Point2f));
      tracked_ = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, points * sizeof(Point2f));
      status_ = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, points);
      const std::size_t n1 = static_cast<std::size_t>(win_) + 1;
      scratch_ = cl::Buffer(ctx, CL_MEM_READ_WRITE,
                            (3 * area + 2 * n1 * n1) * track_global_ * sizeof(cl_short));
      const cl_uchar zero = 0;
      for (int slot = 0; slot < 2; ++slot) {
        pyramid_[slot] = cl::Buffer(ctx, CL_MEM_READ_WRITE, total);
        queue_->enqueueFillBuffer(pyramid_[slot], zero, 0, total);
      }
      const std::vector<Point2f> origin(points, Point2f{});
      queue_->enqueueWriteBuffer(points_, CL_TRUE, 0, points * sizeof(Point2f), origin.data());
      queue_->enqueueWriteBuffer(info_, CL_TRUE, 0, info.size() * sizeof(cl_int), info.data());

      for (int slot = 0; slot < 2; ++slot) {
        margin_[slot].clear();
        down_[slot].clear();
        for (int i = 0; i <= levels_; ++i) {
          const Level& l = levels_info_[static_cast<std::size_t>(i)];
          // [0]: the rows above and below, full padded width; [1]: left and right of the
          // interior rows.
          for (int part = 0; part < 2; ++part) {
            cl::Kernel m(program_, "lk_margin");
            m.setArg(0, pyramid_[slot]);
            m.setArg(1, l.offset);
            m.setArg(2, l.pitch);
            m.setArg(3, l.width);
            m.setArg(4, l.height);
            m.setArg(5, border_);
            m.setArg(6, single_mirror(l));
            m.setArg(7, part == 0 ? l.pitch : 2 * border_);
            m.setArg(8, part == 0 ? 2 * border_ : l.height);
            m.setArg(9, part == 0 ? 0 : 1);
            m.setArg(10, part == 0 ? 1 : 0);
            margin_[slot].push_back(m);
          }
          if (i == 0) continue;
          const Level& src = levels_info_[static_cast<std::size_t>(i) - 1];
          cl::Kernel k(program_, "lk_pyr_down");
          k.setArg(0, pyramid_[slot]);
          k.setArg(1, src.offset);
          k.setArg(2, src.pitch);
          k.setArg(3, pyramid_[slot]);
          k.setArg(4, l.offset);
          k.setArg(5, l.pitch);
          k.setArg(6, l.width);
          k.setArg(7, l.height);
          k.setArg(8, border_);
          down_[slot].push_back(k);
        }
        // track_[p]: prev in slot p, next in the other.
        cl::Kernel& t = track_[slot];
        t = cl::Kernel(program_, "lk_track");
        t.setArg(0, pyramid_[slot]);
        t.setArg(1, pyramid_[1 - slot]);
        t.setArg(2, info_);
        t.setArg(3, levels_);
        t.setArg(4, border_);
        t.setArg(5, points_);
        t.setArg(6, tracked_);
        t.setArg(7, status_);
        t.setArg(8, scratch_);
        t.setArg(9, static_cast<cl_int>(1));
        t.setArg(10, static_cast<cl_float>(params.min_eigenvalue));
        t.setArg(11, static_cast<cl_float>(params.epsilon * params.epsilon));
        t.setArg(12, params.max_iterations);
      }
      // Warm-up (see the file header): both pyramids of the zeroed images, one point.
      for (int slot = 0; slot < 2; ++slot) enqueue_build(slot);
      enqueue_track_kernel(0, 1);
      queue_->finish();
    });
    configured_ = true;
  }

  void run(const GreyView& prev, const GreyView& next, std::span<const Point2f> points,
           std::span<Point2f> tracked, std::span<std::uint8_t> status) override {
    // Checks throw, but build their messages only on failure: run() allocates nothing.
    if (!configured_) throw Error("lk/opencl: run() before configure()");
    check_image(prev, "prev");
    check_image(next, "next");
    if (points.size() > static_cast<std::size_t>(params_.max_points))
      throw Error("lk/opencl: " + std::to_string(points.size()) + " points exceed max_points = " +
                  std::to_string(params_.max_points));
    if (tracked.size() != points.size())
      throw Error("lk/opencl: tracked has " + std::to_string(tracked.size()) +
                  " elements, expected " + std::to_string(points.size()));
    if (status.size() != points.size())
      throw Error("lk/opencl: status has " + std::to_string(status.size()) +
                  " elements, expected " + std::to_string(points.size()));
    if (points.empty()) return;
    checked("lk/opencl run", [&] {
      enqueue_pyramid_unchecked(0, prev);
      enqueue_pyramid_unchecked(1, next);
      const std::size_t n = points.size();
      queue_->enqueueWriteBuffer(points_, CL_FALSE, 0, n * sizeof(Point2f), points.data());
      enqueue_track_kernel(0, n);
      queue_->enqueueReadBuffer(tracked_, CL_FALSE, 0, n * sizeof(Point2f), tracked.data());
      // The one wait: the in-order queue has finished everything before it.
      queue_->enqueueReadBuffer(status_, CL_TRUE, 0, n, status.data());
    });
  }

  void enqueue_pyramid(int slot, const GreyView& image) override {
    if (!configured_) throw Error("lk/opencl: enqueue_pyramid() before configure()");
    check_image(image, "image");
    checked("lk/opencl enqueue_pyramid", [&] { enqueue_pyramid_unchecked(slot, image); });
  }

  void enqueue_points(std::span<const Point2f> points, cl::Event* done) override {
    if (points.size() > static_cast<std::size_t>(params_.max_points))
      throw Error("lk/opencl: " + std::to_string(points.size()) + " points exceed max_points = " +
                  std::to_string(params_.max_points));
    if (points.empty()) return;
    checked("lk/opencl enqueue_points", [&] {
      queue_->enqueueWriteBuffer(points_, CL_FALSE, 0, points.size() * sizeof(Point2f),
                                 points.data(), nullptr, done);
    });
  }

  void enqueue_track(int prev_slot, std::span<Point2f> tracked,
                     std::span<std::uint8_t> status) override {
    const std::size_t n = tracked.size();
    if (status.size() != n || n > static_cast<std::size_t>(params_.max_points))
      throw Error("lk/opencl: enqueue_track with " + std::to_string(n) + " positions and " +
                  std::to_string(status.size()) + " status entries (max_points " +
                  std::to_string(params_.max_points) + ")");
    if (n == 0) return;
    checked("lk/opencl enqueue_track", [&] {
      enqueue_track_kernel(prev_slot, n);
      queue_->enqueueReadBuffer(tracked_, CL_FALSE, 0, n * sizeof(Point2f), tracked.data());
      queue_->enqueueReadBuffer(status_, CL_FALSE, 0, n, status.data());
    });
  }

  const cl::Buffer& pyramid(int slot) const override { return pyramid_[slot]; }
  std::size_t base_origin() const override { return static_cast<std::size_t>(border_); }
  std::size_t base_pitch() const override {
    return static_cast<std::size_t>(levels_info_[0].pitch);
  }

 private:
  void check_image(const GreyView& img, const char* which) const {
    if (img.empty() || img.channels != 1 || img.stride < img.width)
      require_grey(img, (std::string("lk/opencl: ") + which).c_str());  // throws the reason
    if (!(img.shape() == shape_))
      throw Error(std::string("lk/opencl: ") + which + " image " + shape_text(img.shape()) +
                  " differs from the configured " + shape_text(shape_));
  }

  // Whether one reflect-101 mirror reaches every margin pixel of level l (lk_reflect101).
  cl_int single_mirror(const Level& l) const {
    return border_ <= l.width - 1 && border_ <= l.height - 1 ? 1 : 0;
  }

  // Uploads `image` into the interior of level 0 of pyramid slot `slot` and builds the rest of
  // the pyramid (no wait).
  void enqueue_pyramid_unchecked(int slot, const GreyView& image) {
    const auto b = static_cast<cl::size_type>(border_);
    const cl::array<cl::size_type, 3> buffer_origin{b, b, 0};
    const cl::array<cl::size_type, 3> host_origin{0, 0, 0};
    const cl::array<cl::size_type, 3> region{static_cast<cl::size_type>(shape_.width),
                                             static_cast<cl::size_type>(shape_.height), 1};
    queue_->enqueueWriteBufferRect(pyramid_[slot], CL_FALSE, buffer_origin, host_origin, region,
                                   static_cast<cl::size_type>(levels_info_[0].pitch), 0,
                                   static_cast<cl::size_type>(image.stride), 0, image.data);
    enqueue_build(slot);
  }

  // The margin of level 0 of slot `slot` (its interior uploaded), then level by level the
  // interior and the margin of levels 1...
  void enqueue_build(int slot) {
    for (int i = 0; i <= levels_; ++i) {
      const Level& l = levels_info_[static_cast<std::size_t>(i)];
      if (i > 0)
        queue_->enqueueNDRangeKernel(down_[slot][static_cast<std::size_t>(i) - 1], cl::NullRange,
                                     cl::NDRange(static_cast<std::size_t>(round_up(l.width, kLocalX)),
                                                 static_cast<std::size_t>(l.height)),
                                     cl::NDRange(kLocalX, 1));
      const std::size_t top = static_cast<std::size_t>(round_up(l.pitch, kLocalX));
      const std::size_t side = static_cast<std::size_t>(round_up(2 * border_, 8));
      queue_->enqueueNDRangeKernel(margin_[slot][2 * static_cast<std::size_t>(i)], cl::NullRange,
                                   cl::NDRange(top, 2 * static_cast<std::size_t>(border_)),
                                   cl::NDRange(kLocalX, 1));
      queue_->enqueueNDRangeKernel(margin_[slot][2 * static_cast<std::size_t>(i) + 1], cl::NullRange,
                                   cl::NDRange(side, static_cast<std::size_t>(l.height)),
                                   cl::NDRange(side, 1));
    }
  }

  // Tracks the n points already in points_ from the pyramid in `prev_slot` to the other one.
  void enqueue_track_kernel(int prev_slot, std::size_t n) {
    cl::Kernel& t = track_[prev_slot];
    t.setArg(9, static_cast<cl_int>(n));
    queue_->enqueueNDRangeKernel(
        t, cl::NullRange,
        cl::NDRange(static_cast<std::size_t>(round_up(static_cast<int>(n), kTrackLocal))),
        cl::NDRange(kTrackLocal));
  }

  bool configured_ = false;
  Shape shape_{};
  LkParams params_{};
  int win_ = 0;
  int border_ = 0;
  int levels_ = 0;  // levels above the base actually used (Pyramid::usable_levels)
  std::vector<Level> levels_info_;
  std::size_t track_global_ = 0;
  const cl::CommandQueue* queue_ = nullptr;  // the runtime's, which lives for the process
  cl::Program program_;
  cl::Buffer pyramid_[2];
  cl::Buffer info_, points_, tracked_, status_, scratch_;
  cl::Kernel track_[2];
  std::vector<cl::Kernel> margin_[2];  // per level 0..levels_: rows, then columns
  std::vector<cl::Kernel> down_[2];    // per level 1..levels_
};

}  // namespace

std::unique_ptr<LkStage> make_lk_stage() { return std::make_unique<LkOpenCl>(); }
std::unique_ptr<LkDevice> make_lk_device() { return std::make_unique<LkOpenCl>(); }

}  // namespace landsight::opencl
