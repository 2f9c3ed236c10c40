// Tests of the `landsight` command (LANDSIGHT_CLI, the built binary): output formats, agreement
// with OpenCV, the flow on the built-in sample flight, and bad input (one error line, non-zero
// exit, no -o file and no temporary left behind).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "io/flight_log.h"
#include "cli_runner.h"
#include "landsight/backend.h"
#include "landsight/config.h"
#include "landsight/metrics.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

using test::TempDir;
using test::CliResult;
using test::read_text;
using test::run_cli;
using test::write_text;

std::vector<std::vector<std::string>> parse_csv(const std::string& text, std::vector<std::string>* header) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (first) {
      if (header) *header = cells;
      first = false;
    } else {
      rows.push_back(cells);
    }
  }
  return rows;
}

void write_png(const fs::path& p, const Image& img) {
  const cv::Mat m(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()));
  ASSERT_TRUE(cv::imwrite(p.string(), m));
}

// Every cv::FAST corner, as "x,y,score" rows sorted by (y, x).
std::vector<std::string> opencv_corners(const fs::path& image, int threshold, bool nonmax) {
  const cv::Mat grey = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
  std::vector<cv::KeyPoint> kps;
  cv::FAST(grey, kps, threshold, nonmax, cv::FastFeatureDetector::TYPE_9_16);
  std::vector<std::array<int, 3>> c;
  for (const auto& k : kps)
    c.push_back({static_cast<int>(std::lround(k.pt.x)), static_cast<int>(std::lround(k.pt.y)),
                 static_cast<int>(std::lround(k.response))});
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) { return a[1] != b[1] ? a[1] < b[1] : a[0] < b[0]; });
  std::vector<std::string> rows;
  for (const auto& k : c) rows.push_back(std::to_string(k[0]) + "," + std::to_string(k[1]) + "," + std::to_string(k[2]));
  return rows;
}

std::vector<std::string> lines_after_header(const std::string& text) {
  std::vector<std::string> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) rows.push_back(line);
  return rows;
}

// The error contract: non-zero exit, exactly one line on stderr, "landsight: error: ...",
// mentioning `needle`; the -o file and any temporary are absent.
void expect_clean_failure(const CliResult& r, const std::string& needle, const TempDir& dir,
                          const std::string& output_name = "out.csv") {
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("landsight: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / output_name));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

// --- help and usage -------------------------------------------------------------------------

TEST(Cli, HelpForEveryCommand) {
  TempDir dir;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--help"}, {"backends", "--help"}, {"corners", "--help"}, {"track", "--help"},
           {"flow", "--help"}, {"sample", "--help"}}) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.code, 0) << args.front() << ": " << r.err;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
  const CliResult flow_help = run_cli({"flow", "--help"}, dir);
  EXPECT_NE(flow_help.out.find("frame,corners,tracked,inliers_u,inliers_v,eps_u,eps_v,eps,div,valid"),
            std::string::npos);
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  TempDir dir;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {}, {"nosuchcommand"}, {"corners"}, {"corners", "a.png", "--threshold", "abc"},
           {"flow", "x", "--no-such-flag"}}) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("landsight: error: ", 0), 0u) << r.err;
  }
}

TEST(Cli, BackendsTable) {
  TempDir dir;
  const CliResult r = run_cli({"backends"}, dir, "env -u LANDSIGHT_BACKEND");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("backend", 0), 0u);
  EXPECT_NE(r.out.find("compiled"), std::string::npos);
  EXPECT_NE(r.out.find("available"), std::string::npos);
  std::istringstream in(r.out);
  std::string line;
  int rows = 0;
  while (std::getline(in, line) && !line.empty()) ++rows;
  EXPECT_EQ(rows, 1 + static_cast<int>(kAllBackends.size()));  // header + a row per backend
  EXPECT_NE(r.out.find("scalar   yes       yes        fast,lk,fit,texton,segment"), std::string::npos)
      << r.out;
  // Then the default request and, per stage, what auto picks here.
  EXPECT_NE(r.out.find("default: auto (built in)"), std::string::npos) << r.out;
  for (const std::string stage : {"fast", "lk", "fit", "texton", "segment"}) {
    const std::string pick(backend_name(auto_backend(stage)));
    EXPECT_NE(r.out.find("  " + stage + std::string(9 - stage.size(), ' ') + pick), std::string::npos)
        << stage << " -> " << pick << "\n" << r.out;
  }
  const CliResult env = run_cli({"backends"}, dir, "LANDSIGHT_BACKEND=scalar");
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_NE(env.out.find("default: scalar (from LANDSIGHT_BACKEND)"), std::string::npos) << env.out;
}

// --version: the project version and revision of config.h, the compiler and flags, and exactly the
// backends compiled in, each with whether it is usable here (the test binary links the same
// library, so its registry is the oracle).
TEST(Cli, Version) {
  TempDir dir;
  const CliResult r = run_cli({"--version"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out.rfind(std::string("landsight ") + LANDSIGHT_VERSION + " (git " + LANDSIGHT_GIT_REVISION + ")\n", 0), 0u)
      << r.out;
  // The compiler and its version, then the build type and flags.
  EXPECT_NE(r.out.find(std::string("build: ") + LANDSIGHT_COMPILER + " "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::string("build: ") + LANDSIGHT_BUILD_FLAGS + "\n"), std::string::npos) << r.out;
  int compiled = 0;
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    const std::string entry = "\n  " + std::string(backend_name(b)) + ": ";
    if (!s.compiled) {
      EXPECT_EQ(r.out.find(entry), std::string::npos) << backend_name(b) << " is not compiled in\n" << r.out;
      continue;
    }
    ++compiled;
    EXPECT_NE(r.out.find(entry + (s.available ? "available (" : "unavailable (")), std::string::npos)
        << backend_name(b) << "\n" << r.out;
  }
  EXPECT_EQ(compiled, 1 + LANDSIGHT_HAVE_SSE41 + LANDSIGHT_HAVE_AVX2 + LANDSIGHT_HAVE_AVX512 + LANDSIGHT_HAVE_NEON + LANDSIGHT_HAVE_OPENCL);
  // A flag of the top-level command: no subcommand needed, and --help lists it.
  const CliResult help = run_cli({"--help"}, dir);
  EXPECT_NE(help.out.find("--version"), std::string::npos) << help.out;
}

// --- corners --------------------------------------------------------------------------------

TEST(Cli, CornersHeaderOrderAndSelection) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "2"}, dir).code, 0);
  fs::rename(dir.path() / "s/frames/00000.png", dir.path() / "img.png");
  const CliResult r = run_cli({"corners", dir / "img.png"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> header;
  const auto rows = parse_csv(r.out, &header);
  EXPECT_EQ(header, (std::vector<std::string>{"x", "y", "score"}));
  EXPECT_EQ(rows.size(), 25u);  // the paper preset keeps 25
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const int y0 = std::stoi(rows[i - 1][1]), y1 = std::stoi(rows[i][1]);
    const int x0 = std::stoi(rows[i - 1][0]), x1 = std::stoi(rows[i][0]);
    EXPECT_TRUE(y0 < y1 || (y0 == y1 && x0 < x1)) << "row " << i;
  }
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = i + 1; j < rows.size(); ++j) {
      const double d = std::hypot(std::stod(rows[i][0]) - std::stod(rows[j][0]),
                                  std::stod(rows[i][1]) - std::stod(rows[j][1]));
      EXPECT_GE(d, 10.0) << i << " " << j;
    }
  // Flags override the preset; -o writes the same text as stdout.
  const CliResult r5 = run_cli({"corners", dir / "img.png", "--max-corners", "5", "-o", dir / "c.csv"}, dir);
  ASSERT_EQ(r5.code, 0) << r5.err;
  EXPECT_TRUE(r5.out.empty());
  EXPECT_EQ(parse_csv(read_text(dir / "c.csv"), nullptr).size(), 5u);
  const CliResult r5s = run_cli({"corners", dir / "img.png", "--set", "select.max_corners=5"}, dir);
  EXPECT_EQ(r5s.out, read_text(dir / "c.csv"));
}

TEST(Cli, EveryCornerEqualsOpenCvOnARenderedImage) {
  TempDir dir;
  write_png(dir / "img.png", test::textured_image(200, 150, 3));
  for (bool nonmax : {true, false}) {
    for (int threshold : {20, 40}) {
      const CliResult r = run_cli({"corners", dir / "img.png", "--max-corners", "0", "--min-distance", "0",
                                   "--threshold", std::to_string(threshold), nonmax ? "--nonmax" : "--no-nonmax"},
                                  dir);
      ASSERT_EQ(r.code, 0) << r.err;
      auto ours = lines_after_header(r.out);
      auto theirs = opencv_corners(dir / "img.png", threshold, nonmax);
      EXPECT_GT(theirs.size(), 10u);
      if (!nonmax) {
        // cv::FAST computes scores only for its non-maximum suppression (response 0 without
        // it): compare the positions.
        for (auto* list : {&ours, &theirs})
          for (auto& row : *list) row = row.substr(0, row.rfind(','));
      }
      EXPECT_EQ(ours, theirs) << "threshold " << threshold << " nonmax " << nonmax;
    }
  }
}

TEST(Cli, EveryCornerEqualsOpenCvOnARealFrame) {
  const std::string data = test::shared_data("ris-downward/frames/00600.png");
  if (data.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  TempDir dir;
  const CliResult r = run_cli({"corners", data, "--max-corners", "0", "--min-distance", "0"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto ours = lines_after_header(r.out);
  const auto theirs = opencv_corners(data, 20, true);
  std::cout << "ris-downward 00600.png: " << theirs.size() << " cv::FAST corners\n";
  EXPECT_EQ(ours, theirs);
}

// --- track ----------------------------------------------------------------------------------

TEST(Cli, TrackOutputShapeAndPointsFile) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "2"}, dir).code, 0);
  const std::string f0 = dir / "s/frames/00000.png", f1 = dir / "s/frames/00001.png";
  const CliResult r = run_cli({"track", f0, f1}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> header;
  const auto rows = parse_csv(r.out, &header);
  EXPECT_EQ(header, (std::vector<std::string>{"x0", "y0", "x1", "y1", "status"}));
  EXPECT_EQ(rows.size(), 25u);
  int tracked = 0;
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 5u);
    EXPECT_TRUE(row[4] == "0" || row[4] == "1");
    if (row[4] == "1") {
      ++tracked;
      // The sample's first step: ~1.4 px lateral shift, far below 5 px.
      EXPECT_LT(std::hypot(std::stod(row[2]) - std::stod(row[0]), std::stod(row[3]) - std::stod(row[1])), 5.0);
    }
  }
  EXPECT_GE(tracked, 22);

  // Points from a file; the corners output (x,y,score) is accepted as is.
  write_text(dir / "pts.csv", "x,y\n100.5,80.25\n160,120\n");
  const CliResult rp = run_cli({"track", f0, f1, "--points", dir / "pts.csv", "--window", "15", "--levels", "2"}, dir);
  ASSERT_EQ(rp.code, 0) << rp.err;
  const auto prow = parse_csv(rp.out, nullptr);
  ASSERT_EQ(prow.size(), 2u);
  EXPECT_EQ(prow[0][0], "100.5000");
  EXPECT_EQ(prow[0][1], "80.2500");
  ASSERT_EQ(run_cli({"corners", f0, "-o", dir / "c.csv"}, dir).code, 0);
  const CliResult rc = run_cli({"track", f0, f1, "--points", dir / "c.csv"}, dir);
  ASSERT_EQ(rc.code, 0) << rc.err;
  EXPECT_EQ(rc.out, r.out);  // the default points are exactly the selected corners
}

TEST(Cli, TrackErrors) {
  TempDir dir;
  write_png(dir / "a.png", test::textured_image(64, 48, 1));
  write_png(dir / "b.png", test::textured_image(64, 40, 2));
  expect_clean_failure(run_cli({"track", dir / "a.png", dir / "b.png", "-o", dir / "out.csv"}, dir),
                       "differ in size", dir);
  write_text(dir / "bad.csv", "x,y\n1,2\n3,abc\n");
  expect_clean_failure(run_cli({"track", dir / "a.png", dir / "a.png", "--points", dir / "bad.csv", "-o",
                                dir / "out.csv"}, dir),
                       "line 3, column 'y'", dir);
  write_text(dir / "noheader.csv", "1,2\n");
  expect_clean_failure(run_cli({"track", dir / "a.png", dir / "a.png", "--points", dir / "noheader.csv", "-o",
                                dir / "out.csv"}, dir),
                       "header with columns x and y", dir);
  write_text(dir / "nan.csv", "x,y\nnan,2\n");
  expect_clean_failure(run_cli({"track", dir / "a.png", dir / "a.png", "--points", dir / "nan.csv", "-o",
                                dir / "out.csv"}, dir),
                       "not a valid position", dir);
}

// --- flow -----------------------------------------------------------------------------------

struct Stats {
  double correlation = 0;
  double gain = 0;  // least squares through the origin: measured = gain * expected
};

Stats fit_stats(const std::vector<double>& expected, const std::vector<double>& measured) {
  return {pearson(expected, measured), gain_through_origin(expected, measured).slope};
}

TEST(Cli, FlowOnTheSampleFlightFollowsTheLoggedDivergence) {
  TempDir dir;
  const CliResult s = run_cli({"sample", dir / "s"}, dir);
  ASSERT_EQ(s.code, 0) << s.err;
  const CliResult r = run_cli({"flow", dir / "s/frames", "--log", dir / "s/log.csv", "-o", dir / "flow.csv"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress when stderr is not a terminal
  std::vector<std::string> header;
  const auto rows = parse_csv(read_text(dir / "flow.csv"), &header);
  EXPECT_EQ(header, (std::vector<std::string>{"frame", "corners", "tracked", "inliers_u", "inliers_v", "eps_u",
                                              "eps_v", "eps", "div", "valid"}));
  ASSERT_EQ(rows.size(), 119u);  // 120 frames, 119 pairs

  const auto log = io::FlightLog::read(dir.path() / "s/log.csv");
  std::vector<double> at_start, over_pair, measured;
  double max_eps = 0;
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 10u);
    EXPECT_EQ(row[9], "1") << "pair at frame " << row[0];
    if (row[9] != "1") continue;
    const long frame = std::stol(row[0]);
    const auto* a = log.find(static_cast<int>(frame), frame, 60.0);
    const auto* b = log.find(static_cast<int>(frame + 1), frame + 1, 60.0);
    ASSERT_TRUE(a && b);
    const double dt = *b->time - *a->time;
    at_start.push_back(-(*a->velocity)[2] / *a->height);
    // What the renderer really did over the pair: the image zooms by h0 / h1.
    over_pair.push_back((*a->height / *b->height - 1.0) / dt);
    measured.push_back(std::stod(row[8]));
    max_eps = std::max(max_eps, std::stod(row[7]));
  }
  const Stats s0 = fit_stats(at_start, measured), s1 = fit_stats(over_pair, measured);
  std::cout << "sample flight: div vs -vz/h at the pair's first frame: correlation " << s0.correlation
            << ", gain " << s0.gain << "; vs (h0/h1 - 1)/dt: correlation " << s1.correlation << ", gain "
            << s1.gain << "; max eps " << max_eps << " px\n";
  // Measured with the scalar backends: correlation 0.999, gain 0.986 (both references).
  EXPECT_GT(s0.correlation, 0.98);
  EXPECT_GT(s1.correlation, 0.98);
  EXPECT_NEAR(s1.gain, 1.0, 0.1);
  EXPECT_NEAR(s0.gain, 1.0, 0.1);
  // A flat textured plane: the quadratic model fits it to a small fraction of a pixel.
  EXPECT_LT(max_eps, 0.5);

  // Without the log the frame interval is 1/fps, which is what the sample's log says too.
  const CliResult r2 = run_cli({"flow", dir / "s/frames", "--progress"}, dir);
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto rows2 = parse_csv(r2.out, nullptr);
  ASSERT_EQ(rows2.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t c = 0; c < 8; ++c) EXPECT_EQ(rows2[i][c], rows[i][c]) << "row " << i;
    // The log's times are printed to 1e-9 s, so its dt differs from 1/fps in the 7th digit.
    EXPECT_NEAR(std::stod(rows2[i][8]), std::stod(rows[i][8]), 1e-5) << "row " << i;
  }
  EXPECT_NE(r2.err.find("frame 119/119"), std::string::npos) << r2.err;
}

TEST(Cli, FlowHonoursFpsAndPresetAndBackendFlags) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "6", "--size", "160x120"}, dir).code, 0);
  const CliResult r60 = run_cli({"flow", dir / "s/frames"}, dir);
  const CliResult r30 = run_cli({"flow", dir / "s/frames", "--fps", "30"}, dir);
  ASSERT_EQ(r60.code, 0) << r60.err;
  ASSERT_EQ(r30.code, 0) << r30.err;
  const auto a = parse_csv(r60.out, nullptr), b = parse_csv(r30.out, nullptr);
  ASSERT_EQ(a.size(), 5u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    // Same flow, twice the frame interval: half the divergence in 1/s.
    EXPECT_NEAR(std::stod(b[i][8]), std::stod(a[i][8]) / 2, 2e-6);
    EXPECT_EQ(a[i][7], b[i][7]);
  }
  const CliResult linear = run_cli({"flow", dir / "s/frames", "--preset", "ardrone2", "--backend", "scalar"}, dir);
  ASSERT_EQ(linear.code, 0) << linear.err;
  EXPECT_EQ(parse_csv(linear.out, nullptr).size(), 5u);
}

TEST(Cli, SampleWritesPgmAndUyvyFramesThatFlowReadsAlike) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "png", "--frames", "4", "--size", "96x72"}, dir).code, 0);
  const CliResult pgm = run_cli({"sample", dir / "pgm", "--frames", "4", "--size", "96x72", "--format", "pgm"}, dir);
  ASSERT_EQ(pgm.code, 0) << pgm.err;
  ASSERT_EQ(run_cli({"sample", dir / "uyvy", "--frames", "4", "--size", "96x72", "--format", "uyvy"}, dir).code, 0);
  // Binary PGM with its header; raw UYVY of exactly 96 * 72 * 2 bytes, chroma 128.
  const std::string p = read_text(dir.path() / "pgm/frames/00000.pgm");
  EXPECT_EQ(p.rfind("P5\n96 72\n255\n", 0), 0u) << p.substr(0, 16);
  EXPECT_EQ(p.size(), std::string("P5\n96 72\n255\n").size() + 96u * 72u);
  const std::string u = read_text(dir.path() / "uyvy/frames/00000.uyvy");
  ASSERT_EQ(u.size(), 96u * 72u * 2u);
  for (std::size_t i = 0; i < 96u * 72u; ++i) {
    ASSERT_EQ(static_cast<unsigned char>(u[2 * i]), 128u) << "chroma of pixel " << i;
    ASSERT_EQ(u[2 * i + 1], p[p.size() - 96u * 72u + i]) << "luma of pixel " << i << " is not the PGM's";
  }
  const CliResult a = run_cli({"flow", dir / "png/frames"}, dir);
  const CliResult b = run_cli({"flow", dir / "pgm/frames"}, dir);
  const CliResult c = run_cli({"flow", dir / "uyvy/frames", "--size", "96x72"}, dir);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(parse_csv(a.out, nullptr).size(), 3u);
  EXPECT_EQ(a.out, b.out);
  EXPECT_EQ(a.out, c.out);
  expect_clean_failure(run_cli({"sample", dir / "t", "--format", "jpg"}, dir), "--format 'jpg'", dir);
}

TEST(Cli, ProgressOnlyWhenAsked) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "3", "--size", "96x72"}, dir).code, 0);
  const CliResult r = run_cli({"flow", dir / "s/frames", "--progress"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("\rframe 1/2"), std::string::npos);
  EXPECT_NE(r.err.find("\rframe 2/2"), std::string::npos);
}

// --- bad input ------------------------------------------------------------------------------

TEST(Cli, MissingFile) {
  TempDir dir;
  expect_clean_failure(run_cli({"corners", dir / "missing.png", "-o", dir / "out.csv"}, dir), "no such file", dir);
  expect_clean_failure(run_cli({"flow", dir / "missing", "-o", dir / "out.csv"}, dir), "no such file", dir);
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "2", "--size", "64x48"}, dir).code, 0);
  expect_clean_failure(
      run_cli({"flow", dir / "s/frames", "--log", dir / "missing.csv", "-o", dir / "out.csv"}, dir),
      "missing.csv", dir);
}

TEST(Cli, UnreadableAndTruncatedImages) {
  TempDir dir;
  std::mt19937 rng(7);
  std::string noise(4096, '\0');
  for (auto& c : noise) c = static_cast<char>(rng());
  write_text(dir.path() / "noise.png", noise);
  expect_clean_failure(run_cli({"corners", dir / "noise.png", "-o", dir / "out.csv"}, dir),
                       "cannot decode image", dir);

  // The first half of a real PNG (a rendered one; the shared frame when present).
  write_png(dir.path() / "whole.png", test::textured_image(120, 90, 4));
  std::string source = dir / "whole.png";
  const std::string real = test::shared_data("ris-downward/frames/00600.png");
  if (!real.empty()) source = real;
  const std::string bytes = read_text(source);
  write_text(dir.path() / "half.png", bytes.substr(0, bytes.size() / 2));
  const CliResult r = run_cli({"corners", dir / "half.png", "-o", dir / "out.csv"}, dir);
  expect_clean_failure(r, "cannot decode image", dir);
  EXPECT_NE(r.err.find("half.png"), std::string::npos);
  EXPECT_NE(r.err.find("truncated or not an image"), std::string::npos);

  // A truncated frame inside a sequence: the error names the file, nothing is written.
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "4", "--size", "64x48"}, dir).code, 0);
  const std::string f2 = read_text(dir.path() / "s/frames/00002.png");
  write_text(dir.path() / "s/frames/00002.png", f2.substr(0, f2.size() / 2));
  expect_clean_failure(run_cli({"flow", dir / "s/frames", "-o", dir / "out.csv"}, dir), "00002.png", dir);
}

TEST(Cli, FrameSmallerThanTheBorder) {
  TempDir dir;
  write_png(dir.path() / "tiny.png", test::textured_image(5, 5, 1));
  expect_clean_failure(run_cli({"corners", dir / "tiny.png", "-o", dir / "out.csv"}, dir), "smaller than", dir);
  fs::create_directory(dir.path() / "seq");
  write_png(dir.path() / "seq/0.png", test::textured_image(16, 12, 1));
  write_png(dir.path() / "seq/1.png", test::textured_image(16, 12, 2));
  // 16x12 fits FAST but not the paper's 21 px LK window.
  expect_clean_failure(run_cli({"flow", dir / "seq", "-o", dir / "out.csv"}, dir), "smaller than the 21x21", dir);
  expect_clean_failure(run_cli({"track", dir / "seq/0.png", dir / "seq/1.png", "-o", dir / "out.csv"}, dir),
                       "smaller than", dir);
}

TEST(Cli, LogWithNan) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "3", "--size", "64x48"}, dir).code, 0);
  write_text(dir.path() / "nan.csv", "time,height,vx,vy,vz\n0,2,0,0,0\n0.0167,NaN,0,0,0\n");
  expect_clean_failure(run_cli({"flow", dir / "s/frames", "--log", dir / "nan.csv", "-o", dir / "out.csv"}, dir),
                       "line 3, column 'height': NaN is not a valid value", dir);
}

TEST(Cli, UnknownBackendPresetAndSetKey) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "2", "--size", "64x48"}, dir).code, 0);
  const std::string img = dir / "s/frames/00000.png";
  expect_clean_failure(run_cli({"corners", img, "--backend", "foo", "-o", dir / "out.csv"}, dir),
                       "unknown backend 'foo'", dir);
  expect_clean_failure(run_cli({"flow", dir / "s/frames", "--lk-backend", "foo", "-o", dir / "out.csv"}, dir),
                       "unknown backend 'foo'", dir);
  expect_clean_failure(run_cli({"corners", img, "-o", dir / "out.csv"}, dir, "LANDSIGHT_BACKEND=bogus"),
                       "LANDSIGHT_BACKEND", dir);
  expect_clean_failure(run_cli({"corners", img, "--preset", "nosuch", "-o", dir / "out.csv"}, dir),
                       "unknown preset 'nosuch'", dir);
  expect_clean_failure(run_cli({"flow", dir / "s/frames", "--set", "fast.nope=3", "-o", dir / "out.csv"}, dir),
                       "unknown key 'fast.nope'", dir);
  expect_clean_failure(run_cli({"corners", img, "--set", "fast.threshold=0", "-o", dir / "out.csv"}, dir),
                       "fast.threshold = 0", dir);
  expect_clean_failure(run_cli({"corners", img, "--threshold", "300", "-o", dir / "out.csv"}, dir),
                       "fast.threshold = 300", dir);
  expect_clean_failure(run_cli({"sample", dir / "t", "--size", "64by48"}, dir), "--size", dir);
}

TEST(Cli, FailureKeepsAnExistingOutputUntouched) {
  TempDir dir;
  write_text(dir.path() / "out.csv", "previous\n");
  const CliResult r = run_cli({"corners", dir / "missing.png", "-o", dir / "out.csv"}, dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(read_text(dir.path() / "out.csv"), "previous\n");
}

}  // namespace
}  // namespace landsight

namespace landsight {
namespace {

TEST(Cli, FlowOnAVideoFile) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "6", "--size", "160x120"}, dir).code, 0);
  // OpenCV's built-in AVI/MJPEG writer needs no codec library; skip if this build lacks it.
  const std::string video = dir / "flight.avi";
  {
    cv::VideoWriter writer(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 60.0, cv::Size(160, 120), false);
    if (!writer.isOpened()) GTEST_SKIP() << "this OpenCV cannot write MJPEG AVI";
    for (int i = 0; i < 6; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "s/frames/%05d.png", i);
      writer.write(cv::imread(dir / name, cv::IMREAD_GRAYSCALE));
    }
  }
  const CliResult r = run_cli({"flow", video}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = parse_csv(r.out, nullptr);
  ASSERT_EQ(rows.size(), 5u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][0], std::to_string(i));  // video frames are numbered by index
    EXPECT_EQ(rows[i][9], "1");
  }
}

}  // namespace
}  // namespace landsight
