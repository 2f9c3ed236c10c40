// fast/opencl: FAST-9 on the shared OpenCL queue (kernels/fast.cl), bit-exact with the scalar
// reference and cv::FAST(TYPE_9_16).
//
// Work-item mapping. The tested pixels are x in [3, W-3), y in [3, H-3): an interior of
// Wi x Hi. Its width is rounded up to Wp (a multiple of the row-shaped work-group, kLocalX x 1,
// and of the chunk size), and every device image (input, score, kept score) has a row pitch of
// at least Wp + 6 bytes, zero-filled once in configure(). So:
//  1. fast_score: one work-item per pixel of the Wp x Hi grid; the circle is read at constant
//     offsets without bounds checks (surplus columns read padding; their score is masked to 0);
//     rows and columns the kernel never writes keep their zeros, which is what NMS needs for
//     neighbours outside the tested area.
//  2. fast_nms_count: one work-item per chunk of kChunk pixels of a row: 3x3 strict-maximum
//     test (or none), kept score written back, corners counted per chunk.
//  3. fast_scan: a single work-item prefix-sums the chunk counts in raster order
//     (deterministic; no atomic counter) and writes the total into the output's header.
//  4. fast_compact: one work-item per non-empty chunk writes its corners at its offset, so the
//     output is sorted by (y, x).
//
// Upload and read-back, one wait per run(). The image is written with clEnqueueWriteBufferRect
// straight from the caller's rows (any stride, no host copy). The output buffer holds a 12-byte
// header (total) and then (x, y, score) triples laid out like landsight::Corner, so one read
// brings back the header and the corners together, straight into the host array the returned
// span points at. The count is unknown until the read completes, so that read covers the first
// `read_cap_` corners; read_cap_ starts at a typical count for the shape and only ever grows to
// 1.5x the largest count seen. If a frame has more corners than read_cap_, a second (blocking)
// read fetches the rest: always correct, one extra wait only on the frame that grew the cap.
// Reading a few kB past the count costs a memcpy on PoCL, far below one extra queue round trip
// (25-50 us); mapping the worst-case buffer instead would be free on a CPU device but transfer
// megabytes on a discrete GPU.
//
// configure() also runs the kernels once on the zeroed image, because PoCL compiles each
// kernel for its work-group size at the first launch; that cost belongs to configure, not to
// the first timed run().
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "opencl/flow_resident.h"
#include "opencl/opencl_runtime.h"

namespace landsight::opencl {
namespace {

static_assert(sizeof(Corner) == 3 * sizeof(cl_int), "the device writes Corner as 3 ints");

constexpr int kLocalX = 64;  // row-shaped work-groups for the per-pixel kernel
constexpr int kChunk = 32;   // pixels per work-item in the chunk kernels; divides kLocalX

int round_up(int value, int multiple) { return (value + multiple - 1) / multiple * multiple; }

class FastOpenCl final : public FastDevice {
 public:
  std::string name() const override { return "fast/opencl"; }

  void configure(Shape shape, const FastParams& params) override {
    params.validate();
    require(shape.width >= 7 && shape.height >= 7,
            "fast/opencl: shape " + std::to_string(shape.width) + "x" +
                std::to_string(shape.height) + " is too small (at least 7x7)");
    configured_ = false;
    Runtime& rt = Runtime::get();
    const cl::Context& ctx = rt.context();
    const cl::CommandQueue& queue = rt.queue();
    queue_ = &queue;

    shape_ = shape;
    params_ = params;
    x_count_ = shape.width - 6;
    rows_ = shape.height - 6;
    padded_width_ = round_up(x_count_, kLocalX);
    pitch_ = round_up(padded_width_ + 6, 64);
    chunks_per_row_ = padded_width_ / kChunk;
    const std::size_t chunk_slots = static_cast<std::size_t>(chunks_per_row_) * rows_;
    max_corners_ = static_cast<std::size_t>(x_count_) * rows_;
    const std::size_t image_bytes = static_cast<std::size_t>(pitch_) * shape.height;

    checked("fast/opencl configure", [&] {
      program_ = rt.program("kernels/fast.cl", kernel_source("fast.cl"),
                            "-cl-std=CL1.2 -DFAST_CHUNK=" + std::to_string(kChunk));
      image_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, image_bytes);
      score_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, image_bytes);
      kept_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, image_bytes);
      counts_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, chunk_slots * sizeof(cl_int));
      offsets_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, chunk_slots * sizeof(cl_int));
      out_ = cl::Buffer(ctx, CL_MEM_READ_WRITE, (1 + max_corners_) * sizeof(Corner));
      host_.assign(1 + max_corners_, Corner{});

      const cl_uchar zero = 0;
      queue.enqueueFillBuffer(image_, zero, 0, image_bytes);
      queue.enqueueFillBuffer(score_, zero, 0, image_bytes);
      queue.enqueueFillBuffer(kept_, zero, 0, image_bytes);

      score_kernel_ = cl::Kernel(program_, "fast_score");
      score_kernel_.setArg(0, image_);
      score_kernel_.setArg(1, score_);
      score_kernel_.setArg(2, pitch_);
      score_kernel_.setArg(3, x_count_);
      score_kernel_.setArg(4, params.threshold);

      nms_kernel_ = cl::Kernel(program_, "fast_nms_count");
      nms_kernel_.setArg(0, score_);
      nms_kernel_.setArg(1, kept_);
      nms_kernel_.setArg(2, counts_);
      nms_kernel_.setArg(3, pitch_);
      nms_kernel_.setArg(4, params.nonmax ? 1 : 0);

      scan_kernel_ = cl::Kernel(program_, "fast_scan");
      scan_kernel_.setArg(0, counts_);
      scan_kernel_.setArg(1, offsets_);
      scan_kernel_.setArg(2, out_);
      scan_kernel_.setArg(3, static_cast<cl_int>(chunk_slots));

      compact_kernel_ = cl::Kernel(program_, "fast_compact");
      compact_kernel_.setArg(0, kept_);
      compact_kernel_.setArg(1, counts_);
      compact_kernel_.setArg(2, offsets_);
      compact_kernel_.setArg(3, out_);
      compact_kernel_.setArg(4, pitch_);

      // A chunk row is one work-group when the device allows it (it is small: Wp / kChunk).
      const std::size_t max_group = rt.device().getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
      chunk_local_ = static_cast<std::size_t>(chunks_per_row_) <= max_group
                         ? cl::NDRange(chunks_per_row_, 1)
                         : cl::NDRange(1, 1);

      enqueue_kernels(queue);
      queue.finish();  // warm-up: PoCL's per-work-group-size compile happens here
    });
    read_cap_ = std::min(max_corners_, std::max<std::size_t>(1024, max_corners_ / 64));
    configured_ = true;
  }

  std::span<const Corner> run(const GreyView& image) override {
    // Checks build their messages only on failure: run() must not allocate.
    if (!configured_) throw Error("fast/opencl: run() called before configure()");
    if (image.empty() || image.channels != 1 || image.stride < image.width)
      require_grey(image, "fast/opencl input");  // throws with the precise reason
    if (!(image.shape() == shape_)) {
      throw Error("fast/opencl: image is " + std::to_string(image.width) + "x" +
                  std::to_string(image.height) + " but the stage was configured for " +
                  std::to_string(shape_.width) + "x" + std::to_string(shape_.height));
    }
    const cl::CommandQueue& queue = *queue_;
    checked("fast/opencl run", [&] {
      const cl::array<cl::size_type, 3> origin{0, 0, 0};
      const cl::array<cl::size_type, 3> region{static_cast<cl::size_type>(shape_.width),
                                               static_cast<cl::size_type>(shape_.height), 1};
      queue.enqueueWriteBufferRect(image_, CL_FALSE, origin, origin, region, pitch_, 0,
                                   static_cast<cl::size_type>(image.stride), 0, image.data);
      enqueue_kernels(queue);
      // The one wait: header and the first read_cap_ corners together.
      enqueue_read(queue, CL_TRUE);
    });
    bool extra_wait = false;
    return finish_detect(extra_wait);
  }

  void enqueue_detect(const cl::Buffer& src, std::size_t x, std::size_t y, std::size_t pitch,
                      bool blocking) override {
    if (!configured_) throw Error("fast/opencl: enqueue_detect() before configure()");
    const cl::CommandQueue& queue = *queue_;
    checked("fast/opencl enqueue_detect", [&] {
      const cl::array<cl::size_type, 3> src_origin{x, y, 0};
      const cl::array<cl::size_type, 3> dst_origin{0, 0, 0};
      const cl::array<cl::size_type, 3> region{static_cast<cl::size_type>(shape_.width),
                                               static_cast<cl::size_type>(shape_.height), 1};
      queue.enqueueCopyBufferRect(src, image_, src_origin, dst_origin, region, pitch, 0,
                                  static_cast<cl::size_type>(pitch_), 0);
      enqueue_kernels(queue);
      enqueue_read(queue, blocking ? CL_TRUE : CL_FALSE);
    });
  }

  std::span<const Corner> finish_detect(bool& extra_wait) override {
    extra_wait = false;
    const auto total = static_cast<std::size_t>(host_[0].x);
    if (total > read_cap_) {
      checked("fast/opencl read", [&] {
        queue_->enqueueReadBuffer(out_, CL_TRUE, (1 + read_cap_) * sizeof(Corner),
                                  (total - read_cap_) * sizeof(Corner),
                                  host_.data() + 1 + read_cap_);
      });
      extra_wait = true;
      read_cap_ = std::min(max_corners_, total + total / 2);
    }
    return {host_.data() + 1, total};
  }

 private:
  // The header and the first read_cap_ corners, straight into host_.
  void enqueue_read(const cl::CommandQueue& queue, cl_bool blocking) {
    queue.enqueueReadBuffer(out_, blocking, 0, (1 + read_cap_) * sizeof(Corner), host_.data());
  }

  void enqueue_kernels(const cl::CommandQueue& queue) {
    const cl::NDRange chunk_global(chunks_per_row_, rows_);
    queue.enqueueNDRangeKernel(score_kernel_, cl::NullRange, cl::NDRange(padded_width_, rows_),
                               cl::NDRange(kLocalX, 1));
    queue.enqueueNDRangeKernel(nms_kernel_, cl::NullRange, chunk_global, chunk_local_);
    queue.enqueueNDRangeKernel(scan_kernel_, cl::NullRange, cl::NDRange(1), cl::NDRange(1));
    queue.enqueueNDRangeKernel(compact_kernel_, cl::NullRange, chunk_global, chunk_local_);
  }

  bool configured_ = false;
  Shape shape_{};
  FastParams params_{};
  int x_count_ = 0;        // tested columns, W - 6
  int rows_ = 0;           // tested rows, H - 6
  int padded_width_ = 0;   // x_count_ rounded up to the work-group width
  int pitch_ = 0;          // row pitch of the device images, bytes
  int chunks_per_row_ = 0;
  std::size_t max_corners_ = 0;
  std::size_t read_cap_ = 0;  // corners fetched by the first read; see the file header
  cl::NDRange chunk_local_;
  const cl::CommandQueue* queue_ = nullptr;  // the runtime's, which lives for the process

  cl::Program program_;
  cl::Kernel score_kernel_, nms_kernel_, scan_kernel_, compact_kernel_;
  cl::Buffer image_, score_, kept_, counts_, offsets_, out_;
  std::vector<Corner> host_;  // [0].x = total, then the corners
};

}  // namespace

std::unique_ptr<FastStage> make_fast_stage() { return std::make_unique<FastOpenCl>(); }
std::unique_ptr<FastDevice> make_fast_device() { return std::make_unique<FastOpenCl>(); }

}  // namespace landsight::opencl
