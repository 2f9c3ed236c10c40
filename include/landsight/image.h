// Image views and owned images.
//
// A view never owns its pixels: `data` points at pixel (0, 0), rows are `stride` bytes apart
// (stride >= width * channels; any stride, so sub-images of larger buffers are views too), and
// pixels are 8-bit, interleaved when channels > 1. Stages take views; Image owns a buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace landsight {

struct Shape {
  int width = 0;
  int height = 0;
  friend bool operator==(const Shape&, const Shape&) = default;
};

struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 1;
  std::ptrdiff_t stride = 0;  // bytes from one row to the next

  Shape shape() const { return {width, height}; }
  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  const std::uint8_t* row(int y) const { return data + static_cast<std::ptrdiff_t>(y) * stride; }
  std::uint8_t at(int x, int y, int c = 0) const { return row(y)[x * channels + c]; }
  // The w x h region whose top-left pixel is (x, y). Throws Error if it leaves the view.
  ImageView sub(int x, int y, int w, int h) const;
};

// 8-bit grey view: the input of fast and lk. Same layout as ImageView with channels == 1.
using GreyView = ImageView;

// Throws Error naming `what` unless `view` is a non-empty single-channel view with a valid stride.
void require_grey(const ImageView& view, const char* what);

class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels = 1, std::uint8_t fill = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  Shape shape() const { return {width_, height_}; }
  std::ptrdiff_t stride() const { return static_cast<std::ptrdiff_t>(width_) * channels_; }
  std::uint8_t* data() { return pixels_.data(); }
  const std::uint8_t* data() const { return pixels_.data(); }
  std::uint8_t* row(int y) { return pixels_.data() + y * stride(); }
  const std::uint8_t* row(int y) const { return pixels_.data() + y * stride(); }
  std::uint8_t& at(int x, int y, int c = 0) { return row(y)[x * channels_ + c]; }
  std::uint8_t at(int x, int y, int c = 0) const { return row(y)[x * channels_ + c]; }
  ImageView view() const { return {pixels_.data(), width_, height_, channels_, stride()}; }

  // A deep copy of a view (any stride) into a tightly packed Image.
  static Image copy_of(const ImageView& view);

 private:
  int width_ = 0;
  int height_ = 0;
  int channels_ = 1;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace landsight
