#include "core/embedded_files.h"

#include <string>

#include "landsight/error.h"

namespace landsight {

const EmbeddedFile& find_embedded(std::span<const EmbeddedFile> files, std::string_view path) {
  for (const auto& f : files) {
    if (f.path == path) return f;
  }
  std::string known;
  for (const auto& f : files) known += (known.empty() ? "" : ", ") + std::string(f.path);
  throw Error("no embedded file '" + std::string(path) + "' (embedded: " + known + ")");
}

}  // namespace landsight
