// GIMP pattern files (.pat, synth/texture.h): decode_gimp_pattern on arbitrary bytes. An
// accepted pattern is a non-empty BGR image.
#include <cstdint>

#include "fuzz_support.h"
#include "synth/texture.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  Image image;
  if (!fuzz::accepts([&] { image = synth::decode_gimp_pattern(fuzz::text_of(data, size), "fuzz.pat"); })) {
    return 0;
  }
  fuzz::check(image.width() > 0 && image.height() > 0 && image.channels() == 3,
              "decoded pattern is not a non-empty BGR image");
  return 0;
}
