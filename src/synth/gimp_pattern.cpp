// GIMP pattern files (.pat) and photographs.
//
// .pat layout (GIMP's devel-docs/pat.txt), every integer a 32-bit big-endian unsigned:
//   header_size (>= 24, includes the name), version (1), width, height, bytes per pixel (1 grey,
//   2 grey + alpha, 3 RGB, 4 RGBA), magic "GPAT", then the pattern's UTF-8 name up to
//   header_size, then width * height * bytes pixel bytes, row-major, top row first.
// Everything is checked against the file's real size before a byte is read, so a truncated or
// forged header is an Error, never an out-of-bounds read or a huge allocation.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "landsight/error.h"
#include "synth/texture.h"

namespace landsight::synth {
namespace {

// Larger than any pattern GIMP ships (the largest is a few hundred texels) and than any photo a
// renderer needs; a bigger header is a corrupt file, not a texture.
constexpr std::uint32_t kMaxPatternSide = 16384;

std::uint32_t be32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
}

[[noreturn]] void fail(const std::string& name, const std::string& problem) {
  throw Error("GIMP pattern " + name + ": " + problem);
}

}  // namespace

Image read_gimp_pattern(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(name, "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(name, "cannot open the file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(name, "read error");
  return decode_gimp_pattern(bytes, name);
}

Image decode_gimp_pattern(std::string_view bytes, const std::string& name) {
  const std::size_t size = bytes.size();
  if (size < 24) {
    fail(name, "truncated header (" + std::to_string(size) + " bytes, at least 24 needed)");
  }
  const auto* b = reinterpret_cast<const std::uint8_t*>(bytes.data());
  if (std::string(reinterpret_cast<const char*>(b + 20), 4) != "GPAT") {
    fail(name, "bad magic (bytes 20-23 are not \"GPAT\")");
  }
  const std::uint32_t header_size = be32(b);
  const std::uint32_t version = be32(b + 4);
  const std::uint32_t width = be32(b + 8);
  const std::uint32_t height = be32(b + 12);
  const std::uint32_t depth = be32(b + 16);
  if (header_size < 24) {
    fail(name, "header size " + std::to_string(header_size) + " is below the minimum 24");
  }
  if (header_size > size) {
    fail(name, "header size " + std::to_string(header_size) + " is beyond the end of the file (" +
                   std::to_string(size) + " bytes)");
  }
  if (version != 1) fail(name, "unsupported version " + std::to_string(version) + " (1 expected)");
  if (width == 0 || height == 0) {
    fail(name, "zero size " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (width > kMaxPatternSide || height > kMaxPatternSide) {
    fail(name, "absurd size " + std::to_string(width) + "x" + std::to_string(height) +
                   " (at most " + std::to_string(kMaxPatternSide) + " per side)");
  }
  if (depth < 1 || depth > 4) {
    fail(name, "bytes per pixel " + std::to_string(depth) + " (1 to 4 allowed)");
  }
  const std::uint64_t pixel_bytes = static_cast<std::uint64_t>(width) * height * depth;
  if (size - header_size < pixel_bytes) {
    fail(name, "truncated pixels (" + std::to_string(size - header_size) + " bytes after the " +
                   "header, " + std::to_string(pixel_bytes) + " needed for " +
                   std::to_string(width) + "x" + std::to_string(height) + "x" +
                   std::to_string(depth) + ")");
  }

  Image out(static_cast<int>(width), static_cast<int>(height), 3);
  const std::uint8_t* src = b + header_size;
  for (int y = 0; y < out.height(); ++y) {
    std::uint8_t* dst = out.row(y);
    for (int x = 0; x < out.width(); ++x, src += depth, dst += 3) {
      if (depth <= 2) {  // grey (+ alpha, dropped)
        dst[0] = dst[1] = dst[2] = src[0];
      } else {  // RGB(A) -> BGR
        dst[0] = src[2];
        dst[1] = src[1];
        dst[2] = src[0];
      }
    }
  }
  return out;
}

Image read_photo(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".pat") return read_gimp_pattern(path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error("photo " + path.string() + ": file not found");
  }
  cv::Mat mat;
  try {
    mat = cv::imread(path.string(), cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw Error("photo " + path.string() + ": cannot be decoded (" + e.what() + ")");
  }
  if (mat.empty() || mat.type() != CV_8UC3) {
    throw Error("photo " + path.string() + ": cannot be decoded as an image (PNG or JPEG)");
  }
  Image out(mat.cols, mat.rows, 3);
  for (int y = 0; y < mat.rows; ++y) {
    std::copy_n(mat.ptr<std::uint8_t>(y), static_cast<std::size_t>(mat.cols) * 3, out.row(y));
  }
  return out;
}

}  // namespace landsight::synth
