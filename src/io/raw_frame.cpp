// Raw UYVY frames and colour conversions (io/raw_frame.h).
#include "io/raw_frame.h"

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::io {

namespace {

void require_uyvy(const ImageView& v, const char* what) {
  require(!v.empty() && v.channels == 2 && v.stride >= static_cast<std::ptrdiff_t>(v.width) * 2,
          std::string(what) + ": expected a UYVY image (2 channels, non-empty), got " +
              std::to_string(v.width) + "x" + std::to_string(v.height) + " with " +
              std::to_string(v.channels) + " channels");
  require(v.width % 2 == 0, std::string(what) + ": a UYVY image needs an even width, got " +
                                std::to_string(v.width));
}

void require_bgr(const ImageView& v, const char* what) {
  require(!v.empty() && v.channels == 3 && v.stride >= static_cast<std::ptrdiff_t>(v.width) * 3,
          std::string(what) + ": expected a BGR image (3 channels, non-empty), got " +
              std::to_string(v.width) + "x" + std::to_string(v.height) + " with " +
              std::to_string(v.channels) + " channels");
}

struct Yuv {
  int y, u, v;
};

// BT.601 studio range, 8-bit integer form (see the header). >> on negative ints is an
// arithmetic shift in C++20.
Yuv bt601(int b, int g, int r) {
  return {((66 * r + 129 * g + 25 * b + 128) >> 8) + 16,
          ((-38 * r - 74 * g + 112 * b + 128) >> 8) + 128,
          ((112 * r - 94 * g - 18 * b + 128) >> 8) + 128};
}

std::uint8_t byte(int v) { return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v)); }

}  // namespace

namespace {

void require_frame_size(const std::string& name, int width, int height) {
  require(width > 0 && height > 0, "UYVY frame " + name + ": size " + std::to_string(width) + "x" +
                                       std::to_string(height) + " must be positive");
  require(width % 2 == 0, "UYVY frame " + name + ": width " + std::to_string(width) +
                              " must be even (a chroma pair spans two pixels)");
}

void require_byte_count(const std::string& name, std::uintmax_t actual, int width, int height) {
  const auto expected = static_cast<std::uintmax_t>(width) * static_cast<std::uintmax_t>(height) * 2;
  require(actual == expected, "UYVY frame " + name + ": " + std::to_string(actual) +
                                  " bytes, expected " + std::to_string(expected) + " (" +
                                  std::to_string(width) + " x " + std::to_string(height) +
                                  " x 2 bytes)");
}

}  // namespace

Image decode_uyvy_frame(std::string_view bytes, int width, int height, const std::string& name) {
  require_frame_size(name, width, height);
  require_byte_count(name, bytes.size(), width, height);
  Image image(width, height, 2);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * 2;
  for (int y = 0; y < height; ++y) {
    std::memcpy(image.row(y), bytes.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
  }
  return image;
}

Image read_uyvy_frame(const std::filesystem::path& path, int width, int height) {
  const std::string name = path.string();
  require_frame_size(name, width, height);
  std::error_code ec;
  require(std::filesystem::is_regular_file(path, ec),
          "UYVY frame " + name + ": not an existing regular file");
  // The size is checked before reading, so a wrong file (a video, a huge dump) is refused
  // without loading it.
  const auto actual = std::filesystem::file_size(path, ec);
  require(!ec, "UYVY frame " + name + ": cannot read its size: " + ec.message());
  require_byte_count(name, actual, width, height);
  std::string bytes(static_cast<std::size_t>(actual), '\0');
  std::ifstream in(path, std::ios::binary);
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  require(in.good() && in.gcount() == static_cast<std::streamsize>(bytes.size()),
          "UYVY frame " + name + ": read failed");
  return decode_uyvy_frame(bytes, width, height, name);
}

void write_uyvy_frame(const std::filesystem::path& path, const ImageView& uyvy) {
  require_uyvy(uyvy, "write UYVY frame");
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(uyvy.width) * uyvy.height * 2);
  for (int y = 0; y < uyvy.height; ++y) {
    const auto* row = reinterpret_cast<const char*>(uyvy.row(y));
    bytes.append(row, static_cast<std::size_t>(uyvy.width) * 2);
  }
  write_file_atomic(path, bytes);
}

Image uyvy_to_grey(const ImageView& uyvy) {
  require_uyvy(uyvy, "UYVY to grey");
  Image out(uyvy.width, uyvy.height, 1);
  for (int y = 0; y < uyvy.height; ++y) {
    const std::uint8_t* s = uyvy.row(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < uyvy.width; ++x) d[x] = s[2 * x + 1];
  }
  return out;
}

Image uyvy_to_yuv(const ImageView& uyvy) {
  require_uyvy(uyvy, "UYVY to YUV");
  Image out(uyvy.width, uyvy.height, 3);
  for (int y = 0; y < uyvy.height; ++y) {
    const std::uint8_t* s = uyvy.row(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < uyvy.width; x += 2) {
      const std::uint8_t u = s[2 * x], y0 = s[2 * x + 1], v = s[2 * x + 2], y1 = s[2 * x + 3];
      d[3 * x + 0] = y0;
      d[3 * x + 1] = u;
      d[3 * x + 2] = v;
      d[3 * x + 3] = y1;
      d[3 * x + 4] = u;
      d[3 * x + 5] = v;
    }
  }
  return out;
}

Image bgr_to_uyvy(const ImageView& bgr) {
  require_bgr(bgr, "BGR to UYVY");
  require(bgr.width % 2 == 0,
          "BGR to UYVY: a UYVY image needs an even width, got " + std::to_string(bgr.width));
  Image out(bgr.width, bgr.height, 2);
  for (int y = 0; y < bgr.height; ++y) {
    const std::uint8_t* s = bgr.row(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < bgr.width; x += 2) {
      const Yuv a = bt601(s[3 * x], s[3 * x + 1], s[3 * x + 2]);
      const Yuv b = bt601(s[3 * x + 3], s[3 * x + 4], s[3 * x + 5]);
      d[2 * x + 0] = byte((a.u + b.u + 1) / 2);
      d[2 * x + 1] = byte(a.y);
      d[2 * x + 2] = byte((a.v + b.v + 1) / 2);
      d[2 * x + 3] = byte(b.y);
    }
  }
  return out;
}

Image bgr_to_yuv(const ImageView& bgr) {
  require_bgr(bgr, "BGR to YUV");
  Image out(bgr.width, bgr.height, 3);
  for (int y = 0; y < bgr.height; ++y) {
    const std::uint8_t* s = bgr.row(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < bgr.width; ++x) {
      const Yuv p = bt601(s[3 * x], s[3 * x + 1], s[3 * x + 2]);
      d[3 * x + 0] = byte(p.y);
      d[3 * x + 1] = byte(p.u);
      d[3 * x + 2] = byte(p.v);
    }
  }
  return out;
}

}  // namespace landsight::io
