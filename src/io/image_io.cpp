#include "io/image_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <mutex>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "landsight/error.h"

namespace landsight::io {
namespace {

cv::Mat checked(cv::Mat img, const std::string& name) {
  if (img.empty()) {
    throw Error("cannot decode image '" + name + "' (truncated or not an image)");
  }
  if (img.cols <= 0 || img.rows <= 0) throw Error("image '" + name + "' has zero size");
  if (img.type() != CV_8UC1) {
    cv::Mat grey;
    img.convertTo(grey, CV_8U);
    img = grey;
  }
  if (!img.isContinuous()) img = img.clone();
  return img;
}

}  // namespace

namespace {
// fd 2 is one per process, so silencers in several threads share one redirection: the first
// saves fd 2 and points it at /dev/null, the last puts it back. Without the count, two threads
// that overlap would each save what they found, and the one finishing last could restore
// /dev/null for good.
std::mutex silencer_mutex;
int silencer_count = 0;  // guarded by silencer_mutex
int silencer_saved = -1;
}  // namespace

StderrSilencer::StderrSilencer() {
  const std::lock_guard<std::mutex> lock(silencer_mutex);
  if (silencer_count++ > 0) return;
  std::fflush(stderr);
  silencer_saved = ::dup(STDERR_FILENO);
  const int null_fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (silencer_saved >= 0 && null_fd >= 0) ::dup2(null_fd, STDERR_FILENO);
  if (null_fd >= 0) ::close(null_fd);
}

StderrSilencer::~StderrSilencer() {
  const std::lock_guard<std::mutex> lock(silencer_mutex);
  if (--silencer_count > 0) return;
  if (silencer_saved >= 0) {
    std::fflush(stderr);
    ::dup2(silencer_saved, STDERR_FILENO);
    ::close(silencer_saved);
    silencer_saved = -1;
  }
}

void require_readable_file(const std::filesystem::path& path, const char* what) {
  const std::string shown = path.string();
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) {
    throw Error(std::string("cannot read ") + what + " '" + shown + "': no such file");
  }
  if (std::filesystem::is_directory(st)) {
    throw Error(std::string("cannot read ") + what + " '" + shown + "': it is a folder");
  }
  std::ifstream probe(path, std::ios::binary);
  if (!probe) {
    throw Error(std::string("cannot read ") + what + " '" + shown + "': permission denied or unreadable");
  }
}

cv::Mat decode_grey_image(const std::vector<unsigned char>& bytes, const std::string& name) {
  if (bytes.empty()) throw Error("cannot decode image '" + name + "' (empty file)");
  // Decoded as colour, then converted with cvtColor: the same grey levels as the commands that
  // read colour for the appearance and convert for the flow (libpng/libjpeg's own grey
  // conversion, IMREAD_GRAYSCALE, differs from it by one level in about half the pixels).
  // Grey files come back exactly: BGR2GRAY of (g, g, g) is g.
  cv::Mat img;
  {
    StderrSilencer quiet;
    try {
      img = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      img.release();
    }
  }
  if (img.empty() || img.type() != CV_8UC3) return checked(img, name);  // the error
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  return checked(grey, name);
}

cv::Mat read_grey_image(const std::filesystem::path& path) {
  require_readable_file(path, "image");
  // Read the bytes ourselves, then decode: a file we could open is then the only thing the
  // decoder sees, and an empty file gets its own message.
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read image '" + path.string() + "': read error");
  return decode_grey_image(bytes, path.string());
}

GreyView grey_view(const cv::Mat& grey) {
  require(grey.type() == CV_8UC1, "expected an 8-bit grey matrix");
  return {grey.data, grey.cols, grey.rows, 1, static_cast<std::ptrdiff_t>(grey.step[0])};
}

}  // namespace landsight::io
