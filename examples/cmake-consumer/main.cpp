// Uses an installed landsight: FAST on every backend usable here, on a synthetic image of bright
// squares on a dark ground whose corners are known. Exits 0 only when every backend finds the
// same corners as the scalar reference and those corners are the squares' corners.
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <landsight/backend.h>
#include <landsight/config.h>
#include <landsight/error.h>
#include <landsight/fast.h>
#include <landsight/image.h>

namespace {

struct Square {
  int x, y, size;
};

// Where FAST-9 fires on a flat bright square on a flat dark ground, from its definition: a
// pixel inside the square within two steps (|dx| + |dy| <= 2) of one of its corners sees 9 or more
// contiguous dark pixels on its radius-3 circle; every other pixel sees at most 8 (7 along an
// edge) or none. Sorted by (y, x), as run() returns them.
std::vector<landsight::Corner> expected_corners(const std::vector<Square>& squares) {
  std::vector<landsight::Corner> out;
  for (const Square& s : squares) {
    const int x1 = s.x + s.size - 1, y1 = s.y + s.size - 1;
    for (int y = s.y; y <= y1; ++y)
      for (int x = s.x; x <= x1; ++x) {
        const int dx = std::min(x - s.x, x1 - x), dy = std::min(y - s.y, y1 - y);
        if (dx + dy <= 2) out.push_back({x, y, 0});
      }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  return out;
}

std::vector<landsight::Corner> detect(landsight::Backend backend, const landsight::Image& image) {
  auto fast = landsight::make_fast(backend);
  landsight::FastParams params;
  params.threshold = 40;
  // Off: on a two-level image the corners of one cluster tie in score, and the strict
  // suppression would drop them all.
  params.nonmax = false;
  fast->configure(image.shape(), params);
  const auto corners = fast->run(image.view());
  return {corners.begin(), corners.end()};
}

}  // namespace

int main() {
  try {
    const std::vector<Square> squares = {{20, 16, 24}, {70, 40, 30}, {120, 20, 18}, {30, 70, 20}};
    landsight::Image image(160, 112, 1, 30);
    for (const Square& s : squares)
      for (int y = s.y; y < s.y + s.size; ++y)
        for (int x = s.x; x < s.x + s.size; ++x) image.at(x, y) = 200;

    std::cout << "landsight " << LANDSIGHT_VERSION << " (git " << LANDSIGHT_GIT_REVISION << ")\n";
    const std::vector<landsight::Corner> reference = detect(landsight::Backend::scalar, image);
    bool ok = true;

    const std::vector<landsight::Corner> expected = expected_corners(squares);
    bool found_expected = reference.size() == expected.size();
    for (std::size_t i = 0; found_expected && i < expected.size(); ++i)
      found_expected = reference[i].x == expected[i].x && reference[i].y == expected[i].y;
    if (!found_expected) {
      std::cerr << "scalar: " << reference.size() << " corners, not the " << expected.size()
                << " at the squares' corners\n";
      ok = false;
    }

    for (landsight::Backend b : landsight::kAllBackends) {
      const landsight::BackendStatus status = landsight::backend_status(b);
      const std::string name(landsight::backend_name(b));
      if (!status.compiled) continue;
      if (!status.available || !landsight::stage_has_port("fast", b)) {
        std::cout << name << ": skipped (" << status.detail << ")\n";
        continue;
      }
      const std::vector<landsight::Corner> got = detect(b, image);
      const bool same = got == reference;
      std::cout << name << ": " << got.size() << " corners" << (same ? "" : " (differs from scalar)") << "\n";
      ok &= same;
    }
    std::cout << (ok ? "ok" : "FAILED") << std::endl;
    return ok ? EXIT_SUCCESS : EXIT_FAILURE;
  } catch (const landsight::Error& e) {
    std::cerr << "landsight: " << e.what() << "\n";
    return EXIT_FAILURE;
  }
}
