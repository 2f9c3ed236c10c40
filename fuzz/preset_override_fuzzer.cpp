// Preset overrides (io/preset_file.h, the CLI's --set "section.key=value"): each line of the
// input applied to the embedded "paper" preset, then the preset validated, as the CLI does.
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "io/preset_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  static const io::Preset paper = io::load_preset("paper");
  io::Preset preset = paper;
  std::string_view text = fuzz::text_of(data, size);
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    const std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    if (!fuzz::accepts([&] { io::apply_override(preset, line); })) return 0;
  }
  (void)fuzz::accepts([&] { preset.validate(); });
  return 0;
}
