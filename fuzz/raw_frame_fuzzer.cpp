// Raw UYVY frames (io/raw_frame.h): decode_uyvy_frame. Byte 0: the width (low 6 bits; odd and 0
// included); its top bit set: the height is whatever the remaining bytes make (the valid case),
// else byte 1's low 6 bits. An accepted frame converts to grey (the luma bytes) and YUV.
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "io/raw_frame.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  if (size < 2) return 0;
  const int width = data[0] & 0x3f;
  const std::string_view bytes = fuzz::text_of(data + 2, size - 2);
  const int height = (data[0] & 0x80) != 0 && width > 0
                         ? static_cast<int>(bytes.size() / (static_cast<std::size_t>(width) * 2))
                         : data[1] & 0x3f;
  Image frame;
  if (!fuzz::accepts([&] { frame = io::decode_uyvy_frame(bytes, width, height, "fuzz.uyvy"); })) {
    return 0;
  }
  fuzz::check(frame.width() == width && frame.height() == height && frame.channels() == 2,
              "decoded frame has the wrong shape");
  const Image grey = io::uyvy_to_grey(frame.view());
  const Image yuv = io::uyvy_to_yuv(frame.view());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const std::size_t at = (static_cast<std::size_t>(y) * width + x) * 2 + 1;
      const auto luma = static_cast<std::uint8_t>(bytes[at]);
      fuzz::check(grey.at(x, y) == luma && yuv.at(x, y, 0) == luma, "luma differs from the file");
    }
  }
  return 0;
}
