// Raw camera frames: UYVY (YUV 4:2:2), the AR.Drone 2 / Bebop bottom camera's format, and
// conversions between it, grey, YUV and BGR images.
//
// In memory a UYVY frame of W x H pixels is an Image with channels = 2: per pixel the byte pair
// (chroma, luma), chroma = U on even columns and V on odd columns (U0 Y0 V0 Y1 | U2 Y2 V2 Y3 ...),
// exactly the file's bytes. W must be even (a chroma pair spans two pixels).
// Colour conversion: ITU-R BT.601, studio range (Y 16..235, U and V 16..240 around 128), the
// range camera sensors emit for YUV 4:2:2 video, in the common 8-bit integer form
//   Y = ((66 R + 129 G + 25 B + 128) >> 8) + 16
//   U = ((-38 R - 74 G + 112 B + 128) >> 8) + 128
//   V = ((112 R - 94 G - 18 B + 128) >> 8) + 128
// (arithmetic shift, i.e. floor). In UYVY the U and V of a pixel pair are the rounded mean
// ((a + b + 1) / 2) of the two pixels' own U and V (the camera averages before subsampling).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "landsight/image.h"

namespace landsight::io {

// Reads a raw UYVY frame of width x height pixels. Throws Error if width is odd or not positive,
// the file is missing or unreadable, or its size is not exactly width * height * 2 bytes (the
// message states the expected and the actual size).
Image read_uyvy_frame(const std::filesystem::path& path, int width, int height);

// The same from the file's bytes (what read_uyvy_frame does after reading them); `name` is used
// in messages.
Image decode_uyvy_frame(std::string_view bytes, int width, int height, const std::string& name);

// Writes a UYVY image (channels 2, even width) as a raw frame file, atomically (temporary file,
// then rename). Throws Error naming the path on failure.
void write_uyvy_frame(const std::filesystem::path& path, const ImageView& uyvy);

// UYVY (channels 2) -> grey (channels 1): the luma bytes.
Image uyvy_to_grey(const ImageView& uyvy);
// UYVY -> YUV (channels 3: Y, U, V per pixel; both pixels of a pair get the pair's U and V).
Image uyvy_to_yuv(const ImageView& uyvy);
// BGR (channels 3, as image files decode) -> UYVY (channels 2); width must be even.
Image bgr_to_uyvy(const ImageView& bgr);
// BGR -> YUV (channels 3), per pixel, no chroma subsampling.
Image bgr_to_yuv(const ImageView& bgr);

}  // namespace landsight::io
