// Tests of the appearance commands of `landsight` (train, predict, segment, run, model) and of
// raw UYVY input: agreement of an imported on-board model with the on-board formula, model file
// round trips and corruption, and bad input (one error line, exit 1, no output file).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/raw_frame.h"
#include "cli_runner.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

using test::TempDir;
using test::CliResult;
using test::read_text;
using test::run_cli;
using test::write_text;

// Exit 1, one line "landsight: error: ..." containing `needle`, `output` absent, no temporary.
void expect_clean_failure(const CliResult& r, const std::string& needle, const TempDir& dir,
                          const std::string& output = "") {
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("landsight: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
  if (!output.empty()) {
    EXPECT_FALSE(fs::exists(dir.path() / output)) << output;
  }
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

std::vector<double> read_numbers(const fs::path& p) {
  std::vector<double> v;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) {
      v.push_back(std::stod(line));
    }
  return v;
}

// A UYVY frame made from real frames: B, G, R = ris-downward frames 600, 607, 614 (real texture
// with real chroma), converted with bgr_to_uyvy. Empty when the data is absent.
Image ris_uyvy_frame() {
  const std::string dir = test::shared_data("ris-downward/frames");
  if (dir.empty()) return {};
  std::vector<cv::Mat> planes;
  for (int n : {600, 607, 614}) {
    char name[32];
    std::snprintf(name, sizeof name, "/%05d.png", n);
    planes.push_back(cv::imread(dir + name, cv::IMREAD_GRAYSCALE));
    if (planes.back().empty()) return {};
  }
  cv::Mat bgr;
  cv::merge(planes, bgr);
  const ImageView v{bgr.data, bgr.cols, bgr.rows, 3, static_cast<std::ptrdiff_t>(bgr.step[0])};
  return io::bgr_to_uyvy(v);
}

// The on-board formula, computed independently: nearest texton (squared distance in double,
// ties to the lowest index) of the patch at every position, histogram / positions,
// intercept + sum w_k h_k.
double onboard_roughness(const Image& uyvy, const std::vector<double>& dict, const std::vector<double>& map,
                         int textons, int patch) {
  const int length = patch * patch * 2;
  std::vector<double> hist(static_cast<std::size_t>(textons), 0.0);
  long positions = 0;
  for (int y = 0; y + patch <= uyvy.height(); ++y) {
    for (int x = 0; x + patch <= uyvy.width(); ++x) {
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (int t = 0; t < textons; ++t) {
        double d = 0;
        const double* tex = dict.data() + static_cast<std::size_t>(t) * length;
        for (int r = 0; r < patch; ++r) {
          const std::uint8_t* row = uyvy.row(y + r) + static_cast<std::ptrdiff_t>(x) * 2;
          for (int i = 0; i < patch * 2; ++i) {
            const double diff = row[i] - tex[r * patch * 2 + i];
            d += diff * diff;
          }
        }
        if (d < best_d) {
          best_d = d;
          best = t;
        }
      }
      hist[static_cast<std::size_t>(best)] += 1;
      ++positions;
    }
  }
  double value = map[0];
  for (int k = 0; k < textons; ++k) value += map[static_cast<std::size_t>(k) + 1] * hist[static_cast<std::size_t>(k)] / positions;
  return value;
}

TEST(CliAppearance, HelpForEveryNewCommand) {
  TempDir dir;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"train", "--help"}, {"predict", "--help"}, {"segment", "--help"}, {"run", "--help"},
           {"model", "--help"}, {"model", "import-paparazzi", "--help"}, {"model", "export-paparazzi", "--help"},
           {"model", "info", "--help"}}) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.code, 0) << args.front() << ": " << r.err;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
  const CliResult run_help = run_cli({"run", "--help"}, dir);
  EXPECT_NE(run_help.out.find("frame,phase,flow_valid,eps_star,threshold,eps_hat,entropy,obstacle,samples,"
                              "landing_x,landing_y,grid_cell,move_x,move_y"),
            std::string::npos);
}

TEST(CliAppearance, ImportedOnBoardModelPredictsTheOnBoardFormula) {
  const std::string pp = test::shared_data("paparazzi-ssl");
  const Image uyvy = ris_uyvy_frame();
  if (pp.empty() || uyvy.width() == 0) GTEST_SKIP() << "shared data (paparazzi-ssl, ris-downward) absent";
  TempDir dir;
  const std::string dict = pp + "/Dictionary_00000.dat", map = pp + "/LinearMap_00000.dat";
  CliResult r = run_cli({"model", "import-paparazzi", "--dictionary", dict, "--linear-map", map, "-o", dir / "pp.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  io::write_uyvy_frame(dir / "frame.uyvy", uyvy.view());
  const std::string size = std::to_string(uyvy.width()) + "x" + std::to_string(uyvy.height());
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "pp.lsm", "--patches", "all", "--json", "--size", size}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const double expected = onboard_roughness(uyvy, read_numbers(dict), read_numbers(map), 30, 6);
  const double got = j.at("eps_hat").get<double>();
  const double rel = std::abs(got - expected) / std::max(1e-12, std::abs(expected));
  std::cout << "on-board formula " << expected << ", landsight " << got << ", relative difference " << rel << "\n";
  EXPECT_LE(rel, 1e-6);
  EXPECT_EQ(j.at("entropy").get<double>(), 0.0);  // no classifier in an on-board model
  EXPECT_TRUE(j.at("obstacle").is_null());         // and no threshold
  EXPECT_TRUE(j.at("novelty").is_null());          // nor training histograms
  EXPECT_EQ(j.at("histogram").size(), 30u);
  EXPECT_EQ(j.at("patches").get<long>(), static_cast<long>(uyvy.width() - 5) * (uyvy.height() - 5));

  // With a grid: 9 cells and a landing choice.
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "pp.lsm", "--grid", "3x3", "--json", "--size", size,
               "--threshold", "3000", "--height", "2"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json g = nlohmann::json::parse(r.out);
  ASSERT_EQ(g.at("cells").size(), 9u);
  EXPECT_TRUE(g.at("landing").contains("move_x_m"));
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& c : g.at("cells")) lowest = std::min(lowest, c.at("eps_hat").get<double>());
  EXPECT_EQ(g.at("landing").at("eps_hat").get<double>(), lowest);

  // info, export, re-import: the same numbers.
  r = run_cli({"model", "info", dir / "pp.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("textons: 30"), std::string::npos) << r.out;
  r = run_cli({"model", "export-paparazzi", dir / "pp.lsm", "-o", dir / "exported"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // The import keeps the nearest float of each dictionary entry (what the on-board code holds).
  // The import keeps the nearest float of each entry (what the on-board code holds): compared
  // as floats, the exported file holds exactly the original values.
  const auto floats = [](std::vector<double> v) {
    std::vector<float> f(v.begin(), v.end());
    return f;
  };
  EXPECT_EQ(floats(read_numbers(dir / "exported/Dictionary_00000.dat")), floats(read_numbers(dict)));
  EXPECT_EQ(read_numbers(dir / "exported/LinearMap_00000.dat"), read_numbers(map));
  r = run_cli({"model", "import-paparazzi", "--dictionary", dir / "exported/Dictionary_00000.dat", "--linear-map",
               dir / "exported/LinearMap_00000.dat", "-o", dir / "again.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli({"model", "export-paparazzi", dir / "again.lsm", "-o", dir / "exported2"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_text(dir / "exported2/Dictionary_00000.dat"), read_text(dir / "exported/Dictionary_00000.dat"));
  EXPECT_EQ(read_text(dir / "exported2/LinearMap_00000.dat"), read_text(dir / "exported/LinearMap_00000.dat"));

  // Corrupt model files: truncated, one flipped byte.
  const std::string bytes = read_text(dir / "pp.lsm");
  write_text(dir / "short.lsm", bytes.substr(0, bytes.size() - 9));
  std::string flipped = bytes;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x10);
  write_text(dir / "flipped.lsm", flipped);
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "short.lsm", "--size", size}, dir);
  expect_clean_failure(r, "truncated", dir);
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "flipped.lsm", "--size", size}, dir);
  expect_clean_failure(r, "checksum", dir);

  // Raw frame with a wrong --size, and without one.
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "pp.lsm", "--size", "320x200"}, dir);
  expect_clean_failure(r, "320x200", dir);
  EXPECT_NE(r.err.find("frame.uyvy"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::to_string(uyvy.width() * uyvy.height() * 2)), std::string::npos) << r.err;
  r = run_cli({"predict", dir / "frame.uyvy", "--model", dir / "pp.lsm"}, dir);
  expect_clean_failure(r, "--size", dir);
}

TEST(CliAppearance, RawUyvyFramesFeedTheFlow) {
  TempDir dir;
  fs::create_directories(dir.path() / "raw");
  for (int i = 0; i < 3; ++i) {
    const Image grey = test::textured_image(96, 64, 7);
    cv::Mat m(grey.height(), grey.width(), CV_8UC1, const_cast<std::uint8_t*>(grey.data()));
    cv::Mat shifted;
    const cv::Mat t = (cv::Mat_<double>(2, 3) << 1, 0, i, 0, 1, 0);
    cv::warpAffine(m, shifted, t, m.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    cv::Mat bgr;
    cv::cvtColor(shifted, bgr, cv::COLOR_GRAY2BGR);
    const ImageView v{bgr.data, bgr.cols, bgr.rows, 3, static_cast<std::ptrdiff_t>(bgr.step[0])};
    char name[32];
    std::snprintf(name, sizeof name, "raw/%05d.bin", i);
    io::write_uyvy_frame(dir / name, io::bgr_to_uyvy(v).view());
  }
  CliResult r = run_cli({"flow", dir / "raw", "--pixel-format", "uyvy", "--size", "96x64", "--set", "lk.window=11"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 3);  // header + 2 pairs
  r = run_cli({"flow", dir / "raw", "--pixel-format", "uyvy", "--size", "64x64", "-o", dir / "out.csv"}, dir);
  expect_clean_failure(r, "64x64", dir, "out.csv");
  r = run_cli({"flow", dir / "raw", "--pixel-format", "uyvy", "-o", dir / "out.csv"}, dir);
  expect_clean_failure(r, "--size", dir, "out.csv");
}

// A sample flight, its median eps* (from `flow`) as the fixed threshold so both classes have
// samples, then train -> predict, segment, run.
TEST(CliAppearance, TrainPredictSegmentRunOnTheSampleFlight) {
  TempDir dir;
  CliResult r = run_cli({"sample", dir / "flight", "--frames", "80"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli({"flow", dir / "flight/frames"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<double> eps;
  {
    std::istringstream in(r.out);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) cells.push_back(c);
      if (cells.size() == 10 && cells[9] == "1") eps.push_back(std::stod(cells[7]));
    }
  }
  ASSERT_GT(eps.size(), 40u);
  std::nth_element(eps.begin(), eps.begin() + static_cast<long>(eps.size() / 2), eps.end());
  const std::string median = std::to_string(eps[eps.size() / 2]);
  const std::vector<std::string> sets = {"--set", "ssl.dictionary_frames=10", "--set", "ssl.min_samples=20",
                                         "--set", "ssl.fixed_threshold=" + median, "--set", "ssl.min_threshold=0"};
  std::vector<std::string> train = {"train", dir / "flight/frames", "-o", dir / "model.lsm"};
  train.insert(train.end(), sets.begin(), sets.end());
  r = run_cli(train, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("classifier yes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("NRMSE"), std::string::npos) << r.err;
  ASSERT_TRUE(fs::exists(dir.path() / "model.lsm"));

  const std::string image = dir / "flight/frames/00070.png";
  r = run_cli({"predict", image, "--model", dir / "model.lsm", "--json", "--grid", "3x3"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"eps_hat", "entropy", "obstacle", "histogram", "cells", "landing"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j.at("obstacle").is_boolean());
  EXPECT_GE(j.at("entropy").get<double>(), 0.0);
  EXPECT_LE(j.at("entropy").get<double>(), 1.0);
  // A frame of the training flight: familiar (novelty well under the fallback's 1.2), cells too.
  ASSERT_TRUE(j.at("novelty").is_number());
  EXPECT_GE(j.at("novelty").get<double>(), 0.0);
  EXPECT_LT(j.at("novelty").get<double>(), 1.2);
  for (const auto& c : j.at("cells")) EXPECT_TRUE(c.at("novelty").is_number());
  r = run_cli({"predict", image, "--model", dir / "model.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("eps_hat"), std::string::npos);
  EXPECT_NE(r.out.find("novelty "), std::string::npos) << r.out;

  EXPECT_EQ(j.at("ground_scale").get<double>(), 1.0);  // no --height

  // Trained with the flight log, the model knows the height it learnt at; judged from far
  // higher, the image is enlarged (by at most 4), unless the preset's ssl.ground_scale is off.
  std::vector<std::string> train_log = {"train", dir / "flight/frames", "--log", dir / "flight/log.csv", "-o",
                                        dir / "model_h.lsm"};
  train_log.insert(train_log.end(), sets.begin(), sets.end());
  r = run_cli(train_log, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli({"model", "info", dir / "model_h.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reference height: "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("reference height: none"), std::string::npos) << r.out;
  r = run_cli({"predict", image, "--model", dir / "model_h.lsm", "--json", "--height", "1000"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("ground_scale").get<double>(), 4.0);
  r = run_cli({"predict", image, "--model", dir / "model_h.lsm", "--height", "1000"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ground scale 4.000"), std::string::npos) << r.out;
  r = run_cli({"predict", image, "--model", dir / "model_h.lsm", "--json", "--height", "1000", "--set",
               "ssl.ground_scale=false"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("ground_scale").get<double>(), 1.0);

  // A regression in sqrt(q) (ssl.features): the model says so, and predict and segment judge
  // with it (different values from the model in q, from the same dictionary and samples).
  std::vector<std::string> train_sqrt = {"train", dir / "flight/frames", "-o", dir / "model_s.lsm",
                                         "--set", "ssl.features=sqrt"};
  train_sqrt.insert(train_sqrt.end(), sets.begin(), sets.end());
  r = run_cli(train_sqrt, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli({"model", "info", dir / "model_s.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("linear in sqrt(q) (features sqrt)"), std::string::npos) << r.out;
  r = run_cli({"predict", image, "--model", dir / "model_s.lsm", "--json"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const double sqrt_eps_hat = nlohmann::json::parse(r.out).at("eps_hat").get<double>();
  EXPECT_TRUE(std::isfinite(sqrt_eps_hat));
  EXPECT_NE(sqrt_eps_hat, j.at("eps_hat").get<double>());
  r = run_cli({"segment", image, "--model", dir / "model_s.lsm", "-o", dir / "map_s.png", "--csv", dir / "map_s.csv"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string sqrt_csv = read_text(dir / "map_s.csv");
  EXPECT_EQ(sqrt_csv.rfind("row,col,x,y,eps_hat\n", 0), 0u);
  EXPECT_EQ(std::count(sqrt_csv.begin(), sqrt_csv.end(), '\n'), 1 + 48 * 68);  // windows of 50 px every 4

  // What the regression learnt (ssl.target): log(eps* + c) by default, eps* itself on request;
  // the two models judge the same frame differently, each in eps* units.
  r = run_cli({"model", "info", dir / "model.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(target log; eps-hat = exp(f(q)) - "), std::string::npos) << r.out;
  std::vector<std::string> train_linear = {"train", dir / "flight/frames", "-o", dir / "model_l.lsm",
                                           "--set", "ssl.target=linear"};
  train_linear.insert(train_linear.end(), sets.begin(), sets.end());
  r = run_cli(train_linear, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli({"model", "info", dir / "model_l.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("learnt on eps* (target linear)"), std::string::npos) << r.out;
  r = run_cli({"predict", image, "--model", dir / "model_l.lsm", "--json"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const double linear_eps_hat = nlohmann::json::parse(r.out).at("eps_hat").get<double>();
  EXPECT_TRUE(std::isfinite(linear_eps_hat));
  EXPECT_NE(linear_eps_hat, j.at("eps_hat").get<double>());

  r = run_cli({"segment", image, "--model", dir / "model.lsm", "-o", dir / "map.png", "--overlay", "--csv", dir / "map.csv"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const cv::Mat png = cv::imread(dir / "map.png");
  EXPECT_EQ(png.cols, 320);
  EXPECT_EQ(png.rows, 240);
  EXPECT_EQ(read_text(dir / "map.csv").rfind("row,col,x,y,eps_hat\n", 0), 0u);

  std::vector<std::string> run = {"run", dir / "flight/frames", "--log", dir / "flight/log.csv", "-o", dir / "out"};
  run.insert(run.end(), sets.begin(), sets.end());
  r = run_cli(run, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = read_text(dir / "out/frames.csv");
  EXPECT_EQ(csv.rfind("frame,phase,flow_valid,eps_star,threshold,eps_hat,entropy,obstacle,samples,landing_x,"
                      "landing_y,grid_cell,move_x,move_y\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 81);
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line)) EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
  EXPECT_TRUE(fs::exists(dir.path() / "out/overlay_000000.png"));
  EXPECT_TRUE(fs::exists(dir.path() / "out/overlay_000070.png"));

  // Bad input for each command: one line, exit 1, no output.
  expect_clean_failure(run_cli({"predict", image, "--model", dir / "nope.lsm"}, dir), "nope.lsm", dir);
  expect_clean_failure(run_cli({"predict", dir / "nope.png", "--model", dir / "model.lsm"}, dir), "nope.png", dir);
  expect_clean_failure(run_cli({"predict", image, "--model", dir / "model.lsm", "--patches", "0"}, dir), "--patches", dir);
  expect_clean_failure(run_cli({"segment", image, "--model", dir / "nope.lsm", "-o", dir / "bad.png"}, dir), "nope.lsm",
                       dir, "bad.png");
  expect_clean_failure(run_cli({"segment", dir / "nope.png", "--model", dir / "model.lsm", "-o", dir / "bad.png"}, dir),
                       "nope.png", dir, "bad.png");
  expect_clean_failure(run_cli({"segment", image, "--model", dir / "model.lsm", "--mode", "sampled", "--patches", "0",
                                "-o", dir / "bad.png"}, dir),
                       "patches", dir, "bad.png");
  expect_clean_failure(run_cli({"train", dir / "nope", "-o", dir / "bad.lsm"}, dir), "nope", dir, "bad.lsm");
  expect_clean_failure(run_cli({"train", dir / "flight/frames", "-o", dir / "bad.lsm"}, dir), "cannot train", dir, "bad.lsm");
  expect_clean_failure(run_cli({"run", dir / "flight/frames", "--model", dir / "nope.lsm", "-o", dir / "badrun"}, dir),
                       "nope.lsm", dir, "badrun");
  expect_clean_failure(run_cli({"model", "info", dir / "nope.lsm"}, dir), "nope.lsm", dir);
  expect_clean_failure(run_cli({"model", "import-paparazzi", "--dictionary", dir / "nope.dat", "--linear-map",
                                dir / "nope2.dat", "-o", dir / "bad.lsm"}, dir),
                       "nope.dat", dir, "bad.lsm");
}

TEST(CliAppearance, SslPresetKeys) {
  TempDir dir;
  // --set reaches the [ssl] keys; an unknown one and a bad value are errors.
  expect_clean_failure(run_cli({"train", dir / "x", "--set", "ssl.nosuch=1", "-o", dir / "m.lsm"}, dir), "ssl.nosuch", dir, "m.lsm");
  expect_clean_failure(run_cli({"train", dir / "x", "--set", "ssl.format=rgb", "-o", dir / "m.lsm"}, dir), "rgb", dir, "m.lsm");
  expect_clean_failure(run_cli({"train", dir / "x", "--set", "ssl.textons=0", "-o", dir / "m.lsm"}, dir), "textons", dir, "m.lsm");
  expect_clean_failure(run_cli({"train", dir / "x", "--preset", "ardrone2", "--set", "ssl.alpha=0.5", "-o", dir / "m.lsm"}, dir),
                       "no such", dir, "m.lsm");
}

}  // namespace
}  // namespace landsight
