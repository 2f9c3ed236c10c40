// Reading image files as 8-bit grey, with errors that say what is wrong with the file.
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

#include "landsight/image.h"

namespace landsight::io {

// Reads `path` as an 8-bit single-channel image (cv::IMREAD_GRAYSCALE: colour is converted,
// 16-bit is scaled to 8-bit). Throws Error for: a missing file, a folder, a file that cannot be
// opened, a file OpenCV cannot decode (truncated, not an image), and a zero-size image.
cv::Mat read_grey_image(const std::filesystem::path& path);

// Decodes an image held in memory (same rules); `name` is used in messages.
cv::Mat decode_grey_image(const std::vector<unsigned char>& bytes, const std::string& name);

// Throws Error unless `path` is an existing, readable regular file; `what` names it in the
// message ("image", "log", ...).
void require_readable_file(const std::filesystem::path& path, const char* what);

// While alive, stderr goes to /dev/null. Codec libraries (libpng, libjpeg, GStreamer) print
// their own diagnostics before OpenCV reports a failure; the CLI promises one error line, so
// decoders and video probes run inside one of these. Safe in several threads at once: fd 2 is
// the process's, so it stays silenced while any silencer lives (other threads' stderr output
// in that time is lost too).
class StderrSilencer {
 public:
  StderrSilencer();
  ~StderrSilencer();
  StderrSilencer(const StderrSilencer&) = delete;
  StderrSilencer& operator=(const StderrSilencer&) = delete;
};

// A non-owning view of a CV_8UC1 matrix (valid while the matrix lives).
GreyView grey_view(const cv::Mat& grey);

}  // namespace landsight::io
