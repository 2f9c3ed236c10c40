#include "bench_frames.h"

#include <filesystem>
#include <map>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>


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

FramePair make_pair(int width, int height) {
  const std::filesystem::path dir = std::filesystem::path(LANDSIGHT_SHARED_DATA) / "ris-downward" / "frames";
  cv::Mat a = load_or_empty(dir / "00700.png");
  cv::Mat b = load_or_empty(dir / "00701.png");
  FramePair pair;
  if (!a.empty() && !b.empty()) {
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

const FramePair& frame_pair(int width, int height) {
  static std::map<std::pair<int, int>, FramePair> cache;
  auto it = cache.find({width, height});
  if (it == cache.end()) it = cache.emplace(std::make_pair(width, height), make_pair(width, height)).first;
  return it->second;
}

}  // namespace landsight::bench
