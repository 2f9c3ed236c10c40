// texton/opencl: the nearest texton of each given patch position on the shared OpenCL queue
// (kernels/texton.cl), bit-exact with texton/scalar: the same fixed-point conversion and the same
// integer distances (int sums where the scalar kernel proves them safe, long otherwise), ties to
// the lowest index.
//
// Work-item mapping: one work-item per patch position, row-shaped work-groups of kLocal; each
// scans all textons for its patch (textons are uniform across work-items, the patch reads are
// gathers: positions are arbitrary). The position and label buffers hold max_patches rounded up
// to kLocal entries; the padding positions stay (0, 0), a valid patch, so surplus work-items
// need no bounds test.
//
// Per run(): the image rows (any stride) and the positions are written, one kernel, and the
// labels are read back straight into the caller's span: that read is the one wait. The
// histogram is counted on the host from those labels (O(patches), the same pass the copy
// makes) and normalised by a float division like scalar's: OpenCL does not promise a correctly
// rounded float division, and the histogram must be bit-exact.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/stage_checks.h"
#include "landsight/error.h"
#include "opencl/opencl_runtime.h"
#include "opencl/texton_opencl.h"
#include "scalar/texton_kernel.h"

namespace landsight::opencl {

static_assert(sizeof(PatchPosition) == 2 * sizeof(cl_int), "positions are uploaded as int pairs");

std::string texton_build_options(const TextonDictionary& dictionary, const TextonDeviceValues& v) {
  return "-cl-std=CL1.2 -DTEXTON_COUNT=" + std::to_string(dictionary.textons) +
         " -DTEXTON_PATCH=" + std::to_string(dictionary.patch_size) +
         " -DTEXTON_CHANNELS=" + std::to_string(dictionary.channels()) +
         " -DTEXTON_WIDE=" + std::to_string(v.wide ? 1 : 0) +
         " -DTEXTON_FRACTION_BITS=" + std::to_string(v.fraction_bits);
}

TextonDeviceValues texton_device_values(const TextonDictionary& dictionary) {
  // The scalar kernel decides the representation and throws when int64 could overflow; the
  // device follows its decision so that both compute the same integers.
  texton_kernel::NearestTexton reference;
  reference.configure(dictionary);
  TextonDeviceValues v;
  v.fraction_bits = reference.fraction_bits();
  v.wide = !reference.narrow();
  if (v.wide) {
    const double scale = std::ldexp(1.0, v.fraction_bits);
    v.values64.resize(dictionary.values.size());
    for (std::size_t i = 0; i < v.values64.size(); ++i)
      v.values64[i] = static_cast<cl_long>(std::llround(double(dictionary.values[i]) * scale));
  } else {
    v.values32.resize(dictionary.values.size());
    for (std::size_t i = 0; i < v.values32.size(); ++i)
      v.values32[i] = static_cast<cl_int>(dictionary.values[i]);
  }
  return v;
}

cl::Buffer texton_value_buffer(const cl::Context& context, const TextonDeviceValues& v) {
  if (v.wide) {
    return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                      v.values64.size() * sizeof(cl_long), const_cast<cl_long*>(v.values64.data()));
  }
  return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                    v.values32.size() * sizeof(cl_int), const_cast<cl_int*>(v.values32.data()));
}

namespace {

constexpr int kLocal = 64;

std::size_t round_up(std::size_t v, std::size_t m) { return (v + m - 1) / m * m; }

class TextonOpenCl final : public TextonStage {
 public:
  std::string name() const override { return "texton/opencl"; }

  void configure(Shape shape, const TextonDictionary& dictionary, int max_patches) override {
    configured_ = false;
    check_texton_configure("texton/opencl", shape, dictionary, max_patches);
    const TextonDeviceValues values = texton_device_values(dictionary);
    Runtime& rt = Runtime::get();
    queue_ = &rt.queue();
    shape_ = shape;
    channels_ = dictionary.channels();
    patch_ = dictionary.patch_size;
    max_patches_ = max_patches;
    pitch_ = static_cast<std::size_t>(shape.width) * channels_;
    const std::size_t slots = round_up(static_cast<std::size_t>(max_patches), kLocal);
    counts_.assign(static_cast<std::size_t>(dictionary.textons), 0);

    checked("texton/opencl configure", [&] {
      program_ = rt.program("kernels/texton.cl", kernel_source("texton.cl"),
                            texton_build_options(dictionary, values));
      const cl::Context& ctx = rt.context();
      image_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, pitch_ * shape.height);
      positions_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, slots * sizeof(PatchPosition));
      labels_ = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, slots * sizeof(cl_ushort));
      textons_ = texton_value_buffer(ctx, values);
      const cl_uchar zero = 0;
      queue_->enqueueFillBuffer(image_, zero, 0, pitch_ * shape.height);
      queue_->enqueueFillBuffer(positions_, zero, 0, slots * sizeof(PatchPosition));
      kernel_ = cl::Kernel(program_, "texton_label");
      kernel_.setArg(0, image_);
      kernel_.setArg(1, static_cast<cl_int>(pitch_));
      kernel_.setArg(2, positions_);
      kernel_.setArg(3, textons_);
      kernel_.setArg(4, labels_);
      // Warm-up on the zeroed buffers: PoCL compiles the kernel for its work-group size at the
      // first launch, which belongs to configure(), not to the first timed run().
      queue_->enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(kLocal), cl::NDRange(kLocal));
      queue_->finish();
    });
    configured_ = true;
  }

  void run(const ImageView& image, std::span<const PatchPosition> positions,
           std::span<std::uint16_t> labels, std::span<float> histogram) override {
    if (!configured_) throw Error("texton/opencl: run() before configure()");
    check_inputs(image, positions, labels, histogram);
    std::fill(counts_.begin(), counts_.end(), 0u);
    if (!positions.empty()) {
      checked("texton/opencl run", [&] {
        const cl::array<cl::size_type, 3> origin{0, 0, 0};
        const cl::array<cl::size_type, 3> region{pitch_, static_cast<cl::size_type>(shape_.height), 1};
        queue_->enqueueWriteBufferRect(image_, CL_FALSE, origin, origin, region, pitch_, 0,
                                       static_cast<cl::size_type>(image.stride), 0, image.data);
        queue_->enqueueWriteBuffer(positions_, CL_FALSE, 0, positions.size_bytes(), positions.data());
        queue_->enqueueNDRangeKernel(kernel_, cl::NullRange,
                                     cl::NDRange(round_up(positions.size(), kLocal)),
                                     cl::NDRange(kLocal));
        queue_->enqueueReadBuffer(labels_, CL_TRUE, 0, labels.size_bytes(), labels.data());
      });
      for (std::uint16_t label : labels) ++counts_[label];
    }
    // The same normalisation as texton/scalar; no patches: an all-zero histogram.
    const float n = static_cast<float>(positions.size());
    for (std::size_t k = 0; k < counts_.size(); ++k) {
      histogram[k] = positions.empty() ? 0.0f : static_cast<float>(counts_[k]) / n;
    }
  }

 private:
  void check_inputs(const ImageView& image, std::span<const PatchPosition> positions,
                    std::span<std::uint16_t> labels, std::span<float> histogram) const {
    if (image.empty() || image.shape() != shape_ || image.channels != channels_ ||
        image.stride < static_cast<std::ptrdiff_t>(image.width) * image.channels) {
      throw Error("texton/opencl: image " + std::to_string(image.width) + "x" +
                  std::to_string(image.height) + " with " + std::to_string(image.channels) +
                  " channels (stride " + std::to_string(image.stride) + "), configured for " +
                  std::to_string(shape_.width) + "x" + std::to_string(shape_.height) + " with " +
                  std::to_string(channels_) + " channels");
    }
    if (positions.size() > static_cast<std::size_t>(max_patches_)) {
      throw Error("texton/opencl: " + std::to_string(positions.size()) +
                  " patch positions, configured for at most " + std::to_string(max_patches_));
    }
    if (labels.size() != positions.size() || histogram.size() != counts_.size()) {
      throw Error("texton/opencl: labels.size() = " + std::to_string(labels.size()) +
                  " (expected " + std::to_string(positions.size()) + "), histogram.size() = " +
                  std::to_string(histogram.size()) + " (expected " +
                  std::to_string(counts_.size()) + ")");
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const PatchPosition q = positions[i];
      if (q.x < 0 || q.y < 0 || q.x > shape_.width - patch_ || q.y > shape_.height - patch_) {
        throw Error("texton/opencl: patch position " + std::to_string(i) + " (" +
                    std::to_string(q.x) + ", " + std::to_string(q.y) + ") puts the " +
                    std::to_string(patch_) + "x" + std::to_string(patch_) +
                    " patch outside the " + std::to_string(shape_.width) + "x" +
                    std::to_string(shape_.height) + " image");
      }
    }
  }

  bool configured_ = false;
  Shape shape_{};
  int channels_ = 1;
  int patch_ = 0;
  int max_patches_ = 0;
  std::size_t pitch_ = 0;  // bytes per device image row: packed, width * channels
  const cl::CommandQueue* queue_ = nullptr;
  cl::Program program_;
  cl::Kernel kernel_;
  cl::Buffer image_, positions_, labels_, textons_;
  std::vector<std::uint32_t> counts_;
};

}  // namespace

std::unique_ptr<TextonStage> make_texton_stage() { return std::make_unique<TextonOpenCl>(); }

}  // namespace landsight::opencl
