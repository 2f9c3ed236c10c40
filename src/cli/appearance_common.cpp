#include "cli/appearance_common.h"

#include <charconv>

#include "landsight/error.h"

namespace landsight::cli {

void add_raw_input_options(CLI::App& cmd, RawInputOptions& opts) {
  cmd.add_option("--pixel-format", opts.pixel_format,
                 "Format of the input files: auto (by name: *.uyvy is a raw UYVY frame, anything "
                 "else an image file) or uyvy (every file is a raw UYVY frame)")
      ->capture_default_str();
  cmd.add_option("--size", opts.size,
                 "Size of raw UYVY frames, WIDTHxHEIGHT in px (required for raw frames; a file must "
                 "hold exactly W*H*2 bytes)")
      ->type_name("WxH");
}

io::RawInput resolve_raw_input(const RawInputOptions& opts) {
  io::RawInput raw;
  raw.force_uyvy = io::parse_input_pixel_format(opts.pixel_format);
  if (!opts.size.empty()) raw.size = io::parse_frame_size(opts.size, "--size");
  return raw;
}

std::vector<float> texton_histogram(const ImageView& image, const TextonDictionary& dictionary,
                                    std::span<const PatchPosition> positions, Backend backend) {
  std::vector<float> histogram(static_cast<std::size_t>(dictionary.textons), 0.0f);
  if (positions.empty()) return histogram;
  auto stage = make_texton(backend);
  stage->configure({image.width, image.height}, dictionary, static_cast<int>(positions.size()));
  std::vector<std::uint16_t> labels(positions.size());
  stage->run(image, positions, labels, histogram);
  return histogram;
}

std::vector<PatchPosition> positions_in(int x0, int y0, int w, int h, int patch_size) {
  std::vector<PatchPosition> out;
  if (w < patch_size || h < patch_size) return out;
  out.reserve(static_cast<std::size_t>(w - patch_size + 1) * static_cast<std::size_t>(h - patch_size + 1));
  for (int y = y0; y + patch_size <= y0 + h; ++y)
    for (int x = x0; x + patch_size <= x0 + w; ++x) out.push_back({x, y});
  return out;
}

std::string number_text(double value) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return "nan";
  return std::string(buf, ptr);
}

}  // namespace landsight::cli
