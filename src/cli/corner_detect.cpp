#include "cli/corner_detect.h"

#include <algorithm>

#include "landsight/error.h"

namespace landsight::cli {

std::vector<Corner> detect_corners(const GreyView& image, const io::Preset& preset, Backend backend) {
  auto fast = make_fast(backend);
  fast->configure(image.shape(), preset.fast);
  const auto found = fast->run(image);
  std::vector<Corner> out;
  if (preset.select.max_corners == 0 && preset.select.min_distance == 0) {
    out.assign(found.begin(), found.end());
  } else {
    CornerSelector selector;
    selector.configure(image.shape(), preset.select);
    const auto kept = selector.select(found);
    out.assign(kept.begin(), kept.end());
  }
  // The stages promise (y, x) order; sorting here makes the CLI's output contract independent
  // of that promise.
  std::sort(out.begin(), out.end(), [](const Corner& a, const Corner& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return out;
}

}  // namespace landsight::cli
