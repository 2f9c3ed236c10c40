// texton/scalar — the reference texton matcher: per patch position, the nearest texton by the
// exact integer kernel (scalar/texton_kernel.h: fixed point, ties to the lowest index), then the
// normalised histogram. This file is also the shared CPU driver (simd/texton_driver.h): the
// SIMD backends are this class with their own inner kernel for the narrow case.
//
// Mapping: one patch at a time; the scalar kernel compares the patch with one texton at a time
// (texton-major, a dot-product loop the compiler vectorises). No borders: every position must
// put the whole patch inside the image (checked per run, Error otherwise).
// Allocation: configure() sizes the kernel's buffers, the transposed tables and the counts;
// run() allocates nothing (messages are built only when a check fails).
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/stage_checks.h"
#include "landsight/error.h"
#include "scalar/texton_kernel.h"
#include "simd/texton_driver.h"

namespace landsight::texton_driver {
namespace {

constexpr TextonKernels kScalarKernels = {"scalar", Layout::pairs, nullptr};

class TextonCpu final : public TextonStage {
 public:
  explicit TextonCpu(const TextonKernels* kernels)
      : kernels_(kernels), name_(std::string("texton/") + kernels->name) {}

  std::string name() const override { return name_; }

  void configure(Shape shape, const TextonDictionary& dictionary, int max_patches) override {
    configured_ = false;
    check_texton_configure("texton", shape, dictionary, max_patches);
    kernel_.configure(dictionary);
    build_tables(dictionary);
    shape_ = shape;
    max_patches_ = max_patches;
    counts_.assign(static_cast<std::size_t>(dictionary.textons), 0);
    configured_ = true;
  }

  void run(const ImageView& image, std::span<const PatchPosition> positions,
           std::span<std::uint16_t> labels, std::span<float> histogram) override {
    if (!configured_) throw Error("texton: run() before configure()");
    check_inputs(image, positions, labels, histogram);
    if (vector_kernel_) {
      LabelJob job;
      job.image = image.data;
      job.stride = image.stride;
      job.positions = positions.data();
      job.count = positions.size();
      job.labels = labels.data();
      job.patch = patch_.data();
      job.tables = &tables_;
      kernels_->label_narrow(job);
    } else {
      texton_kernel::label_positions(kernel_, image, positions, labels);
    }
    std::fill(counts_.begin(), counts_.end(), 0);
    for (std::uint16_t label : labels) ++counts_[label];
    // No patches: an all-zero histogram (there is no distribution to estimate).
    const float n = static_cast<float>(positions.size());
    for (std::size_t k = 0; k < counts_.size(); ++k) {
      histogram[k] = positions.empty() ? 0.0f : static_cast<float>(counts_[k]) / n;
    }
  }

 private:
  // The transposed texton tables of texton_driver.h, for a backend kernel in the narrow case.
  void build_tables(const TextonDictionary& d) {
    vector_kernel_ = kernels_->label_narrow != nullptr && kernel_.narrow();
    pair_table_.clear();
    value_table_.clear();
    norms_.clear();
    patch_.clear();
    if (!vector_kernel_) return;
    NarrowTables& t = tables_;
    t.textons = d.textons;
    t.groups = (d.textons + kLaneGroup - 1) / kLaneGroup;
    t.values = static_cast<int>(d.texton_length());
    t.pairs = (t.values + 1) / 2;
    t.patch_size = d.patch_size;
    t.channels = d.channels();
    const auto lanes = static_cast<std::size_t>(t.groups) * kLaneGroup;
    const auto padded = static_cast<std::size_t>(2 * t.pairs);
    if (kernels_->layout == Layout::values) {
      value_table_.reserve(lanes * padded);
    } else {
      pair_table_.reserve(lanes * padded / 2);
    }
    // value(k, i): texton k's i-th value as int16 (exact: the narrow case has |value| <= 32767);
    // spare lanes repeat texton 0 and the pad value is 0.
    const auto value = [&](std::size_t lane, std::size_t i) -> std::int16_t {
      const std::size_t k = lane < static_cast<std::size_t>(d.textons) ? lane : 0;
      return i < static_cast<std::size_t>(t.values)
                 ? static_cast<std::int16_t>(d.values[k * static_cast<std::size_t>(t.values) + i])
                 : std::int16_t{0};
    };
    for (std::size_t g = 0; g < static_cast<std::size_t>(t.groups); ++g) {
      for (std::size_t i = 0; i < padded; ++i) {
        for (std::size_t l = 0; l < static_cast<std::size_t>(kLaneGroup); ++l) {
          const std::size_t lane = g * kLaneGroup + l;
          if (kernels_->layout == Layout::values) {
            value_table_.push_back(value(lane, i));
          } else if (i % 2 == 0) {
            const auto lo = static_cast<std::uint16_t>(value(lane, i));
            const auto hi = static_cast<std::uint16_t>(value(lane, i + 1));
            pair_table_.push_back(static_cast<std::int32_t>(lo | (std::uint32_t{hi} << 16)));
          }
        }
      }
    }
    norms_.assign(lanes, 0);
    for (std::size_t lane = 0; lane < lanes; ++lane) {
      std::int32_t sum = 0;  // <= L * M^2 <= 2^31 - 1 in the narrow case
      for (std::size_t i = 0; i < padded; ++i) sum += std::int32_t{value(lane, i)} * value(lane, i);
      norms_[lane] = sum;
    }
    t.pair_table = pair_table_.data();
    t.value_table = value_table_.data();
    t.norms = norms_.data();
    patch_.assign(padded, 0);
  }

  void check_inputs(const ImageView& image, std::span<const PatchPosition> positions,
                    std::span<std::uint16_t> labels, std::span<float> histogram) const {
    const int p = kernel_.patch_size();
    if (image.empty() || image.shape() != shape_ || image.channels != kernel_.channels() ||
        image.stride < static_cast<std::ptrdiff_t>(image.width) * image.channels) {
      throw Error("texton: image " + std::to_string(image.width) + "x" +
                  std::to_string(image.height) + " with " + std::to_string(image.channels) +
                  " channels (stride " + std::to_string(image.stride) + "), configured for " +
                  std::to_string(shape_.width) + "x" + std::to_string(shape_.height) + " with " +
                  std::to_string(kernel_.channels()) + " channels");
    }
    if (positions.size() > static_cast<std::size_t>(max_patches_)) {
      throw Error("texton: " + std::to_string(positions.size()) +
                  " patch positions, configured for at most " + std::to_string(max_patches_));
    }
    if (labels.size() != positions.size() || histogram.size() != counts_.size()) {
      throw Error("texton: labels.size() = " + std::to_string(labels.size()) + " (expected " +
                  std::to_string(positions.size()) + "), histogram.size() = " +
                  std::to_string(histogram.size()) + " (expected " +
                  std::to_string(counts_.size()) + ")");
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const PatchPosition q = positions[i];
      if (q.x < 0 || q.y < 0 || q.x > shape_.width - p || q.y > shape_.height - p) {
        throw Error("texton: patch position " + std::to_string(i) + " (" + std::to_string(q.x) +
                    ", " + std::to_string(q.y) + ") puts the " + std::to_string(p) + "x" +
                    std::to_string(p) + " patch outside the " + std::to_string(shape_.width) +
                    "x" + std::to_string(shape_.height) + " image");
      }
    }
  }

  const TextonKernels* kernels_;
  std::string name_;
  texton_kernel::NearestTexton kernel_;
  bool vector_kernel_ = false;  // the backend's kernel labels (narrow case), else the scalar one
  NarrowTables tables_;
  std::vector<std::int32_t> pair_table_;
  std::vector<std::int16_t> value_table_;
  std::vector<std::int32_t> norms_;
  std::vector<std::int16_t> patch_;
  Shape shape_;
  int max_patches_ = 0;
  bool configured_ = false;
  std::vector<std::uint32_t> counts_;
};

}  // namespace

const TextonKernels* scalar_kernels() { return &kScalarKernels; }

std::unique_ptr<TextonStage> make_cpu_texton_stage(const TextonKernels* kernels) {
  return std::make_unique<TextonCpu>(kernels);
}

}  // namespace landsight::texton_driver

namespace landsight::scalar {
std::unique_ptr<TextonStage> make_texton_stage() {
  return texton_driver::make_cpu_texton_stage(texton_driver::scalar_kernels());
}
}  // namespace landsight::scalar
