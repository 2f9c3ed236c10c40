// Text files embedded into the library at build time (cmake/embed.cmake): the OpenCL kernels
// (kernels/*.cl, *.clh) and the parameter presets (presets/*.toml). The tables are constexpr
// arrays of string views (cmake/embed_script.cmake): constant-initialised, read-only, safe to
// read from any thread.
#pragma once

#include <span>
#include <string_view>

namespace landsight {

struct EmbeddedFile {
  std::string_view path;    // relative to the source tree, e.g. "kernels/fast.cl"
  std::string_view content;
  std::string_view sha256;  // of the file when it was embedded
};

std::span<const EmbeddedFile> landsight_embedded_kernels();
std::span<const EmbeddedFile> landsight_embedded_presets();

// The embedded file with this path; throws Error listing what is embedded if there is none.
const EmbeddedFile& find_embedded(std::span<const EmbeddedFile> files, std::string_view path);

}  // namespace landsight
