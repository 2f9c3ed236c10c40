// Roughness-map output: PNG at the input's size, light where the map is high and dark where it
// is low, blending, the CSV's rows, and no partial file on error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.h"
#include "io/segment_map.h"
#include "landsight/error.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

class SegmentMapOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("landsight_segment_map_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // 101x77 image, window 21, stride 4: 15 rows x 21 cols. The map rises from left (0) to right
  // (1), except for a high block in the top-left corner.
  io::SegmentMapGeometry geometry() const {
    io::SegmentMapGeometry g;
    g.image = {101, 77};
    g.window = 21;
    g.stride = 4;
    g.grid = {(77 - 21) / 4 + 1, (101 - 21) / 4 + 1};
    return g;
  }
  std::vector<float> ramp(const io::SegmentMapGeometry& g) const {
    std::vector<float> map;
    for (int i = 0; i < g.grid.rows; ++i)
      for (int j = 0; j < g.grid.cols; ++j)
        map.push_back(i < 3 && j < 3 ? 1.0f : static_cast<float>(j) / float(g.grid.cols - 1));
    return map;
  }
  static double lightness(const cv::Vec3b& bgr) {
    return 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2];
  }
  std::vector<fs::path> files() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename());
    return out;
  }

  fs::path dir_;
};

TEST_F(SegmentMapOutput, ColourScaleIsMonotonicDarkToLight) {
  double previous = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const double l = lightness(io::segment_colour(i / 100.0));
    EXPECT_GT(l, previous) << "t = " << i / 100.0;
    previous = l;
  }
  EXPECT_LT(lightness(io::segment_colour(0.0)), 10.0);
  EXPECT_GT(lightness(io::segment_colour(1.0)), 220.0);
}

TEST_F(SegmentMapOutput, PngHasInputSizeLightWhereHigh) {
  const io::SegmentMapGeometry g = geometry();
  const std::vector<float> map = ramp(g);
  const cv::Mat rendered = io::render_segment_map(map, g, {});  // range: the map's min/max
  const fs::path png = dir_ / "map.png";
  io::write_png_atomic(png, rendered);
  const cv::Mat read = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(read.cols, 101);
  EXPECT_EQ(read.rows, 77);
  // Bottom-left (low) dark, bottom-right (high) light, top-left block (high) light.
  EXPECT_LT(lightness(read.at<cv::Vec3b>(70, 3)), 20.0);
  EXPECT_GT(lightness(read.at<cv::Vec3b>(70, 97)), 200.0);
  EXPECT_GT(lightness(read.at<cv::Vec3b>(5, 5)), 200.0);
  // Lightness rises left to right along a bottom row.
  EXPECT_LT(lightness(read.at<cv::Vec3b>(60, 30)), lightness(read.at<cv::Vec3b>(60, 60)));
  // Painting: window (i, j) owns the stride x stride block around its centre.
  const int cx = 10 * g.stride + (g.window - 1) / 2, cy = 10 * g.stride + (g.window - 1) / 2;
  EXPECT_EQ(read.at<cv::Vec3b>(cy, cx),
            io::segment_colour(map[static_cast<std::size_t>(10 * g.grid.cols + 10)]));
  EXPECT_EQ(files(), std::vector<fs::path>{"map.png"});  // no temporary left over
}

TEST_F(SegmentMapOutput, FixedRangeClampsAndBlendsOverInput) {
  const io::SegmentMapGeometry g = geometry();
  const std::vector<float> map = ramp(g);
  io::SegmentMapRender render;
  render.low = 0.0;
  render.high = 0.5;  // e.g. [0, 2 * threshold] with threshold 0.25
  const cv::Mat clamped = io::render_segment_map(map, g, render);
  EXPECT_EQ(clamped.at<cv::Vec3b>(70, 97), io::segment_colour(1.0));
  EXPECT_EQ(clamped.at<cv::Vec3b>(70, 70), io::segment_colour(1.0));  // value ~0.7 > 0.5

  const cv::Mat grey(77, 101, CV_8UC1, cv::Scalar(200));
  render.alpha = 0.5;
  const cv::Mat blended = io::render_segment_map(map, g, render, grey);
  const cv::Vec3b dark = io::segment_colour(0.0);
  const cv::Vec3b b = blended.at<cv::Vec3b>(70, 3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(b[k], 0.5 * dark[k] + 100.0, 1.0);
  EXPECT_THROW(io::render_segment_map(map, g, render), Error);  // alpha < 1 with no image
  render.alpha = 1.5;
  EXPECT_THROW(io::render_segment_map(map, g, render, grey), Error);
}

TEST_F(SegmentMapOutput, CsvHasOneRowPerWindow) {
  const io::SegmentMapGeometry g = geometry();
  const std::vector<float> map = ramp(g);
  const fs::path csv = dir_ / "map.csv";
  io::write_segment_map_csv(csv, map, g);
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "row,col,x,y,eps_hat");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), map.size());
  EXPECT_EQ(rows[0], "0,0,10.0,10.0,1");
  // Row 4, col 5: centre (5 * 4 + 10, 4 * 4 + 10), value 5 / 20.
  EXPECT_EQ(rows[static_cast<std::size_t>(4 * g.grid.cols + 5)], "4,5,30.0,26.0,0.25");
  std::istringstream last(rows.back());
  int r = -1, c = -1;
  char comma = 0;
  last >> r >> comma >> c;
  EXPECT_EQ(r, g.grid.rows - 1);
  EXPECT_EQ(c, g.grid.cols - 1);
}

TEST_F(SegmentMapOutput, NoPartialFileOnError) {
  const io::SegmentMapGeometry g = geometry();
  const std::vector<float> map = ramp(g);
  const cv::Mat rendered = io::render_segment_map(map, g, {});
  EXPECT_THROW(io::write_png_atomic(dir_ / "missing" / "map.png", rendered), Error);
  EXPECT_THROW(io::write_segment_map_csv(dir_ / "missing" / "map.csv", map, g), Error);
  // Wrong map size / inconsistent grid: nothing written.
  std::vector<float> short_map(map.begin(), map.end() - 1);
  EXPECT_THROW(io::write_segment_map_csv(dir_ / "map.csv", short_map, g), Error);
  io::SegmentMapGeometry bad = g;
  bad.stride = 5;
  try {
    io::write_segment_map_csv(dir_ / "map.csv", map, bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("stride 5"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(files().empty());
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

}  // namespace
}  // namespace landsight
