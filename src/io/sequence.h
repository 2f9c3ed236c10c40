// An image sequence: a folder of image files (sorted by name) or a video file.
//
// Folder: files with the extensions png, jpg, jpeg, bmp, pgm, ppm, tif, tiff (any case) are the
// frames, in lexicographic order of their names; other files are ignored. A frame's number is
// the last run of digits in its file name (00600.png -> 600), or its index when the name has no
// digits. Video: anything else that cv::VideoCapture opens; the frame number is the index.
// Frames are converted to 8-bit grey. All frames must have the size of the first.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace cv {
class VideoCapture;
}

namespace landsight::io {

struct Frame {
  cv::Mat grey;       // CV_8UC1, continuous
  int index = 0;      // 0, 1, 2, ... in sequence order
  long number = 0;    // from the file name (folder) or the index (video)
  std::string name;   // file name, or "<video>#<index>"
};

// True when the extension is one of the image extensions above.
bool is_image_file_name(const std::filesystem::path& path);

// The last run of digits in the file name's stem, if any ("img_00600.png" -> 600).
std::optional<long> number_in_file_name(const std::filesystem::path& path);

class Sequence {
 public:
  // Throws Error for a missing path, an empty folder (no image files), a single image file
  // (a sequence needs a folder or a video), or a video OpenCV cannot open.
  static Sequence open(const std::filesystem::path& input);

  Sequence(Sequence&&) noexcept;
  Sequence& operator=(Sequence&&) noexcept;
  ~Sequence();

  // Frame count if known (a folder's file count; a video's reported count, which some
  // containers do not know).
  std::optional<int> frame_count() const;
  bool is_video() const { return video_ != nullptr; }

  // Reads the next frame into `frame`; false at the end. Throws Error naming the file for an
  // unreadable frame or one whose size differs from the first frame.
  bool next(Frame& frame);

 private:
  Sequence() = default;
  std::filesystem::path source_;
  std::vector<std::filesystem::path> files_;
  std::unique_ptr<cv::VideoCapture> video_;
  std::optional<int> video_count_;
  int position_ = 0;
  cv::Size size_{0, 0};
};

}  // namespace landsight::io
