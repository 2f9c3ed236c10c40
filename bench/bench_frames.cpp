#include "bench_frames.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "landsight/error.h"

namespace landsight::bench {
namespace {

Image to_image(const cv::Mat& grey) {
  Image img(grey.cols, grey.rows);
  for (int y = 0; y < grey.rows; ++y)
    std::copy(grey.ptr<std::uint8_t>(y), grey.ptr<std::uint8_t>(y) + grey.cols, img.row(y));
  return img;
}

cv::Mat load_or_empty(const std::filesystem::path& p) {
  if (!std::filesystem::exists(p)) return {};
  return cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
}

// The frames given with --frames: both images at their own size, and where they came from.
struct UserFrames {
  cv::Mat first, second;
  std::string source;
};
std::optional<UserFrames>& user() {
  static std::optional<UserFrames> frames;
  return frames;
}

bool is_image_name(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"}) {
    if (ext == e) return true;
  }
  return false;
}

FramePair make_pair(int width, int height) {
  const std::filesystem::path dir = std::filesystem::path(LANDSIGHT_SHARED_DATA) / "ris-downward" / "frames";
  cv::Mat a, b;
  FramePair pair;
  if (!user()) {
    a = load_or_empty(dir / "00700.png");
    b = load_or_empty(dir / "00701.png");
  }
  if (user()) {
    a = user()->first.clone();
    b = user()->second.clone();
    pair.source = user()->source;
  } else if (!a.empty() && !b.empty()) {
    pair.source = "ris-downward frames 700-701";
  } else {
    // Band-limited noise at two scales, and the same texture shifted by (2, 1) px.
    cv::Mat noise(250, 330, CV_32F), fine(250, 330, CV_32F);
    cv::setRNGSeed(1);
    cv::randn(noise, 0, 60);
    cv::randn(fine, 0, 25);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3.0);
    cv::GaussianBlur(fine, fine, cv::Size(0, 0), 0.8);
    cv::Mat tex = noise * 4 + fine + 128, tex8;
    tex.convertTo(tex8, CV_8U);
    a = tex8(cv::Rect(5, 5, 320, 240)).clone();
    b = tex8(cv::Rect(3, 4, 320, 240)).clone();
    pair.source = "rendered noise texture (shared data absent)";
  }
  if (a.cols != width || a.rows != height) {
    cv::resize(a, a, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    cv::resize(b, b, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    pair.source += ", resized to " + std::to_string(width) + "x" + std::to_string(height);
  }
  pair.first = to_image(a);
  pair.second = to_image(b);
  return pair;
}

}  // namespace

void use_frames_from(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw Error("--frames '" + dir.string() + "': no such folder");
  }
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && is_image_name(entry.path())) images.push_back(entry.path());
  }
  if (ec) throw Error("--frames '" + dir.string() + "': cannot list the folder: " + ec.message());
  std::sort(images.begin(), images.end());
  if (images.size() < 2) {
    throw Error("--frames '" + dir.string() + "': " + std::to_string(images.size()) +
                " image(s) (png, jpg, jpeg, bmp, pgm, ppm, tif, tiff); two are needed");
  }
  UserFrames f;
  f.first = cv::imread(images[0].string(), cv::IMREAD_GRAYSCALE);
  if (f.first.empty()) throw Error("--frames: cannot read the image '" + images[0].string() + "'");
  f.second = cv::imread(images[1].string(), cv::IMREAD_GRAYSCALE);
  if (f.second.empty()) throw Error("--frames: cannot read the image '" + images[1].string() + "'");
  if (f.first.size() != f.second.size()) {
    throw Error("--frames: '" + images[0].filename().string() + "' is " + std::to_string(f.first.cols) + "x" +
                std::to_string(f.first.rows) + " but '" + images[1].filename().string() + "' is " +
                std::to_string(f.second.cols) + "x" + std::to_string(f.second.rows));
  }
  if (f.first.cols < 64 || f.first.rows < 48) {
    throw Error("--frames: the images are " + std::to_string(f.first.cols) + "x" + std::to_string(f.first.rows) +
                " px; at least 64x48 px are needed");
  }
  f.source = dir.string() + ": " + images[0].filename().string() + ", " + images[1].filename().string() + " (" +
             std::to_string(f.first.cols) + "x" + std::to_string(f.first.rows) + ")";
  user() = std::move(f);
}

bool user_frames() { return user().has_value(); }

std::vector<std::pair<int, int>> resolutions() {
  std::vector<std::pair<int, int>> out = {{320, 240}, {640, 480}};
  if (user()) {
    const std::pair<int, int> own{user()->first.cols, user()->first.rows};
    if (std::find(out.begin(), out.end(), own) == out.end()) out.push_back(own);
  }
  return out;
}

const FramePair& frame_pair(int width, int height) {
  static std::map<std::pair<int, int>, FramePair> cache;
  auto it = cache.find({width, height});
  if (it == cache.end()) it = cache.emplace(std::make_pair(width, height), make_pair(width, height)).first;
  return it->second;
}

}  // namespace landsight::bench
