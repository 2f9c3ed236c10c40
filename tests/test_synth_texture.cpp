// Textures of the flight renderer: GIMP pattern files, photographs, mip levels and trilinear
// sampling (known answers), procedural families (deterministic, corner-rich, distinct,
// seamless), and the library's photo / fallback resolution.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "landsight/error.h"
#include "landsight/fast.h"
#include "synth/texture.h"
#include "test_support.h"

namespace landsight::synth {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// ---------------------------------------------------------------------------------------------
// Helpers

void put_be32(std::string& s, std::uint32_t v) {
  s.push_back(static_cast<char>(v >> 24));
  s.push_back(static_cast<char>(v >> 16));
  s.push_back(static_cast<char>(v >> 8));
  s.push_back(static_cast<char>(v));
}

// A .pat file: header (with `name`, NUL-terminated) then `pixels` as given.
std::string pat_bytes(std::uint32_t width, std::uint32_t height, std::uint32_t depth,
                      const std::string& pixels, const std::string& name = "test",
                      const char* magic = "GPAT", std::uint32_t version = 1,
                      std::int64_t header_size = -1) {
  std::string s;
  const auto hs = static_cast<std::uint32_t>(header_size >= 0 ? header_size
                                                               : 24 + name.size() + 1);
  put_be32(s, hs);
  put_be32(s, version);
  put_be32(s, width);
  put_be32(s, height);
  put_be32(s, depth);
  s.append(magic, 4);
  s += name;
  s.push_back('\0');
  s += pixels;
  return s;
}

void write_file(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The Error message of f(), or "" when it does not throw.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Image make_bgr(int w, int h, const std::vector<std::array<int, 3>>& px) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        img.at(x, y, c) = static_cast<std::uint8_t>(px[static_cast<std::size_t>(y * w + x)][c]);
  return img;
}

Image grey_of(const Image& bgr) {
  Image g(bgr.width(), bgr.height(), 1);
  for (int y = 0; y < bgr.height(); ++y)
    for (int x = 0; x < bgr.width(); ++x)
      g.at(x, y) = static_cast<std::uint8_t>(
          (29 * bgr.at(x, y, 0) + 150 * bgr.at(x, y, 1) + 77 * bgr.at(x, y, 2) + 128) >> 8);
  return g;
}

std::uint64_t fnv1a(const Image& img) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  const std::size_t n = static_cast<std::size_t>(img.width()) * img.height() * img.channels();
  for (std::size_t i = 0; i < n; ++i) h = (h ^ img.data()[i]) * 0x100000001b3ull;
  return h;
}

std::array<float, 3> sample(const Texture& t, double u, double v, double footprint = 1.0) {
  std::array<float, 3> out{};
  t.sample(u, v, footprint, out.data());
  return out;
}

void expect_texel(const std::array<float, 3>& got, const Image& img, int x, int y,
                  const char* what) {
  for (int c = 0; c < 3; ++c) EXPECT_EQ(got[c], img.at(x, y, c)) << what << " channel " << c;
}

// ---------------------------------------------------------------------------------------------
// GIMP patterns

TEST(GimpPattern, ReadsHandWrittenRgbExactly) {
  TempDir dir;
  // 3 x 2 RGB, row-major, top row first.
  const std::string rgb = {'\x01', '\x02', '\x03', '\x10', '\x20', '\x30', '\xff', '\x00', '\x80',
                           '\x07', '\x08', '\x09', '\x00', '\x00', '\x00', '\x7f', '\x7e', '\x7d'};
  write_file(dir.path() / "p.pat", pat_bytes(3, 2, 3, rgb, "hand written"));
  const Image img = read_gimp_pattern(dir.path() / "p.pat");
  ASSERT_EQ(img.width(), 3);
  ASSERT_EQ(img.height(), 2);
  ASSERT_EQ(img.channels(), 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      const auto* p = reinterpret_cast<const std::uint8_t*>(rgb.data()) + (y * 3 + x) * 3;
      EXPECT_EQ(img.at(x, y, 0), p[2]) << x << "," << y;  // B
      EXPECT_EQ(img.at(x, y, 1), p[1]) << x << "," << y;  // G
      EXPECT_EQ(img.at(x, y, 2), p[0]) << x << "," << y;  // R
    }
  }
}

TEST(GimpPattern, GreyAndAlphaDepths) {
  TempDir dir;
  write_file(dir.path() / "g.pat", pat_bytes(2, 1, 1, std::string{'\x05', '\xfa'}));
  write_file(dir.path() / "ga.pat", pat_bytes(2, 1, 2, std::string{'\x05', '\x00', '\xfa', '\x11'}));
  write_file(dir.path() / "rgba.pat",
             pat_bytes(1, 1, 4, std::string{'\x0a', '\x0b', '\x0c', '\x00'}));
  for (const char* name : {"g.pat", "ga.pat"}) {
    const Image img = read_gimp_pattern(dir.path() / name);
    ASSERT_EQ(img.width(), 2) << name;
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(img.at(0, 0, c), 5) << name;  // grey replicated, alpha dropped
      EXPECT_EQ(img.at(1, 0, c), 250) << name;
    }
  }
  const Image rgba = read_gimp_pattern(dir.path() / "rgba.pat");
  EXPECT_EQ(rgba.at(0, 0, 0), 0x0c);
  EXPECT_EQ(rgba.at(0, 0, 1), 0x0b);
  EXPECT_EQ(rgba.at(0, 0, 2), 0x0a);
}

TEST(GimpPattern, CorruptFilesAreErrorsNamingFileAndProblem) {
  TempDir dir;
  const std::string px(2 * 2 * 3, '\x40');
  struct Case {
    const char* file;
    std::string bytes;
    const char* problem;
  };
  const std::vector<Case> cases = {
      {"short.pat", std::string("GPAT", 4), "truncated header"},
      {"magic.pat", pat_bytes(2, 2, 3, px, "x", "GIMP"), "bad magic"},
      {"zero.pat", pat_bytes(0, 2, 3, px), "zero size"},
      {"absurd.pat", pat_bytes(100000, 100000, 3, px), "absurd size"},
      {"depth.pat", pat_bytes(2, 2, 5, px), "bytes per pixel 5"},
      {"depth0.pat", pat_bytes(2, 2, 0, px), "bytes per pixel 0"},
      {"version.pat", pat_bytes(2, 2, 3, px, "x", "GPAT", 2), "version 2"},
      {"hsmall.pat", pat_bytes(2, 2, 3, px, "x", "GPAT", 1, 20), "below the minimum 24"},
      {"hbig.pat", pat_bytes(2, 2, 3, px, "x", "GPAT", 1, 100000), "beyond the end of the file"},
      {"pixels.pat", pat_bytes(2, 2, 3, px.substr(0, 11)), "truncated pixels"},
  };
  for (const auto& c : cases) {
    write_file(dir.path() / c.file, c.bytes);
    const std::string msg = error_of([&] { read_gimp_pattern(dir.path() / c.file); });
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": " << msg;
    EXPECT_NE(msg.find(c.problem), std::string::npos) << c.file << ": " << msg;
  }
  const std::string missing = error_of([&] { read_gimp_pattern(dir.path() / "none.pat"); });
  EXPECT_NE(missing.find("none.pat"), std::string::npos) << missing;
  EXPECT_NE(missing.find("not found"), std::string::npos) << missing;
}

TEST(GimpPattern, DecodesFromMemoryAsTheFileReaderDoes) {
  const Image img = decode_gimp_pattern(pat_bytes(2, 1, 3, std::string{'\x01', '\x02', '\x03',
                                                                        '\x04', '\x05', '\x06'}),
                                        "mem.pat");
  ASSERT_EQ(img.width(), 2);
  ASSERT_EQ(img.height(), 1);
  EXPECT_EQ(img.at(0, 0, 0), 3);  // RGB -> BGR
  EXPECT_EQ(img.at(1, 0, 2), 4);
  const std::string msg = error_of([&] { decode_gimp_pattern(std::string("GPAT"), "mem.pat"); });
  EXPECT_NE(msg.find("GIMP pattern mem.pat: truncated header (4 bytes"), std::string::npos) << msg;
}

TEST(Photo, ReadsPngAsBgrAndGreyAsThreeEqualChannels) {
  TempDir dir;
  cv::Mat colour(3, 4, CV_8UC3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x)
      colour.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(10 * x),
                                             static_cast<std::uint8_t>(50 + y),
                                             static_cast<std::uint8_t>(200 - x - y));
  ASSERT_TRUE(cv::imwrite(dir / "c.png", colour));
  const Image c = read_photo(dir.path() / "c.png");
  ASSERT_EQ(c.width(), 4);
  ASSERT_EQ(c.height(), 3);
  ASSERT_EQ(c.channels(), 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(c.at(x, y, k), colour.at<cv::Vec3b>(y, x)[k]);

  cv::Mat grey(2, 2, CV_8UC1);
  grey.at<std::uint8_t>(0, 0) = 0;
  grey.at<std::uint8_t>(0, 1) = 80;
  grey.at<std::uint8_t>(1, 0) = 160;
  grey.at<std::uint8_t>(1, 1) = 255;
  ASSERT_TRUE(cv::imwrite(dir / "g.png", grey));
  const Image g = read_photo(dir.path() / "g.png");
  ASSERT_EQ(g.channels(), 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(g.at(x, y, k), grey.at<std::uint8_t>(y, x));

  // .pat goes to the pattern reader.
  write_file(dir.path() / "p.pat", pat_bytes(1, 1, 1, std::string(1, '\x21')));
  EXPECT_EQ(read_photo(dir.path() / "p.pat").at(0, 0, 1), 0x21);
}

TEST(Photo, UnreadableFilesAreErrorsNamingTheFile) {
  TempDir dir;
  write_file(dir.path() / "broken.png", "\x89PNG\r\n\x1a\n this is not a png");
  const std::string bad = error_of([&] { read_photo(dir.path() / "broken.png"); });
  EXPECT_NE(bad.find("broken.png"), std::string::npos) << bad;
  const std::string missing = error_of([&] { read_photo(dir.path() / "missing.jpg"); });
  EXPECT_NE(missing.find("missing.jpg"), std::string::npos) << missing;
  EXPECT_NE(missing.find("not found"), std::string::npos) << missing;
}

// ---------------------------------------------------------------------------------------------
// Texture: mip levels and sampling

TEST(Texture, MipLevelsAreBoxFilters) {
  // A 4x4 by hand: level 1 texel (i, j) = rounded mean of the 2x2 block, level 2 = mean of all.
  std::vector<std::array<int, 3>> px;
  for (int i = 0; i < 16; ++i) px.push_back({i * 16, 255 - i * 3, (i % 4) * 50 + (i / 4)});
  const Texture t(make_bgr(4, 4, px), "hand", "test");
  ASSERT_EQ(t.levels(), 3);
  EXPECT_EQ(t.level(1).width(), 2);
  EXPECT_EQ(t.level(1).height(), 2);
  EXPECT_EQ(t.level(2).width(), 1);
  for (int c = 0; c < 3; ++c) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) {
        int sum = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            sum += px[static_cast<std::size_t>((2 * j + dy) * 4 + 2 * i + dx)][c];
        EXPECT_EQ(t.level(1).at(i, j, c), (sum + 2) / 4) << i << "," << j << " c" << c;
      }
    }
    int sum = 0;
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) sum += t.level(1).at(i, j, c);
    EXPECT_EQ(t.level(2).at(0, 0, c), (sum + 2) / 4);
  }
  // Worked numbers for channel 0 (values 0, 16, ..., 240): block (0,0) = 0, 16, 64, 80.
  EXPECT_EQ(t.level(1).at(0, 0, 0), 40);
  EXPECT_EQ(t.level(1).at(1, 1, 0), (160 + 176 + 224 + 240 + 2) / 4);
}

TEST(Texture, NonSquareLevelsHalveDownToOneTexel) {
  const Texture t(Image(8, 2, 3, 7), "strip", "test");
  ASSERT_EQ(t.levels(), 4);
  EXPECT_EQ(t.level(1).width(), 4);
  EXPECT_EQ(t.level(1).height(), 1);
  EXPECT_EQ(t.level(2).width(), 2);
  EXPECT_EQ(t.level(3).width(), 1);
  EXPECT_EQ(t.level(3).height(), 1);
  EXPECT_EQ(t.level(3).at(0, 0, 2), 7);
  const Texture one(Image(1, 1, 3, 9), "one", "test");
  EXPECT_EQ(one.levels(), 1);
  EXPECT_EQ(sample(one, 123.4, -5.6, 50.0)[1], 9.0f);
}

TEST(Texture, RejectsImagesThatAreNotBgr) {
  EXPECT_THROW(Texture(Image(4, 4, 1), "grey", "test"), Error);
  EXPECT_THROW(Texture(Image(), "empty", "test"), Error);
}

TEST(Texture, SampleAtTexelCentresMidwayAndAcrossTheBorder) {
  std::vector<std::array<int, 3>> px;
  for (int i = 0; i < 16; ++i) px.push_back({i * 10, 200 - i * 7, (i * 37) % 256});
  const Image img = make_bgr(4, 4, px);
  const Texture t(img, "t", "test");
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) expect_texel(sample(t, x, y), img, x, y, "centre");
  // Midway between two texels: their average; between four: the average of four.
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(sample(t, 1.5, 2.0)[c], (img.at(1, 2, c) + img.at(2, 2, c)) / 2.0f);
    EXPECT_FLOAT_EQ(sample(t, 0.0, 0.5)[c], (img.at(0, 0, c) + img.at(0, 1, c)) / 2.0f);
    EXPECT_FLOAT_EQ(sample(t, 2.5, 0.5)[c], (img.at(2, 0, c) + img.at(3, 0, c) + img.at(2, 1, c) +
                                             img.at(3, 1, c)) / 4.0f);
    // Across the border: wraps to the opposite side.
    EXPECT_FLOAT_EQ(sample(t, 3.5, 1.0)[c], (img.at(3, 1, c) + img.at(0, 1, c)) / 2.0f);
    EXPECT_FLOAT_EQ(sample(t, -0.5, 1.0)[c], (img.at(3, 1, c) + img.at(0, 1, c)) / 2.0f);
    EXPECT_FLOAT_EQ(sample(t, 2.0, -0.5)[c], (img.at(2, 3, c) + img.at(2, 0, c)) / 2.0f);
  }
  // Whole periods away, negative or far: the same texel.
  expect_texel(sample(t, -1.0, 2.0), img, 3, 2, "u = -1");
  expect_texel(sample(t, 2.0, -4.0), img, 2, 0, "v = -4");
  expect_texel(sample(t, 4.0 * 100000 + 1, -4.0 * 3333 + 3), img, 1, 3, "far");
  // Footprints up to one texel read level 0 only.
  expect_texel(sample(t, 2.0, 1.0, 0.25), img, 2, 1, "footprint 0.25");
  expect_texel(sample(t, 2.0, 1.0, 1.0), img, 2, 1, "footprint 1");
  // Non-finite coordinates give a defined colour, not a crash.
  const auto nan = sample(t, std::nan(""), 1.0);
  EXPECT_TRUE(std::isfinite(nan[0]));
}

TEST(Texture, LargeFootprintReadsTheMipAverage) {
  // A 16x16 one-texel checkerboard of 0 and 255: level 1 is uniform (0+255+0+255+2)/4 = 128.
  Image board(16, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) board.at(x, y, c) = ((x + y) & 1) ? 255 : 0;
  const Texture t(board, "board", "test");
  ASSERT_EQ(t.levels(), 5);
  for (double footprint : {2.0, 4.0, 16.0, 1000.0}) {
    for (double u : {0.0, 0.3, 5.5, 7.25, -3.7}) {
      for (double v : {0.0, 1.5, 9.9}) {
        const auto s = sample(t, u, v, footprint);
        EXPECT_FLOAT_EQ(s[0], 128.0f) << "footprint " << footprint << " at " << u << "," << v;
        EXPECT_FLOAT_EQ(s[2], 128.0f);
      }
    }
  }
  // Between levels 0 and 1: linear in log2(footprint). At a black texel centre level 0 is 0.
  const double f = std::sqrt(2.0);  // lod 0.5
  EXPECT_NEAR(sample(t, 0.0, 0.0, f)[1], 64.0f, 0.1);
  EXPECT_NEAR(sample(t, 1.0, 0.0, f)[1], (255.0f + 128.0f) / 2, 0.1);
  EXPECT_NEAR(sample(t, 0.0, 0.0, 1.5)[1], 128.0 * std::log2(1.5), 0.1);
}

TEST(Texture, SampleIsContinuousAcrossTheWrap) {
  const Texture t(procedural_texture("gravel", 64, 3), "gravel", "test");
  // Just inside and just outside the border differ as little as two neighbours inside.
  for (double v : {3.0, 17.5, 40.2}) {
    const auto a = sample(t, 63.4999, v), b = sample(t, 63.5001, v), c = sample(t, -0.5, v);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a[k], b[k], 0.2);
      EXPECT_NEAR(b[k], c[k], 0.2);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Procedural families

TEST(Procedural, DeterministicPerFamilyAndSeed) {
  const auto families = procedural_families();
  ASSERT_GE(families.size(), 20u);
  std::set<std::uint64_t> distinct;
  for (const auto& f : families) {
    const Image a = procedural_texture(f, 64, 7);
    const Image b = procedural_texture(f, 64, 7);
    const Image c = procedural_texture(f, 64, 8);
    ASSERT_EQ(a.width(), 64) << f;
    ASSERT_EQ(a.height(), 64) << f;
    ASSERT_EQ(a.channels(), 3) << f;
    EXPECT_EQ(fnv1a(a), fnv1a(b)) << f << ": same seed, different bytes";
    EXPECT_NE(fnv1a(a), fnv1a(c)) << f << ": different seeds, same bytes";
    distinct.insert(fnv1a(a));
  }
  EXPECT_EQ(distinct.size(), families.size()) << "two families gave the same texture";
}

TEST(Procedural, KnownBytesOnEveryPlatform) {
  // FNV-1a of each family's 64x64 tile for seed 1, as produced on x86-64 and (checked by hand
  // under qemu) aarch64 and armhf: the generators use integer arithmetic only, so the bytes do
  // not depend on the compiler, FMA contraction or the word size. A deliberate change to a
  // generator changes its line here (the failure prints the new value).
  const std::vector<std::pair<std::string, std::uint64_t>> known = {
      {"grass", 0xbb26eb38f296ef16ull},
      {"gravel", 0x3031b9cc421e0999ull},
      {"brick", 0x27f72e2fe72120e1ull},
      {"leaves", 0x57110dae3500379full},
      {"bark", 0x5e8bb862fe8fc796ull},
      {"rock", 0x1da0ca747eec96c4ull},
      {"stone", 0x29f20750a4b47d41ull},
      {"ground", 0x09526e7c4380d377ull},
      {"granite", 0x42dc235d39082670ull},
      {"slate", 0x3549768aaf7b4247ull},
      {"cracked", 0x5e44baa081a6260cull},
      {"marble", 0x7409796bd2d52779ull},
      {"terra", 0xfe0460776adb41ecull},
      {"asphalt", 0x053640bce05c4ebaull},
      {"soil", 0x214063156e374120ull},
      {"water", 0x1c74c4049d5986ccull},
      {"wood", 0x54f8c2cfa58f4aa4ull},
      {"walnut", 0xb0aa1ddcbffebde5ull},
      {"pine", 0xce016bc518d8f865ull},
      {"parquet", 0xaca0c39ede1ce39full},
      {"cork", 0x377339995d79856aull},
      {"fabric", 0x8e31b280a881a5d7ull},
      {"leather", 0xcd4e254013ebf78full},
      {"paper", 0xa9c976be43df0bf0ull},
      {"metal", 0xeecd96ee6d975d0full},
      {"carpet", 0x2d27e3325812d39cull},
      {"tiles", 0xe334f8b28fbd7d44ull},
  };
  EXPECT_EQ(known.size(), procedural_families().size()) << "a family without a known answer";
  for (const auto& [family, hash] : known) {
    EXPECT_EQ(fnv1a(procedural_texture(family, 64, 1)), hash)
        << family << ": got 0x" << std::hex << fnv1a(procedural_texture(family, 64, 1));
  }
}

TEST(Procedural, AnySizeFromSixteen) {
  for (int size : {16, 100, 257}) {
    for (const auto& f : procedural_families()) {
      const Image img = procedural_texture(f, size, 1);
      EXPECT_EQ(img.width(), size) << f;
      EXPECT_EQ(img.height(), size) << f;
    }
  }
  EXPECT_THROW(procedural_texture("grass", 15, 1), Error);
  EXPECT_THROW(procedural_texture("grass", 100000, 1), Error);
  const std::string msg = error_of([] { procedural_texture("lava", 64, 1); });
  EXPECT_NE(msg.find("lava"), std::string::npos) << msg;
  EXPECT_NE(msg.find("grass"), std::string::npos) << msg;  // lists the known families
}

TEST(Procedural, FastFindsCornersOnEveryFamily) {
  // At about one texel per pixel the renderer's frames must give FAST corners to track: on a
  // 256x256 tile, and on the library's 512x512 tiles (per 256x256 of area).
  constexpr std::size_t kMinCornersPer256Squared = 200;
  for (int size : {256, 512}) {
    auto fast = make_fast(Backend::scalar);
    fast->configure({size, size}, FastParams{});
    const std::size_t min_corners = kMinCornersPer256Squared * (size / 256) * (size / 256);
    std::size_t worst = SIZE_MAX;
    std::string worst_family;
    for (const auto& f : procedural_families()) {
      const Image grey = grey_of(procedural_texture(f, size, 1));
      const std::size_t n = fast->run(grey.view()).size();
      EXPECT_GE(n, min_corners) << f << " at " << size << "x" << size;
      if (n < worst) {
        worst = n;
        worst_family = f;
      }
    }
    std::printf("fewest FAST corners (threshold 20, nonmax) on a %dx%d tile: %zu (%s)\n", size,
                size, worst, worst_family.c_str());
  }
}

// Simple appearance statistics: mean B, G, R; grey contrast; horizontal and vertical detail
// (differences to the next pixel, wrapping around: the textures tile). Any width and height.
std::array<double, 6> appearance(const Image& bgr) {
  const Image g = grey_of(bgr);
  const int w = bgr.width(), h = bgr.height();
  double mean[3] = {0, 0, 0}, gm = 0, gv = 0, dx = 0, dy = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) mean[c] += bgr.at(x, y, c);
      gm += g.at(x, y);
      gv += static_cast<double>(g.at(x, y)) * g.at(x, y);
      dx += std::abs(g.at(x, y) - g.at((x + 1) % w, y));
      dy += std::abs(g.at(x, y) - g.at(x, (y + 1) % h));
    }
  }
  const double count = static_cast<double>(w) * h;
  gm /= count;
  return {mean[0] / count, mean[1] / count, mean[2] / count, std::sqrt(gv / count - gm * gm),
          dx / count, dy / count};
}

TEST(Procedural, FamiliesDifferInColourOrStructure) {
  const auto families = procedural_families();
  std::vector<std::array<double, 6>> stats;
  for (const auto& f : families) stats.push_back(appearance(procedural_texture(f, 128, 1)));
  double closest = 1e9;
  std::string pair;
  for (std::size_t i = 0; i < families.size(); ++i) {
    for (std::size_t j = i + 1; j < families.size(); ++j) {
      double d = 0;
      for (int k = 0; k < 6; ++k) d += std::abs(stats[i][k] - stats[j][k]);
      EXPECT_GT(d, 12.0) << families[i] << " and " << families[j] << " look alike";
      if (d < closest) {
        closest = d;
        pair = families[i] + " / " + families[j];
      }
    }
  }
  std::printf("closest pair of families (L1 over mean BGR, contrast, detail): %.1f (%s)\n",
              closest, pair.c_str());
}

TEST(Procedural, TilesSeamlessly) {
  // The step from the last column to the first (and the last row to the first) is no larger
  // than the steps between neighbouring columns (rows) inside the tile: no seam. (Compared with
  // the largest inner step, as the seam may lie on a mortar or grout line like any other.)
  for (const auto& f : procedural_families()) {
    const Image g = grey_of(procedural_texture(f, 128, 2));
    const int n = g.width();
    auto column_step = [&](int x0, int x1) {
      double s = 0;
      for (int y = 0; y < n; ++y) s += std::abs(g.at(x0, y) - g.at(x1, y));
      return s / n;
    };
    auto row_step = [&](int y0, int y1) {
      double s = 0;
      for (int x = 0; x < n; ++x) s += std::abs(g.at(x, y0) - g.at(x, y1));
      return s / n;
    };
    double inner_x = 0, inner_y = 0;
    for (int i = 0; i + 1 < n; ++i) {
      inner_x = std::max(inner_x, column_step(i, i + 1));
      inner_y = std::max(inner_y, row_step(i, i + 1));
    }
    EXPECT_LE(column_step(n - 1, 0), 1.1 * inner_x + 2.0) << f;
    EXPECT_LE(row_step(n - 1, 0), 1.1 * inner_y + 2.0) << f;
  }
}

// ---------------------------------------------------------------------------------------------
// Catalogue and library

TEST(Catalogue, NamesFamiliesAndPhotos) {
  const auto& cat = texture_catalogue();
  ASSERT_GE(cat.size(), 20u);
  const auto families = procedural_families();
  std::set<std::string> names;
  for (const auto& e : cat) {
    EXPECT_TRUE(names.insert(e.name).second) << "duplicate " << e.name;
    EXPECT_NE(std::find(families.begin(), families.end(), e.procedural), families.end())
        << e.name << ": unknown family " << e.procedural;
    EXPECT_TRUE(e.photo.empty() || e.photo.rfind("skimage/", 0) == 0 ||
                e.photo.rfind("gimp/", 0) == 0)
        << e.name << ": " << e.photo;
    EXPECT_FALSE(e.description.empty()) << e.name;
    EXPECT_EQ(&catalogue_entry(e.name), &e);
  }
  for (const char* n : {"grass", "gravel", "brick", "wood", "metal", "tiles", "carpet", "leaves"})
    EXPECT_TRUE(names.count(n)) << n;
  const std::string msg = error_of([] { catalogue_entry("moon"); });
  EXPECT_NE(msg.find("moon"), std::string::npos) << msg;
  EXPECT_NE(msg.find("gravel"), std::string::npos) << msg;
}

TEST(Catalogue, FetchScriptCopiesEveryPhoto) {
  const fs::path script = fs::path(__FILE__).parent_path().parent_path() / "scripts" /
                          "fetch-textures.sh";
  if (!fs::exists(script)) GTEST_SKIP() << "no " << script << " (tests built outside the tree)";
  const std::string text = test::read_text(script);
  for (const auto& e : texture_catalogue()) {
    if (e.photo.empty()) continue;
    const std::string file = e.photo.substr(e.photo.find('/') + 1);
    EXPECT_NE(text.find(" " + file), std::string::npos)
        << e.photo << " is not copied by scripts/fetch-textures.sh";
  }
}

TextureSearch folder_search(const fs::path& folder) {
  TextureSearch s;
  s.folders = {folder};
  s.procedural_size = 64;
  return s;
}

TEST(Library, FallsBackToProceduralAndSaysWhy) {
  TempDir dir;
  TextureLibrary lib(folder_search(dir.path()));
  const Texture& grass = lib.get("grass");
  EXPECT_EQ(grass.name(), "grass");
  EXPECT_EQ(grass.width(), 64);
  EXPECT_EQ(grass.source().rfind("procedural:grass (", 0), 0u) << grass.source();
  EXPECT_NE(grass.source().find("skimage/grass.png not found"), std::string::npos)
      << grass.source();
  EXPECT_EQ(fnv1a(grass.level(0)), fnv1a(lib.get("grass").level(0)));
  EXPECT_EQ(&grass, &lib.get("grass")) << "loaded once, cached";
  const Texture& metal = lib.get("metal");
  EXPECT_NE(metal.source().find("no photo"), std::string::npos) << metal.source();
  const auto sources = lib.sources();
  ASSERT_EQ(sources.size(), 2u);
  EXPECT_EQ(sources.at("grass"), grass.source());
  EXPECT_THROW(lib.get("moon"), Error);
}

TEST(Library, ProceduralOnlyIgnoresPhotos) {
  TempDir dir;
  write_file(dir.path() / "skimage" / "grass.png", "not even read");
  TextureSearch s = folder_search(dir.path());
  s.procedural_only = true;
  TextureLibrary lib(s, 5);
  EXPECT_EQ(lib.get("grass").source(), "procedural:grass");
  EXPECT_EQ(lib.get("burlap").source(), "procedural:fabric");
  // Deterministic for the library's seed; different seeds differ.
  TextureLibrary again(s, 5), other(s, 6);
  EXPECT_EQ(fnv1a(lib.get("grass").level(0)), fnv1a(again.get("grass").level(0)));
  EXPECT_NE(fnv1a(lib.get("grass").level(0)), fnv1a(other.get("grass").level(0)));
}

TEST(Library, UsesThePhotoWhenPresent) {
  TempDir dir;
  cv::Mat photo(24, 32, CV_8UC3);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x)
      photo.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(x * 8),
                                            static_cast<std::uint8_t>(y * 10), 77);
  fs::create_directories(dir.path() / "skimage");
  ASSERT_TRUE(cv::imwrite((dir.path() / "skimage" / "grass.png").string(), photo));
  TempDir later;  // a second folder later in the search order loses
  TextureSearch s = folder_search(dir.path());
  s.folders.insert(s.folders.begin(), later.path());
  TextureLibrary lib(s);
  const Texture& t = lib.get("grass");
  EXPECT_EQ(t.source(), "photo:" + (dir.path() / "skimage" / "grass.png").string());
  ASSERT_EQ(t.width(), 32);
  ASSERT_EQ(t.height(), 24);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(t.level(0).at(5, 7, k), photo.at<cv::Vec3b>(7, 5)[k]);
}

TEST(Library, PackageFoldersMapThePrefix) {
  TempDir dir;
  write_file(dir.path() / "patterns" / "Wood" / "wood1.pat",
             pat_bytes(2, 2, 1, std::string{'\x01', '\x02', '\x03', '\x04'}));
  TextureSearch s = folder_search(dir.path() / "empty");
  s.package_folders.push_back({"gimp/", dir.path() / "patterns"});
  TextureLibrary lib(s);
  EXPECT_EQ(lib.get("wood").source(),
            "photo:" + (dir.path() / "patterns" / "Wood" / "wood1.pat").string());
  EXPECT_EQ(lib.get("wood").level(0).at(1, 1, 0), 4);
  // The prefix only maps its own photos.
  EXPECT_EQ(lib.get("grass").source().rfind("procedural:", 0), 0u);
}

TEST(Library, CorruptPhotoIsAnErrorNotAFallback) {
  TempDir dir;
  write_file(dir.path() / "skimage" / "gravel.png", "garbage, not a PNG");
  write_file(dir.path() / "gimp" / "Wood" / "bark.pat", "GPAT but far too short");
  TextureLibrary lib(folder_search(dir.path()));
  const std::string png = error_of([&] { lib.get("gravel"); });
  EXPECT_NE(png.find("gravel.png"), std::string::npos) << png;
  const std::string pat = error_of([&] { lib.get("bark"); });
  EXPECT_NE(pat.find("bark.pat"), std::string::npos) << pat;
  EXPECT_NE(pat.find("truncated"), std::string::npos) << pat;
}

TEST(Library, RejectsABadProceduralSize) {
  TextureSearch s;
  s.procedural_size = 4;
  EXPECT_THROW(TextureLibrary lib(s), Error);
}

TEST(Library, DefaultSearchHonoursTheEnvironment) {
  const char* old = std::getenv("LANDSIGHT_TEXTURES");
  const std::string saved = old ? old : "";
  ::setenv("LANDSIGHT_TEXTURES", "/nonexistent/a:/nonexistent/b", 1);
  const TextureSearch s = default_texture_search();
  if (old) ::setenv("LANDSIGHT_TEXTURES", saved.c_str(), 1);
  else ::unsetenv("LANDSIGHT_TEXTURES");
  ASSERT_GE(s.folders.size(), 3u);
  EXPECT_EQ(s.folders[0], fs::path("/nonexistent/a"));
  EXPECT_EQ(s.folders[1], fs::path("/nonexistent/b"));
  EXPECT_EQ(s.folders[2].filename(), "textures");  // the source tree's folder
  EXPECT_FALSE(s.procedural_only);
  for (const auto& pf : s.package_folders) EXPECT_TRUE(fs::is_directory(pf.folder));
}

TEST(Library, RealPhotosLoadWhenFetched) {
  // The photographs scripts/fetch-textures.sh copies (or the installed packages' own files).
  TextureLibrary lib;
  int found = 0;
  std::string missing;
  for (const auto& e : texture_catalogue()) {
    if (e.photo.empty()) continue;
    const Texture& t = lib.get(e.name);
    if (t.source().rfind("photo:", 0) != 0) {
      missing += " " + e.photo;
      continue;
    }
    ++found;
    EXPECT_GE(t.width(), 24) << e.name;
    EXPECT_GE(t.height(), 24) << e.name;
    EXPECT_LE(t.width(), 4096) << e.name;
    EXPECT_LE(t.height(), 4096) << e.name;
    const auto st = appearance(t.level(0));
    EXPECT_GT(st[3], 4.0) << e.name << ": no contrast";
    std::printf("  %-8s %4dx%-4d %s\n", e.name.c_str(), t.width(), t.height(), t.source().c_str());
  }
  if (found == 0) {
    GTEST_SKIP() << "no texture photographs found (run scripts/fetch-textures.sh)";
  }
  if (!missing.empty()) std::printf("photographs not found:%s\n", missing.c_str());
}

}  // namespace
}  // namespace landsight::synth
