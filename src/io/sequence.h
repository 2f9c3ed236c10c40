// An image sequence: a folder of image files (sorted by name) or a video file.
//
// Folder: files with the extensions png, jpg, jpeg, bmp, pgm, ppm, tif, tiff (any case) are the
// frames, in lexicographic order of their names; other files are ignored. A frame's number is
// the last run of digits in its file name (00600.png -> 600), or its index when the name has no
// digits. Video: anything else that cv::VideoCapture opens; the frame number is the index.
// Frames are converted to 8-bit grey. All frames must have the size of the first.
//
// Raw frames: a file named *.uyvy (in a folder, or alone for a still image) is a raw UYVY
// (YUV 4:2:2) frame, io/raw_frame.h; with RawInput::force_uyvy (the CLI's --pixel-format uyvy)
// every regular, non-hidden file is one, whatever its name. Raw files carry no size, so
// RawInput::size (--size WxH) is required for them; a file whose byte count is not W*H*2 is an
// error naming the file, its byte count and the expected one.
// Consumers get the grey frame (the flow's input) and, when they ask for a pixel format
// (textons), the frame in that format as well: image files decode as BGR and convert to grey,
// yuv (bgr_to_yuv) or uyvy (bgr_to_uyvy, even width); raw UYVY frames convert to grey
// (uyvy_to_grey) or yuv (uyvy_to_yuv) or stay uyvy. Raw UYVY -> bgr is refused: the studio-range
// inverse would be a new colour conversion no model in landsight was trained with.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "landsight/image.h"
#include "landsight/texton.h"

namespace cv {
class VideoCapture;
}

namespace landsight::io {

struct Frame {
  cv::Mat grey;       // CV_8UC1, continuous
  Image appearance;   // in RawInput::appearance's format; empty when none was asked for
  int index = 0;      // 0, 1, 2, ... in sequence order
  long number = 0;    // from the file name (folder) or the index (video)
  std::string name;   // file name, or "<video>#<index>"
};

// How raw frames are recognised and what the consumer needs.
struct RawInput {
  bool force_uyvy = false;          // every file is a raw UYVY frame (--pixel-format uyvy)
  std::optional<Shape> size;        // W x H in px of raw frames (--size)
  std::optional<PixelFormat> appearance;  // also fill Frame::appearance in this format
};

// "auto" (by file name: .uyvy is raw, other files are decoded) or "uyvy" (every file is raw):
// the CLI's --pixel-format. Throws Error naming the valid values.
bool parse_input_pixel_format(const std::string& text);
// "320x240" -> {320, 240}; throws Error naming `flag` for anything else or a zero side.
Shape parse_frame_size(const std::string& text, const std::string& flag);

// True for a raw UYVY frame file under `raw` (a .uyvy name, or force_uyvy).
bool is_raw_frame_file(const std::filesystem::path& path, const RawInput& raw);

// A single still image (`landsight predict`, `segment`): an image file or a raw UYVY frame.
struct Still {
  Image appearance;  // in `format`
  cv::Mat grey;      // CV_8UC1
  cv::Mat display;   // CV_8UC3 BGR for overlays (grey replicated for raw frames)
};
Still read_still(const std::filesystem::path& path, PixelFormat format, const RawInput& raw);

// A BGR (CV_8UC3) or raw UYVY image in `format`; `name` is used in messages.
Image bgr_to_format(const cv::Mat& bgr, PixelFormat format, const std::string& name);
Image uyvy_to_format(const Image& uyvy, PixelFormat format, const std::string& name);

// True when the extension is one of the image extensions above.
bool is_image_file_name(const std::filesystem::path& path);

// The last run of digits in the file name's stem, if any ("img_00600.png" -> 600).
std::optional<long> number_in_file_name(const std::filesystem::path& path);

class Sequence {
 public:
  // Throws Error for a missing path, an empty folder (no image files), a single image file
  // (a sequence needs a folder or a video), or a video OpenCV cannot open.
  static Sequence open(const std::filesystem::path& input, const RawInput& raw = {});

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
  RawInput raw_;
  std::vector<std::filesystem::path> files_;
  std::unique_ptr<cv::VideoCapture> video_;
  std::optional<int> video_count_;
  int position_ = 0;
  cv::Size size_{0, 0};
};

}  // namespace landsight::io
