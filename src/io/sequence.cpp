#include "io/sequence.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <string>
#include <string_view>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/image_io.h"
#include "landsight/error.h"

namespace landsight::io {
namespace {

constexpr std::array<std::string_view, 8> kImageExtensions = {
    ".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

}  // namespace

bool is_image_file_name(const std::filesystem::path& path) {
  const std::string ext = lower(path.extension().string());
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

std::optional<long> number_in_file_name(const std::filesystem::path& path) {
  const std::string stem = path.stem().string();
  std::size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  if (end == 0) return std::nullopt;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  // Cap the length so a long digit run cannot overflow; such names fall back to the index.
  if (end - begin > 15) return std::nullopt;
  return std::stol(stem.substr(begin, end - begin));
}

Sequence::Sequence(Sequence&&) noexcept = default;
Sequence& Sequence::operator=(Sequence&&) noexcept = default;
Sequence::~Sequence() = default;

Sequence Sequence::open(const std::filesystem::path& input) {
  const std::string shown = input.string();
  std::error_code ec;
  const auto st = std::filesystem::status(input, ec);
  if (!std::filesystem::exists(st)) {
    throw Error("cannot open sequence '" + shown + "': no such file or folder");
  }
  Sequence seq;
  seq.source_ = input;
  if (std::filesystem::is_directory(st)) {
    for (const auto& entry : std::filesystem::directory_iterator(input, ec)) {
      std::error_code fec;
      if (entry.is_regular_file(fec) && is_image_file_name(entry.path())) {
        seq.files_.push_back(entry.path());
      }
    }
    if (ec) throw Error("cannot list folder '" + shown + "': " + ec.message());
    if (seq.files_.empty()) {
      throw Error("folder '" + shown +
                  "' has no image files (png, jpg, jpeg, bmp, pgm, ppm, tif, tiff)");
    }
    std::sort(seq.files_.begin(), seq.files_.end(),
              [](const auto& a, const auto& b) { return a.filename() < b.filename(); });
    return seq;
  }
  if (is_image_file_name(input)) {
    throw Error("'" + shown +
                "' is a single image; a sequence is a folder of image files or a video file");
  }
  require_readable_file(input, "video");
  seq.video_ = std::make_unique<cv::VideoCapture>();
  bool opened = false;
  try {
    StderrSilencer quiet;  // failed probes of other video backends print to stderr
    opened = seq.video_->open(shown);
  } catch (const cv::Exception&) {
    opened = false;
  }
  if (!opened || !seq.video_->isOpened()) {
    throw Error("cannot open video '" + shown + "' (not a video OpenCV can decode)");
  }
  const double count = seq.video_->get(cv::CAP_PROP_FRAME_COUNT);
  if (count >= 1 && count < 1e9) seq.video_count_ = static_cast<int>(count);
  return seq;
}

std::optional<int> Sequence::frame_count() const {
  if (video_) return video_count_;
  return static_cast<int>(files_.size());
}

bool Sequence::next(Frame& frame) {
  cv::Mat grey;
  std::string name;
  long number = position_;
  if (video_) {
    cv::Mat raw;
    if (!video_->read(raw) || raw.empty()) return false;
    name = source_.filename().string() + "#" + std::to_string(position_);
    if (raw.channels() == 3) {
      cv::cvtColor(raw, grey, cv::COLOR_BGR2GRAY);
    } else if (raw.channels() == 4) {
      cv::cvtColor(raw, grey, cv::COLOR_BGRA2GRAY);
    } else {
      grey = raw;
    }
    if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
    if (!grey.isContinuous()) grey = grey.clone();
  } else {
    if (position_ >= static_cast<int>(files_.size())) return false;
    const auto& path = files_[static_cast<std::size_t>(position_)];
    name = path.filename().string();
    try {
      grey = read_grey_image(path);
    } catch (const Error& e) {
      throw Error(std::string("frame ") + std::to_string(position_) + ": " + e.what());
    }
    if (auto n = number_in_file_name(path)) number = *n;
  }
  if (position_ == 0) {
    size_ = grey.size();
  } else if (grey.size() != size_) {
    throw Error("frame '" + name + "' is " + size_text(grey.size()) +
                " but the sequence's first frame is " + size_text(size_));
  }
  frame.grey = grey;
  frame.index = position_;
  frame.number = number;
  frame.name = name;
  ++position_;
  return true;
}

}  // namespace landsight::io
