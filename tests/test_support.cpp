#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include "core/rng.h"

namespace landsight::test {

Image textured_image(int width, int height, std::uint32_t seed) {
  Rng rng(seed);
  std::vector<float> acc(static_cast<std::size_t>(width) * height, 128.0f);
  // Blobs of random size and contrast, then rectangles with hard edges: corners at many scales.
  const int blobs = std::max(8, width * height / 600);
  for (int i = 0; i < blobs; ++i) {
    const double cx = rng.uniform() * width, cy = rng.uniform() * height;
    const double r = 2.0 + rng.uniform() * 10.0;
    const double a = (rng.uniform() - 0.5) * 160.0;
    const int x0 = std::max(0, static_cast<int>(cx - 3 * r)), x1 = std::min(width - 1, static_cast<int>(cx + 3 * r));
    const int y0 = std::max(0, static_cast<int>(cy - 3 * r)), y1 = std::min(height - 1, static_cast<int>(cy + 3 * r));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double d2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (r * r);
        acc[static_cast<std::size_t>(y) * width + x] += static_cast<float>(a * std::exp(-d2));
      }
  }
  const int rects = std::max(4, width * height / 3000);
  for (int i = 0; i < rects; ++i) {
    const int x0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(width)));
    const int y0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(height)));
    const int w = 3 + static_cast<int>(rng.below(20)), h = 3 + static_cast<int>(rng.below(20));
    const float a = static_cast<float>((rng.uniform() - 0.5) * 120.0);
    for (int y = y0; y < std::min(height, y0 + h); ++y)
      for (int x = x0; x < std::min(width, x0 + w); ++x) acc[static_cast<std::size_t>(y) * width + x] += a;
  }
  Image img(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float v = acc[static_cast<std::size_t>(y) * width + x] + static_cast<float>(rng.below(7)) - 3.0f;
      img.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  return img;
}

PaddedImage embed_in_larger(const ImageView& image, int pad, std::uint32_t seed) {
  Rng rng(seed);
  PaddedImage p;
  p.buffer = Image(image.width + 2 * pad + 1, image.height + 2 * pad, image.channels);
  for (int y = 0; y < p.buffer.height(); ++y)
    for (int x = 0; x < p.buffer.width() * image.channels; ++x)
      p.buffer.row(y)[x] = static_cast<std::uint8_t>(rng.below(256));
  for (int y = 0; y < image.height; ++y)
    std::copy(image.row(y), image.row(y) + image.width * image.channels,
              p.buffer.row(y + pad) + pad * image.channels);
  p.view = p.buffer.view().sub(pad, pad, image.width, image.height);
  return p;
}

std::vector<Backend> non_scalar_backends() {
  std::vector<Backend> out;
  for (Backend b : kAllBackends)
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

std::vector<Backend> non_scalar_backends(std::string_view stage) {
  std::vector<Backend> out;
  for (Backend b : non_scalar_backends())
    if (stage_has_port(stage, b) || !backend_status(b).compiled) out.push_back(b);
  return out;
}

namespace {
bool required(Backend backend) {
  const char* list = std::getenv("LANDSIGHT_REQUIRE_BACKENDS");
  if (list == nullptr) return false;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (item == backend_name(backend)) return true;
  return false;
}
}  // namespace

bool skip_unless_available(Backend backend) {
  const BackendStatus s = backend_status(backend);
  if (s.available) return false;
  if (required(backend)) {
    ADD_FAILURE() << "backend " << backend_name(backend)
                  << " is listed in LANDSIGHT_REQUIRE_BACKENDS but unavailable: " << s.detail;
    return true;
  }
  return true;
}

TempDir::TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "landsight-test";
  if (info != nullptr) name += std::string("-") + info->test_suite_name() + "-" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';  // parameterised test names
  std::random_device device;
  name += "-" + std::to_string(device()) + std::to_string(device());
  path_ = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string shared_data(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(LANDSIGHT_SHARED_DATA) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

}  // namespace landsight::test
