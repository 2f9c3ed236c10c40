#include "io/sequence.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/image_io.h"
#include "io/raw_frame.h"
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

std::string size_text(Shape s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// An image file decoded as BGR (grey files are replicated into three channels).
cv::Mat read_bgr_image(const std::filesystem::path& path) {
  require_readable_file(path, "image");
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read image '" + path.string() + "': read error");
  if (bytes.empty()) throw Error("cannot decode image '" + path.string() + "' (empty file)");
  cv::Mat img;
  {
    StderrSilencer quiet;
    try {
      img = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      img.release();
    }
  }
  if (img.empty()) throw Error("cannot decode image '" + path.string() + "' (truncated or not an image)");
  if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
  if (!img.isContinuous()) img = img.clone();
  return img;
}

// A raw UYVY frame, with the size check stated in the CLI's terms.
Image read_raw(const std::filesystem::path& path, const RawInput& raw) {
  if (!raw.size) {
    throw Error("raw UYVY frame '" + path.string() +
                "' needs its size: give --size WIDTHxHEIGHT (px), e.g. --size 320x240");
  }
  require_readable_file(path, "raw frame");
  const Shape s = *raw.size;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  const auto expected = static_cast<std::uintmax_t>(s.width) * static_cast<std::uintmax_t>(s.height) * 2;
  if (!ec && bytes != expected) {
    throw Error("raw UYVY frame '" + path.string() + "' has " + std::to_string(bytes) +
                " bytes but --size " + size_text(s) + " needs " + std::to_string(expected) +
                " (W*H*2)");
  }
  return read_uyvy_frame(path, s.width, s.height);
}

cv::Mat grey_mat(const Image& grey) {
  cv::Mat m(grey.height(), grey.width(), CV_8UC1);
  for (int y = 0; y < grey.height(); ++y) std::memcpy(m.ptr(y), grey.row(y), static_cast<std::size_t>(grey.width()));
  return m;
}

ImageView bgr_view(const cv::Mat& bgr) {
  return {bgr.data, bgr.cols, bgr.rows, 3, static_cast<std::ptrdiff_t>(bgr.step[0])};
}

}  // namespace

bool parse_input_pixel_format(const std::string& text) {
  if (text == "auto" || text.empty()) return false;
  if (text == "uyvy") return true;
  throw Error("--pixel-format '" + text +
              "' is invalid: 'auto' (by file name: .uyvy files are raw UYVY, others are image "
              "files) or 'uyvy' (every file is a raw UYVY frame)");
}

Shape parse_frame_size(const std::string& text, const std::string& flag) {
  const std::size_t x = text.find_first_of("xX");
  auto number = [&](std::string_view part, int& out) {
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), out);
    return ec == std::errc() && ptr == part.data() + part.size() && !part.empty() && out > 0 && out <= 100000;
  };
  int w = 0, h = 0;
  const std::string_view t(text);
  if (x == std::string::npos || !number(t.substr(0, x), w) || !number(t.substr(x + 1), h)) {
    throw Error(flag + " '" + text + "' is invalid: expected WIDTHxHEIGHT in px, e.g. 320x240");
  }
  return {w, h};
}

bool is_raw_frame_file(const std::filesystem::path& path, const RawInput& raw) {
  return raw.force_uyvy || lower(path.extension().string()) == ".uyvy";
}

Image bgr_to_format(const cv::Mat& bgr, PixelFormat format, const std::string& name) {
  require(bgr.type() == CV_8UC3, "image '" + name + "' is not 8-bit BGR");
  const ImageView v = bgr_view(bgr);
  switch (format) {
    case PixelFormat::bgr: return Image::copy_of(v);
    case PixelFormat::yuv: return bgr_to_yuv(v);
    case PixelFormat::uyvy:
      if (bgr.cols % 2 != 0) {
        throw Error("image '" + name + "' is " + std::to_string(bgr.cols) +
                    " px wide: a uyvy model needs an even width (a chroma pair spans two pixels)");
      }
      return bgr_to_uyvy(v);
    case PixelFormat::grey: {
      cv::Mat grey;
      cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
      return Image::copy_of({grey.data, grey.cols, grey.rows, 1, static_cast<std::ptrdiff_t>(grey.step[0])});
    }
  }
  throw Error("unknown pixel format code " + std::to_string(static_cast<int>(format)));
}

Image uyvy_to_format(const Image& uyvy, PixelFormat format, const std::string& name) {
  switch (format) {
    case PixelFormat::uyvy: return uyvy;
    case PixelFormat::grey: return uyvy_to_grey(uyvy.view());
    case PixelFormat::yuv: return uyvy_to_yuv(uyvy.view());
    case PixelFormat::bgr: break;
  }
  throw Error("raw UYVY frame '" + name +
              "' cannot feed a bgr model (landsight converts raw UYVY to grey, yuv or uyvy only)");
}

Still read_still(const std::filesystem::path& path, PixelFormat format, const RawInput& raw) {
  Still s;
  const std::string name = path.string();
  if (is_raw_frame_file(path, raw)) {
    const Image uyvy = read_raw(path, raw);
    s.appearance = uyvy_to_format(uyvy, format, name);
    s.grey = grey_mat(uyvy_to_grey(uyvy.view()));
    cv::cvtColor(s.grey, s.display, cv::COLOR_GRAY2BGR);
    return s;
  }
  if (is_image_file_name(path) || std::filesystem::exists(path)) {
    s.display = read_bgr_image(path);
    s.appearance = bgr_to_format(s.display, format, name);
    cv::cvtColor(s.display, s.grey, cv::COLOR_BGR2GRAY);
    return s;
  }
  require_readable_file(path, "image");  // throws: no such file
  return s;
}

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

Sequence Sequence::open(const std::filesystem::path& input, const RawInput& raw) {
  const std::string shown = input.string();
  std::error_code ec;
  const auto st = std::filesystem::status(input, ec);
  if (!std::filesystem::exists(st)) {
    throw Error("cannot open sequence '" + shown + "': no such file or folder");
  }
  Sequence seq;
  seq.source_ = input;
  seq.raw_ = raw;
  if (std::filesystem::is_directory(st)) {
    for (const auto& entry : std::filesystem::directory_iterator(input, ec)) {
      std::error_code fec;
      const bool hidden = entry.path().filename().string().rfind('.', 0) == 0;
      if (entry.is_regular_file(fec) && !hidden &&
          (is_image_file_name(entry.path()) || is_raw_frame_file(entry.path(), raw))) {
        seq.files_.push_back(entry.path());
      }
    }
    if (ec) throw Error("cannot list folder '" + shown + "': " + ec.message());
    if (seq.files_.empty()) {
      throw Error("folder '" + shown +
                  "' has no image files (png, jpg, jpeg, bmp, pgm, ppm, tif, tiff, or raw .uyvy)");
    }
    std::sort(seq.files_.begin(), seq.files_.end(),
              [](const auto& a, const auto& b) { return a.filename() < b.filename(); });
    return seq;
  }
  if (is_image_file_name(input) || is_raw_frame_file(input, raw)) {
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
  Image appearance;
  std::string name;
  long number = position_;
  if (video_) {
    cv::Mat raw;
    if (!video_->read(raw) || raw.empty()) return false;
    name = source_.filename().string() + "#" + std::to_string(position_);
    if (raw_.appearance) {
      cv::Mat bgr;
      if (raw.channels() == 3) {
        bgr = raw;
      } else if (raw.channels() == 4) {
        cv::cvtColor(raw, bgr, cv::COLOR_BGRA2BGR);
      } else {
        cv::cvtColor(raw, bgr, cv::COLOR_GRAY2BGR);
      }
      if (bgr.depth() != CV_8U) bgr.convertTo(bgr, CV_8U);
      if (!bgr.isContinuous()) bgr = bgr.clone();
      appearance = bgr_to_format(bgr, *raw_.appearance, name);
    }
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
      if (is_raw_frame_file(path, raw_)) {
        const Image uyvy = read_raw(path, raw_);
        grey = grey_mat(uyvy_to_grey(uyvy.view()));
        if (raw_.appearance) appearance = uyvy_to_format(uyvy, *raw_.appearance, path.string());
      } else if (raw_.appearance) {
        // Colour once, grey from it: the appearance and the flow see the same decode.
        const cv::Mat bgr = read_bgr_image(path);
        cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
        appearance = bgr_to_format(bgr, *raw_.appearance, path.string());
      } else {
        grey = read_grey_image(path);
      }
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
  frame.appearance = std::move(appearance);
  frame.index = position_;
  frame.number = number;
  frame.name = name;
  ++position_;
  return true;
}

}  // namespace landsight::io
