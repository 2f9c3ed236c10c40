#include "landsight/image.h"

#include <cstring>
#include <string>

#include "landsight/error.h"

namespace landsight {

// The checks below build their messages only on failure: stages call them in run(), which
// must not allocate.
ImageView ImageView::sub(int x, int y, int w, int h) const {
  if (!(x >= 0 && y >= 0 && w > 0 && h > 0 && x + w <= width && y + h <= height)) {
    throw Error("sub-image " + std::to_string(w) + "x" + std::to_string(h) + " at (" +
                std::to_string(x) + ", " + std::to_string(y) + ") leaves the " +
                std::to_string(width) + "x" + std::to_string(height) + " image");
  }
  return {data + static_cast<std::ptrdiff_t>(y) * stride + x * channels, w, h, channels, stride};
}

void require_grey(const ImageView& view, const char* what) {
  if (view.empty()) throw Error(std::string(what) + ": empty image");
  if (view.channels != 1) {
    throw Error(std::string(what) + ": expected a grey (1-channel) image, got " +
                std::to_string(view.channels) + " channels");
  }
  if (view.stride < view.width) {
    throw Error(std::string(what) + ": stride " + std::to_string(view.stride) +
                " is less than the width " + std::to_string(view.width));
  }
}

Image::Image(int width, int height, int channels, std::uint8_t fill)
    : width_(width), height_(height), channels_(channels) {
  require(width >= 0 && height >= 0 && channels >= 1,
          "image size " + std::to_string(width) + "x" + std::to_string(height) + "x" +
              std::to_string(channels) + " is invalid");
  pixels_.assign(static_cast<std::size_t>(width) * height * channels, fill);
}

Image Image::copy_of(const ImageView& view) {
  Image img(view.width, view.height, view.channels);
  const std::size_t row_bytes = static_cast<std::size_t>(view.width) * view.channels;
  for (int y = 0; y < view.height; ++y) std::memcpy(img.row(y), view.row(y), row_bytes);
  return img;
}

}  // namespace landsight
