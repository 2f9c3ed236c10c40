// Raw UYVY camera frames: file size checks, round trips, conversions.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "io/raw_frame.h"
#include "landsight/error.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return fs::temp_directory_path() / ("landsight_raw_" + std::string(info->name()) + "_" +
                                      std::to_string(::getpid()) + "_" + name);
}

Image colour_image(int w, int h) {
  Image bgr(w, h, 3);
  for (int c = 0; c < 3; ++c) {
    const Image plane = test::textured_image(w, h, 10u + static_cast<std::uint32_t>(c));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) bgr.at(x, y, c) = plane.at(x, y);
  }
  return bgr;
}

TEST(RawFrame, RoundTripThroughAFile) {
  const Image uyvy = io::bgr_to_uyvy(colour_image(32, 10).view());
  ASSERT_EQ(uyvy.channels(), 2);
  const fs::path path = temp_file("frame.uyvy");
  io::write_uyvy_frame(path, uyvy.view());
  EXPECT_EQ(fs::file_size(path), 32u * 10u * 2u);
  const Image back = io::read_uyvy_frame(path, 32, 10);
  ASSERT_EQ(back.shape(), uyvy.shape());
  ASSERT_EQ(back.channels(), 2);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(back.row(y)[x], uyvy.row(y)[x]);
  // A sub-image view (stride != width * 2) writes only its own pixels.
  const ImageView sub = uyvy.view().sub(2, 1, 10, 5);
  io::write_uyvy_frame(path, sub);
  const Image sub_back = io::read_uyvy_frame(path, 10, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 20; ++x) ASSERT_EQ(sub_back.row(y)[x], sub.row(y)[x]);
  fs::remove(path);
}

TEST(RawFrame, SizeMismatchStatesExpectedAndActual) {
  const fs::path path = temp_file("short.uyvy");
  {
    std::ofstream out(path, std::ios::binary);
    out << std::string(1000, 'x');
  }
  try {
    io::read_uyvy_frame(path, 32, 16);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("1000 bytes"), std::string::npos) << m;
    EXPECT_NE(m.find("expected 1024"), std::string::npos) << m;
  }
  EXPECT_THROW(io::read_uyvy_frame(temp_file("missing.uyvy"), 32, 16), Error);
  fs::remove(path);
}

TEST(RawFrame, DecodesFromMemoryAsTheFileReaderDoes) {
  std::string bytes;
  for (int i = 0; i < 4 * 2 * 2; ++i) bytes.push_back(static_cast<char>(10 + i));
  const Image frame = io::decode_uyvy_frame(bytes, 4, 2, "mem.uyvy");
  ASSERT_EQ(frame.width(), 4);
  ASSERT_EQ(frame.height(), 2);
  ASSERT_EQ(frame.channels(), 2);
  EXPECT_EQ(frame.at(0, 0, 0), 10);  // U0
  EXPECT_EQ(frame.at(1, 0, 1), 13);  // Y1
  EXPECT_EQ(frame.at(3, 1, 1), 25);  // last luma
  try {
    io::decode_uyvy_frame(bytes.substr(1), 4, 2, "mem.uyvy");
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mem.uyvy: 15 bytes, expected 16"), std::string::npos) << m;
  }
  EXPECT_THROW(io::decode_uyvy_frame(bytes, 0, 2, "mem.uyvy"), Error);
  EXPECT_THROW(io::decode_uyvy_frame(bytes, 3, 2, "mem.uyvy"), Error);
}

TEST(RawFrame, OddWidthIsAnError) {
  const fs::path path = temp_file("odd.uyvy");
  {
    std::ofstream out(path, std::ios::binary);
    out << std::string(3 * 4 * 2, 'x');
  }
  EXPECT_THROW(io::read_uyvy_frame(path, 3, 4), Error);
  EXPECT_THROW(io::bgr_to_uyvy(colour_image(7, 4).view()), Error);
  Image odd(3, 4, 2);
  EXPECT_THROW(io::uyvy_to_grey(odd.view()), Error);
  EXPECT_THROW(io::write_uyvy_frame(path, odd.view()), Error);
  fs::remove(path);
}

TEST(RawFrame, ConversionsFollowBt601StudioRange) {
  // One pixel pair: white and black; and a pure red pair.
  Image bgr(4, 1, 3);
  const std::uint8_t px[4][3] = {{255, 255, 255}, {0, 0, 0}, {0, 0, 255}, {0, 0, 255}};
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 3; ++c) bgr.at(x, 0, c) = px[x][c];
  const Image uyvy = io::bgr_to_uyvy(bgr.view());
  EXPECT_EQ(uyvy.at(0, 0, 1), 235);  // white luma
  EXPECT_EQ(uyvy.at(1, 0, 1), 16);   // black luma
  EXPECT_EQ(uyvy.at(0, 0, 0), 128);  // U of a grey pair
  EXPECT_EQ(uyvy.at(1, 0, 0), 128);  // V of a grey pair
  EXPECT_EQ(uyvy.at(2, 0, 1), 82);   // red: Y 82, U 90, V 240
  EXPECT_EQ(uyvy.at(2, 0, 0), 90);
  EXPECT_EQ(uyvy.at(3, 0, 0), 240);
  const Image grey = io::uyvy_to_grey(uyvy.view());
  EXPECT_EQ(grey.channels(), 1);
  EXPECT_EQ(grey.at(0, 0), 235);
  EXPECT_EQ(grey.at(3, 0), 82);
  const Image yuv = io::uyvy_to_yuv(uyvy.view());
  EXPECT_EQ(yuv.channels(), 3);
  EXPECT_EQ(yuv.at(3, 0, 0), 82);
  EXPECT_EQ(yuv.at(3, 0, 1), 90);  // chroma shared by the pair
  EXPECT_EQ(yuv.at(2, 0, 2), 240);
  const Image direct = io::bgr_to_yuv(bgr.view());
  EXPECT_EQ(direct.at(2, 0, 0), 82);
  EXPECT_EQ(direct.at(2, 0, 1), 90);
  EXPECT_EQ(direct.at(2, 0, 2), 240);
  // Without chroma differences inside pairs, UYVY -> YUV equals BGR -> YUV.
  EXPECT_EQ(direct.at(0, 0, 0), yuv.at(0, 0, 0));
}

}  // namespace
}  // namespace landsight
