// Presets (io/preset_file.h): parse_preset on arbitrary TOML text. An accepted preset has been
// validated; validating again and deriving the loop's parameters must not throw.
#include <cstdint>

#include "fuzz_support.h"
#include "io/preset_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  io::Preset preset;
  if (!fuzz::accepts([&] { preset = io::parse_preset(fuzz::text_of(data, size), "fuzz.toml"); })) {
    return 0;
  }
  fuzz::check(fuzz::accepts([&] { preset.validate(); }), "an accepted preset must validate");
  (void)preset.ssl_params();
  return 0;
}
