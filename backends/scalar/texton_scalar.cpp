// texton/scalar — the reference texton matcher: per patch position, the nearest texton by the
// exact integer kernel (scalar/texton_kernel.h: fixed point, ties to the lowest index), then the
// normalised histogram.
//
// Mapping: one patch at a time; inside the narrow kernel the textons of a block are the lanes
// (a transposed texton matrix), so the compiler vectorises the distance loop. No borders: every
// position must put the whole patch inside the image (checked per run, Error otherwise).
// Allocation: configure() sizes the kernel's buffers and the counts; run() allocates nothing
// (messages are built only when a check fails).
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "scalar/texton_kernel.h"

namespace landsight::scalar {
namespace {

class TextonScalar final : public TextonStage {
 public:
  std::string name() const override { return "texton/scalar"; }

  void configure(Shape shape, const TextonDictionary& dictionary, int max_patches) override {
    configured_ = false;
    dictionary.validate();
    require(shape.width >= 1 && shape.height >= 1,
            "texton: image shape " + std::to_string(shape.width) + "x" +
                std::to_string(shape.height) + " is empty");
    require(shape.width >= dictionary.patch_size && shape.height >= dictionary.patch_size,
            "texton: a " + std::to_string(dictionary.patch_size) + "x" +
                std::to_string(dictionary.patch_size) + " patch is larger than the " +
                std::to_string(shape.width) + "x" + std::to_string(shape.height) + " image");
    require(max_patches >= 1,
            "texton: max_patches = " + std::to_string(max_patches) + " (must be >= 1)");
    kernel_.configure(dictionary);
    shape_ = shape;
    max_patches_ = max_patches;
    counts_.assign(static_cast<std::size_t>(dictionary.textons), 0);
    configured_ = true;
  }

  void run(const ImageView& image, std::span<const PatchPosition> positions,
           std::span<std::uint16_t> labels, std::span<float> histogram) override {
    if (!configured_) throw Error("texton: run() before configure()");
    check_inputs(image, positions, labels, histogram);
    texton_kernel::label_positions(kernel_, image, positions, labels);
    std::fill(counts_.begin(), counts_.end(), 0);
    for (std::uint16_t label : labels) ++counts_[label];
    // No patches: an all-zero histogram (there is no distribution to estimate).
    const float n = static_cast<float>(positions.size());
    for (std::size_t k = 0; k < counts_.size(); ++k) {
      histogram[k] = positions.empty() ? 0.0f : static_cast<float>(counts_[k]) / n;
    }
  }

 private:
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

  texton_kernel::NearestTexton kernel_;
  Shape shape_;
  int max_patches_ = 0;
  bool configured_ = false;
  std::vector<std::uint32_t> counts_;
};

}  // namespace

std::unique_ptr<TextonStage> make_texton_stage() { return std::make_unique<TextonScalar>(); }

}  // namespace landsight::scalar
