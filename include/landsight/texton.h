// Textons: the dictionary (small patch prototypes) and the stage `texton` (texton matching:
// patch positions -> nearest texton -> normalised histogram).
//
// Pixel formats of the images the textons see (ImageView::channels):
//   grey  1 value per pixel;
//   bgr   3 values (B, G, R) per pixel, as image files decode;
//   yuv   3 values (Y, U, V) per pixel;
//   uyvy  2 values per pixel: the raw bytes of a UYVY (YUV 4:2:2) frame at that pixel, chroma
//         first (U on even columns, V on odd columns), then luma — the on-board format. A raw
//         UYVY frame of width W is exactly a W x H view with channels = 2.
// A texton has patch_size x patch_size x channels values, ordered (row, column, channel).
//
// Contract of the stage (every backend, bit-exact):
//  - Patch positions (top-left corners) are given by the caller, drawn on the host from one
//    seeded RNG (draw_patch_positions) so every backend sees the same patches.
//  - The nearest texton is the one with the smallest squared Euclidean distance, computed
//    exactly in integers: textons are held in fixed point with `fraction_bits` fractional bits
//    (0 when every value is an integer, as for dictionaries landsight learns; 16 otherwise, as
//    for imported floating-point dictionaries), patch values are scaled alike, and the sum is
//    accumulated in 64-bit integers. Ties go to the lowest texton index.
//  - histogram[k] = (number of patches labelled k) / (number of patches); all 0 for no patches.
//  - run() throws Error for an image of another shape or channel count than configured, more
//    than max_patches positions, a patch outside the image, or wrongly sized outputs.
//  - run() allocates nothing after configure().
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/backend.h"
#include "landsight/image.h"

namespace landsight {

enum class PixelFormat { grey, bgr, yuv, uyvy };
std::string_view pixel_format_name(PixelFormat format);
PixelFormat parse_pixel_format(std::string_view name);  // throws Error listing the valid names
int pixel_format_channels(PixelFormat format);          // 1, 3, 3, 2

struct TextonDictionary {
  PixelFormat format = PixelFormat::bgr;
  int textons = 30;
  int patch_size = 6;
  std::vector<float> values;  // textons * patch_size^2 * channels, texton-major

  int channels() const { return pixel_format_channels(format); }
  std::size_t texton_length() const {
    return static_cast<std::size_t>(patch_size) * patch_size * channels();
  }
  // Throws Error unless sizes are consistent and every value is finite.
  void validate() const;
  // The first part of validate(): textons and patch_size in range, `values` not looked at (for
  // parameters that describe a dictionary yet to be learned).
  void validate_shape() const;
};

struct PatchPosition {
  std::int32_t x = 0;  // top-left corner of the patch
  std::int32_t y = 0;
};

// Fills `out` with positions drawn uniformly (landsight's SplitMix64 RNG seeded with `seed`) at
// which a patch_size x patch_size patch fits inside the region (x0, y0, width, height).
// The same seed gives the same positions on every machine. Throws Error if no patch fits.
void draw_patch_positions(int x0, int y0, int width, int height, int patch_size,
                          std::uint64_t seed, std::span<PatchPosition> out);

// Every position at which the patch fits (stride 1), in raster order.
std::vector<PatchPosition> all_patch_positions(Shape shape, int patch_size);

class TextonStage {
 public:
  virtual ~TextonStage() = default;
  virtual std::string name() const = 0;  // e.g. "texton/scalar"
  // Images of `shape` with dictionary.channels() channels; up to max_patches patches per run.
  virtual void configure(Shape shape, const TextonDictionary& dictionary, int max_patches) = 0;
  // labels.size() == positions.size(); histogram.size() == dictionary.textons.
  virtual void run(const ImageView& image, std::span<const PatchPosition> positions,
                   std::span<std::uint16_t> labels, std::span<float> histogram) = 0;
};

std::unique_ptr<TextonStage> make_texton(Backend backend);

}  // namespace landsight
