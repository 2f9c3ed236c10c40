// Pixel formats, texton dictionaries' consistency checks, and patch positions (landsight/texton.h).
#include <cmath>
#include <string>

#include "core/rng.h"
#include "landsight/error.h"
#include "landsight/texton.h"

namespace landsight {

namespace {
// Labels are std::uint16_t, so a dictionary cannot have more textons than that can index.
constexpr int kMaxTextons = 65535;
// Far above any useful patch (the paper uses 6); keeps texton_length() and the integer
// distance bounds of the texton kernel comfortably inside their types.
constexpr int kMaxPatchSize = 64;
}  // namespace

std::string_view pixel_format_name(PixelFormat format) {
  switch (format) {
    case PixelFormat::grey: return "grey";
    case PixelFormat::bgr: return "bgr";
    case PixelFormat::yuv: return "yuv";
    case PixelFormat::uyvy: return "uyvy";
  }
  return "unknown";
}

PixelFormat parse_pixel_format(std::string_view name) {
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::yuv, PixelFormat::uyvy}) {
    if (pixel_format_name(f) == name) return f;
  }
  throw Error("unknown pixel format '" + std::string(name) + "' (valid: grey, bgr, yuv, uyvy)");
}

int pixel_format_channels(PixelFormat format) {
  switch (format) {
    case PixelFormat::grey: return 1;
    case PixelFormat::bgr: return 3;
    case PixelFormat::yuv: return 3;
    case PixelFormat::uyvy: return 2;
  }
  return 1;
}

void TextonDictionary::validate_shape() const {
  require(textons >= 1 && textons <= kMaxTextons,
          "texton dictionary: textons = " + std::to_string(textons) + " (allowed: 1.." +
              std::to_string(kMaxTextons) + ")");
  require(patch_size >= 1 && patch_size <= kMaxPatchSize,
          "texton dictionary: patch_size = " + std::to_string(patch_size) + " (allowed: 1.." +
              std::to_string(kMaxPatchSize) + ")");
}

void TextonDictionary::validate() const {
  validate_shape();
  const std::size_t expected = static_cast<std::size_t>(textons) * texton_length();
  require(values.size() == expected,
          "texton dictionary: " + std::to_string(values.size()) + " values, expected " +
              std::to_string(expected) + " (" + std::to_string(textons) + " textons x " +
              std::to_string(patch_size) + "x" + std::to_string(patch_size) + " x " +
              std::to_string(channels()) + " channels, format " +
              std::string(pixel_format_name(format)) + ")");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw Error("texton dictionary: value " + std::to_string(i) + " (texton " +
                  std::to_string(i / texton_length()) + ") is not finite");
    }
  }
}

void draw_patch_positions(int x0, int y0, int width, int height, int patch_size,
                          std::uint64_t seed, std::span<PatchPosition> out) {
  // Messages are built only on failure: stages call this per frame, where nothing may allocate.
  if (patch_size < 1) {
    throw Error("patch positions: patch_size = " + std::to_string(patch_size) + " (must be >= 1)");
  }
  if (x0 < 0 || y0 < 0) {
    throw Error("patch positions: region origin (" + std::to_string(x0) + ", " +
                std::to_string(y0) + ") must be >= 0");
  }
  if (width < patch_size || height < patch_size) {
    throw Error("patch positions: a " + std::to_string(patch_size) + "x" +
                std::to_string(patch_size) + " patch does not fit in a " + std::to_string(width) +
                "x" + std::to_string(height) + " region");
  }
  Rng rng(seed);
  const auto x_choices = static_cast<std::uint32_t>(width - patch_size + 1);
  const auto y_choices = static_cast<std::uint32_t>(height - patch_size + 1);
  for (PatchPosition& p : out) {
    // x before y: part of the cross-backend contract (same seed -> same positions).
    p.x = x0 + static_cast<std::int32_t>(rng.below(x_choices));
    p.y = y0 + static_cast<std::int32_t>(rng.below(y_choices));
  }
}

std::vector<PatchPosition> all_patch_positions(Shape shape, int patch_size) {
  require(patch_size >= 1, "patch positions: patch_size = " + std::to_string(patch_size) +
                               " (must be >= 1)");
  std::vector<PatchPosition> out;
  if (shape.width < patch_size || shape.height < patch_size) return out;
  out.reserve(static_cast<std::size_t>(shape.width - patch_size + 1) *
              static_cast<std::size_t>(shape.height - patch_size + 1));
  for (int y = 0; y + patch_size <= shape.height; ++y) {
    for (int x = 0; x + patch_size <= shape.width; ++x) out.push_back({x, y});
  }
  return out;
}

}  // namespace landsight
