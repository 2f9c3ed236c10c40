// Helpers shared by the tests: synthetic images, backend iteration, the shared data folder.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/backend.h"
#include "landsight/image.h"

#include <ostream>

namespace landsight {
// GoogleTest prints parameters with PrintTo (found by ADL): backend names instead of bytes.
inline void PrintTo(Backend backend, std::ostream* os) { *os << backend_name(backend); }
}  // namespace landsight

namespace landsight::test {

// A deterministic, richly textured grey image (sum of blobs and edges from a seed): plenty of
// FAST corners and LK-trackable structure.
Image textured_image(int width, int height, std::uint32_t seed);

// A copy of `image` placed at (x0, y0) inside a larger buffer of `pad` extra columns/rows on
// each side, filled with noise, and the view of it: a sub-image with a stride != width.
struct PaddedImage {
  Image buffer;
  ImageView view;
};
PaddedImage embed_in_larger(const ImageView& image, int pad, std::uint32_t seed);

// Every backend except scalar, for equivalence tests.
std::vector<Backend> non_scalar_backends();
// Those of them with a port of `stage` (stage_ports), and those not compiled in (their tests
// skip, or fail when LANDSIGHT_REQUIRE_BACKENDS names them): a compiled backend without the port
// (avx512 outside segment) is left out; test_registry.cpp tests its absence once.
std::vector<Backend> non_scalar_backends(std::string_view stage);

// Call at the top of a test for a backend: returns true (and calls GTEST_SKIP's equivalent via
// the caller) when the backend is not compiled in or unavailable. When LANDSIGHT_REQUIRE_BACKENDS
// (comma-separated names) lists the backend, an unavailable backend is a failure instead.
// Usage:  if (skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
bool skip_unless_available(Backend backend);

// Path inside ../shared/data (LANDSIGHT_SHARED_DATA); empty when the folder is absent.
std::string shared_data(const std::string& relative);
// Usage:  auto dir = shared_data("ris-downward"); if (dir.empty()) GTEST_SKIP() << "...";

// A fresh folder under the system's temporary directory, named after the running test (plus
// the process id and a random token, so parallel test processes never share one), removed
// with everything in it when the object goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // The path of `name` inside the folder, as a string (ready for a command line).
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Whole-file text helpers (binary mode).
std::string read_text(const std::filesystem::path& path);
void write_text(const std::filesystem::path& path, const std::string& text);

// Name for parameterised tests: the backend's name.
struct BackendName {
  std::string operator()(const ::testing::TestParamInfo<Backend>& info) const {
    return std::string(backend_name(info.param));
  }
};

}  // namespace landsight::test
