// Unit tests of the I/O layer: atomic writes, the flight-log parser, the preset loader, image
// and sequence reading, and the sample flight's geometry.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.h"
#include "io/flight_log.h"
#include "io/image_io.h"
#include "io/preset_file.h"
#include "io/sample_sequence.h"
#include "io/sequence.h"
#include "landsight/error.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test, removed afterwards.
using test::TempDir;
using test::read_text;
using test::write_text;

int count_entries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

// Runs `f`, expects an Error whose message contains every one of `parts`.
template <typename F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

// --- atomic_file ----------------------------------------------------------------------------

TEST(AtomicFile, WritesAndReplacesLeavingNoTemporary) {
  TempDir dir;
  const fs::path out = dir / "out.csv";
  io::write_file_atomic(out, "a,b\n1,2\n");
  EXPECT_EQ(read_text(out), "a,b\n1,2\n");
  io::write_file_atomic(out, "new");
  EXPECT_EQ(read_text(out), "new");
  EXPECT_EQ(count_entries(dir.path()), 1);  // no temporary left behind
}

TEST(AtomicFile, TemporaryIsHiddenInTheSameFolder) {
  const fs::path tmp = io::temporary_path_for("some/dir/out.csv");
  EXPECT_EQ(tmp.parent_path(), fs::path("some/dir"));
  EXPECT_EQ(tmp.filename().string().rfind(".out.csv.tmp-", 0), 0u) << tmp;
  EXPECT_NE(io::temporary_path_for("out.csv"), io::temporary_path_for("out.csv"));
}

TEST(AtomicFile, FailuresThrowAndLeaveNothing) {
  TempDir dir;
  expect_error([&] { io::write_file_atomic(dir / "no_such_folder/out.csv", "x"); }, {"does not exist"});
  expect_error([&] { io::write_file_atomic(dir.path(), "x"); }, {"folder"});
  EXPECT_EQ(count_entries(dir.path()), 0);
  // A read-only folder: the temporary cannot be created (skip when running as root).
  if (::geteuid() != 0) {
    fs::create_directory(dir / "ro");
    fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    expect_error([&] { io::write_file_atomic(dir / "ro/out.csv", "x"); }, {"cannot write"});
    fs::permissions(dir / "ro", fs::perms::owner_all);
    EXPECT_EQ(count_entries(dir / "ro"), 0);
  }
}

// --- flight_log -----------------------------------------------------------------------------

TEST(FlightLog, CanonicalColumnsAnyOrderAndExtraColumnsIgnored) {
  const auto log = io::FlightLog::parse(
      "vz,height,note,time,vx,vy,gyro_x,gyro_y,gyro_z\n"
      "-0.5,2.0,hello,0.0,3,4,0.1,0.2,0.3\n"
      "# a comment line\n"
      "\n"
      "-0.4,1.9,world,0.1,0,1,0,0,0\n",
      "t.csv");
  ASSERT_EQ(log.entries().size(), 2u);
  const auto& e = log.entries()[0];
  EXPECT_EQ(e.line, 2);
  EXPECT_DOUBLE_EQ(*e.time, 0.0);
  EXPECT_DOUBLE_EQ(*e.height, 2.0);
  EXPECT_DOUBLE_EQ((*e.velocity)[2], -0.5);
  EXPECT_DOUBLE_EQ(e.gyro->wx, 0.1);
  EXPECT_DOUBLE_EQ(e.gyro->wz, 0.3);
  EXPECT_DOUBLE_EQ(*e.horizontal_speed(), 5.0);  // sqrt(3^2 + 4^2)
  EXPECT_EQ(log.entries()[1].line, 5);
  EXPECT_TRUE(log.has_gyro());
  EXPECT_EQ(log.match_mode(), io::LogMatch::by_time);
}

TEST(FlightLog, MocapAliases) {
  const auto log = io::FlightLog::parse(
      "frame,t_s,x_m,y_m,z_m,qw,qx,qy,qz,vx_mps,vy_mps,vz_mps\n"
      "600,4.4250,0.6140,0.6178,0.2958,0.92028,0.00988,0.08950,0.38075,0.0068,0.0184,0.3731\n"
      "602,4.4660,0.6150,0.6185,0.3125,0.92273,0.01500,0.09200,0.37400,0.0282,0.0079,0.4052\n",
      "mocap.csv");
  EXPECT_EQ(log.match_mode(), io::LogMatch::by_frame);
  EXPECT_FALSE(log.has_gyro());
  const auto* e = log.find(0, 600, 60.0);
  ASSERT_NE(e, nullptr);
  EXPECT_DOUBLE_EQ(*e->time, 4.4250);
  EXPECT_DOUBLE_EQ(*e->height, 0.2958);        // z_m -> height
  EXPECT_DOUBLE_EQ((*e->position)[0], 0.6140);  // x_m -> x
  EXPECT_DOUBLE_EQ((*e->position)[2], 0.2958);  // z_m -> z
  EXPECT_DOUBLE_EQ((*e->velocity)[2], 0.3731);  // vz_mps -> vz
  EXPECT_EQ(log.find(1, 601, 60.0), nullptr);   // a frame without a row: no entry, no error
  ASSERT_NE(log.find(2, 602, 60.0), nullptr);
  EXPECT_EQ(log.find(2, 602, 60.0)->line, 3);
}

TEST(FlightLog, MatchByTimeWithinHalfAFrame) {
  // fps 10: frame i at i * 0.1 s; rows a little off, one gap.
  const auto log = io::FlightLog::parse("time,height\n0.01,1\n0.09,2\n0.31,4\n", "t.csv");
  ASSERT_NE(log.find(0, 100, 10.0), nullptr);
  EXPECT_DOUBLE_EQ(*log.find(0, 100, 10.0)->height, 1);  // frame number ignored without a frame column
  EXPECT_DOUBLE_EQ(*log.find(1, 0, 10.0)->height, 2);
  EXPECT_EQ(log.find(2, 0, 10.0), nullptr);  // 0.2 s: nearest row 0.09 / 0.31 s is > 0.05 s away
  EXPECT_DOUBLE_EQ(*log.find(3, 0, 10.0)->height, 4);
  EXPECT_EQ(log.find(4, 0, 10.0), nullptr);
}

TEST(FlightLog, MatchByIndexWithoutTimeOrFrame) {
  const auto log = io::FlightLog::parse("height,vx,vy,vz\n1,0,0,0\n2,0,0,0\n", "t.csv");
  EXPECT_EQ(log.match_mode(), io::LogMatch::by_index);
  EXPECT_DOUBLE_EQ(*log.find(1, 77, 60.0)->height, 2);
  EXPECT_EQ(log.find(2, 0, 60.0), nullptr);
}

TEST(FlightLog, NanInfAndTextAreErrorsNamingLineAndColumn) {
  expect_error([] { io::FlightLog::parse("time,height\n0,1\n0.1,nan\n", "a.csv"); },
               {"a.csv", "line 3, column 'height': NaN is not a valid value"});
  expect_error([] { io::FlightLog::parse("time,height\n0,inf\n", "a.csv"); },
               {"line 2, column 'height'", "infinity"});
  expect_error([] { io::FlightLog::parse("time,height\n0,1.5m\n", "a.csv"); },
               {"line 2, column 'height'", "'1.5m' is not a number"});
  expect_error([] { io::FlightLog::parse("time,height\n0,\n", "a.csv"); }, {"line 2", "empty"});
  expect_error([] { io::FlightLog::parse("time,height\n0,1,2\n", "a.csv"); }, {"line 2 has 3 cells"});
  // Text in an ignored column is fine.
  EXPECT_NO_THROW(io::FlightLog::parse("time,height,comment\n0,1,nan or text\n", "a.csv"));
}

TEST(FlightLog, HeaderAndColumnErrors) {
  expect_error([] { io::FlightLog::parse("", "a.csv"); }, {"empty"});
  expect_error([] { io::FlightLog::parse("0,1,2\n3,4,5\n", "a.csv"); }, {"no header"});
  expect_error([] { io::FlightLog::parse("foo,bar\n1,2\n", "a.csv"); }, {"no known column"});
  expect_error([] { io::FlightLog::parse("time,gyro_x,gyro_y\n0,0,0\n", "a.csv"); },
               {"gyro", "missing gyro_z"});
  expect_error([] { io::FlightLog::parse("time,vx\n0,0\n", "a.csv"); }, {"velocity", "vy, vz"});
  expect_error([] { io::FlightLog::parse("height,z_m,z\n1,1,1\n", "a.csv"); }, {"both give 'z'"});
  expect_error([] { io::FlightLog::parse("frame,height\n1,1\n1,2\n", "a.csv"); }, {"frame 1 appears twice"});
  expect_error([] { io::FlightLog::parse("frame,height\n1.5,1\n", "a.csv"); }, {"integer"});
  expect_error([] { io::FlightLog::read("/nonexistent/log.csv"); }, {"no such file"});
}

TEST(FlightLog, ReadsTheRisMocapFile) {
  const std::string dir = test::shared_data("ris-downward");
  if (dir.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  const auto log = io::FlightLog::read(fs::path(dir) / "mocap.csv");
  EXPECT_GT(log.entries().size(), 580u);
  const auto* e = log.find(0, 600, 60.0);
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(*e->height, 0.2958, 1e-12);
}

// --- preset_file ----------------------------------------------------------------------------

// The paper's rule for the corners (the 25 strongest, no grid) and its 25 patches; the default
// preset is landsight's measured one, which departs from the paper only where it measured so.
TEST(Preset, PaperIsThePaperAndLandsightIsTheDefault) {
  const io::Preset paper = io::load_preset("paper");
  EXPECT_EQ(paper.select.grid_cols, 1);
  EXPECT_EQ(paper.select.grid_rows, 1);
  EXPECT_EQ(paper.ssl.texton_patches, 25);
  EXPECT_EQ(paper.segment.mode, SegmentMode::sampled);
  EXPECT_EQ(paper.segment.patches, 50);
  EXPECT_STREQ(io::kDefaultPreset, "landsight");
  const io::Preset def = io::load_preset(io::kDefaultPreset);
  EXPECT_EQ(def.name, "landsight");
  EXPECT_NO_THROW(def.validate());
  EXPECT_EQ(def.select.max_corners, 25);
  EXPECT_EQ(def.select.grid_cols, 5);
  EXPECT_EQ(def.select.grid_rows, 5);
  EXPECT_EQ(def.ssl.texton_patches, 250);
  EXPECT_EQ(def.segment.mode, SegmentMode::exact);
  // The rest is the paper's, but for the textons.
  EXPECT_EQ(def.fast.threshold, paper.fast.threshold);
  EXPECT_EQ(def.lk.window, paper.lk.window);
  EXPECT_EQ(def.lk.levels, paper.lk.levels);
  EXPECT_EQ(def.fit.model, paper.fit.model);
  EXPECT_EQ(def.ssl.dictionary.textons, 50);  // paper 30: the defaults experiment's choice
  EXPECT_EQ(paper.ssl.dictionary.textons, 30);
  EXPECT_EQ(def.ssl.dictionary.patch_size, paper.ssl.dictionary.patch_size);
  EXPECT_EQ(def.segment.window, paper.segment.window);
  EXPECT_EQ(def.segment.stride, paper.segment.stride);
  // The regression: in q everywhere (sqrt(q) is an option: it ranks frames better, places
  // obstacles worse; presets/landsight.toml).
  EXPECT_EQ(def.ssl.regression.features, RegressionFeatures::histogram);
  EXPECT_EQ(paper.ssl.regression.features, RegressionFeatures::histogram);
  EXPECT_EQ(io::load_preset("ardrone2").ssl.regression.features, RegressionFeatures::histogram);
  io::Preset switched = def;
  io::apply_override(switched, "ssl.features=sqrt");
  EXPECT_EQ(switched.ssl.regression.features, RegressionFeatures::sqrt);
  expect_error([&] { io::apply_override(switched, "ssl.features=log"); }, {"log", "histogram or sqrt"});
  // What it learns: log(eps* + c) by default (measured, presets/landsight.toml), eps* itself in
  // the paper's and the flown code's presets.
  EXPECT_EQ(def.ssl.regression.target, RegressionTarget::log);
  EXPECT_EQ(paper.ssl.regression.target, RegressionTarget::linear);
  EXPECT_EQ(io::load_preset("ardrone2").ssl.regression.target, RegressionTarget::linear);
  io::apply_override(switched, "ssl.target=linear");
  EXPECT_EQ(switched.ssl.regression.target, RegressionTarget::linear);
  expect_error([&] { io::apply_override(switched, "ssl.target=sqrt"); }, {"sqrt", "linear or log"});
  // Judging a still image: every patch position by default (measured, presets/landsight.toml),
  // K random patches in the paper's and the flown code's presets.
  EXPECT_TRUE(def.ssl.judge_every_position);
  EXPECT_FALSE(paper.ssl.judge_every_position);
  EXPECT_FALSE(io::load_preset("ardrone2").ssl.judge_every_position);
  io::apply_override(switched, "ssl.judge=sampled");
  EXPECT_FALSE(switched.ssl.judge_every_position);
  expect_error([&] { io::apply_override(switched, "ssl.judge=all"); }, {"'all'", "sampled, every_position"});
  const auto names = io::preset_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "landsight"), names.end());
}

TEST(Preset, EmbeddedPaperMatchesMethod) {
  const io::Preset p = io::load_preset("paper");
  EXPECT_EQ(p.name, "paper");
  EXPECT_EQ(p.fast.threshold, 20);
  EXPECT_TRUE(p.fast.nonmax);
  EXPECT_DOUBLE_EQ(p.select.min_distance, 10.0);
  EXPECT_EQ(p.select.max_corners, 25);
  EXPECT_EQ(p.lk.window, 21);
  EXPECT_EQ(p.lk.levels, 3);
  EXPECT_EQ(p.lk.max_iterations, 30);
  EXPECT_DOUBLE_EQ(p.lk.epsilon, 0.01);
  EXPECT_DOUBLE_EQ(p.lk.min_eigenvalue, 1e-4);
  EXPECT_EQ(p.fit.model, FlowModel::quadratic);
  EXPECT_EQ(p.fit.hypotheses, 30);
  EXPECT_DOUBLE_EQ(p.fit.inlier_threshold, 0.5);
  EXPECT_DOUBLE_EQ(p.camera.fx, 343.1211);
  EXPECT_DOUBLE_EQ(p.camera.fy, 348.5053);
  EXPECT_LT(p.camera.cx, 0);
  EXPECT_DOUBLE_EQ(p.fps, 60.0);
  EXPECT_DOUBLE_EQ(p.threshold.dh, 0.03);
}

TEST(Preset, EmbeddedArdrone2MatchesTheFlownCode) {
  const io::Preset p = io::load_preset("ardrone2");
  EXPECT_EQ(p.fast.threshold, 20);
  EXPECT_FALSE(p.fast.nonmax);
  EXPECT_DOUBLE_EQ(p.select.min_distance, 10.0);
  EXPECT_EQ(p.select.max_corners, 25);
  EXPECT_EQ(p.lk.levels, 0);        // single level
  EXPECT_EQ(p.lk.window, 11);       // the flown window 10, made odd
  EXPECT_EQ(p.lk.max_iterations, 10);
  EXPECT_DOUBLE_EQ(p.lk.epsilon, 0.2);
  EXPECT_EQ(p.fit.model, FlowModel::linear);
  EXPECT_EQ(p.fit.hypotheses, 30);
  EXPECT_DOUBLE_EQ(p.fit.inlier_threshold, 0.5);
  EXPECT_DOUBLE_EQ(p.camera.fx, 343.1211);
  EXPECT_DOUBLE_EQ(p.camera.fy, 348.5053);
}

TEST(Preset, NamesAndUnknownName) {
  const auto names = io::preset_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "paper"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "ardrone2"), names.end());
  expect_error([] { io::load_preset("nosuch"); }, {"unknown preset 'nosuch'", "paper", "ardrone2"});
  expect_error([] { io::load_preset("/nonexistent/p.toml"); }, {"no such file"});
}

TEST(Preset, Overrides) {
  io::Preset p = io::load_preset("paper");
  io::apply_override(p, "fast.threshold=30");
  io::apply_override(p, "fast.nonmax=false");
  io::apply_override(p, "fit.model=linear");
  io::apply_override(p, " select.min_distance = 2.5 ");
  io::apply_override(p, "camera.fx=235.5");
  io::apply_override(p, "camera.fps=30");
  io::apply_override(p, "lk.min_eigenvalue=1e-3");
  EXPECT_EQ(p.fast.threshold, 30);
  EXPECT_FALSE(p.fast.nonmax);
  EXPECT_EQ(p.fit.model, FlowModel::linear);
  EXPECT_DOUBLE_EQ(p.select.min_distance, 2.5);
  EXPECT_DOUBLE_EQ(p.camera.fx, 235.5);
  EXPECT_DOUBLE_EQ(p.fps, 30.0);
  EXPECT_DOUBLE_EQ(p.lk.min_eigenvalue, 1e-3);
  EXPECT_NO_THROW(p.validate());

  expect_error([&] { io::apply_override(p, "fast.nope=1"); }, {"unknown key 'fast.nope'", "fast.threshold"});
  expect_error([&] { io::apply_override(p, "threshold=1"); }, {"unknown key 'threshold'"});
  expect_error([&] { io::apply_override(p, "fast.threshold"); }, {"section.key=value"});
  expect_error([&] { io::apply_override(p, "fast.threshold=abc"); }, {"fast.threshold", "integer"});
  expect_error([&] { io::apply_override(p, "fast.threshold=2.5"); }, {"integer"});
  expect_error([&] { io::apply_override(p, "fast.nonmax=maybe"); }, {"true or false"});
  expect_error([&] { io::apply_override(p, "camera.fx=nan"); }, {"camera.fx"});
  expect_error([&] { io::apply_override(p, "fit.model=cubic"); }, {"cubic", "quadratic, linear"});
  // Out-of-range values are accepted by apply_override and rejected by validate().
  io::apply_override(p, "fast.threshold=0");
  expect_error([&] { p.validate(); }, {"fast.threshold = 0"});
  io::apply_override(p, "fast.threshold=20");
  io::apply_override(p, "lk.window=20");
  expect_error([&] { p.validate(); }, {"lk.window"});
}

TEST(Preset, FileWithUnknownKeyOrBadValue) {
  TempDir dir;
  write_text(dir / "p.toml", "name = \"mine\"\n[fast]\nthreshold = 30\n[camera]\nfx = 300\n");
  const io::Preset p = io::load_preset((dir / "p.toml"));
  EXPECT_EQ(p.name, "mine");
  EXPECT_EQ(p.fast.threshold, 30);
  EXPECT_DOUBLE_EQ(p.camera.fx, 300.0);  // an integer for a real parameter
  EXPECT_EQ(p.lk.window, LkParams{}.window);  // missing keys keep the defaults

  write_text(dir / "typo.toml", "[fast]\nthreshhold = 30\n");
  expect_error([&] { io::load_preset((dir / "typo.toml")); },
               {"typo.toml", "unknown key 'fast.threshhold'", "threshold"});
  write_text(dir / "section.toml", "[fasst]\nthreshold = 30\n");
  expect_error([&] { io::load_preset((dir / "section.toml")); }, {"unknown section [fasst]"});
  write_text(dir / "type.toml", "[fast]\nthreshold = \"high\"\n");
  expect_error([&] { io::load_preset((dir / "type.toml")); }, {"fast.threshold", "integer"});
  write_text(dir / "range.toml", "[lk]\nlevels = 12\n");
  expect_error([&] { io::load_preset((dir / "range.toml")); }, {"range.toml", "lk.levels"});
  write_text(dir / "syntax.toml", "[fast\nthreshold = 30\n");
  expect_error([&] { io::load_preset((dir / "syntax.toml")); }, {"syntax.toml", "line 1"});
}

// Found by fuzz/preset_fuzzer (fuzz/regressions/preset/): validating a dictionary shape used to
// allocate the whole dictionary first, so a huge patch size was std::bad_alloc (or gigabytes of
// memory), not an error naming the key.
TEST(Preset, HugeDictionaryShapeIsAnErrorNotAnAllocation) {
  expect_error([] { io::parse_preset("[ssl]\npatch_size = 200000\n", "big.toml"); },
               {"big.toml", "patch_size = 200000", "allowed: 1..64"});
  expect_error([] { io::parse_preset("[ssl]\ntextons = 2000000000\n", "big.toml"); },
               {"textons = 2000000000", "allowed: 1..65535"});
  io::Preset p = io::load_preset("paper");
  io::apply_override(p, "ssl.patch_size=-2000000000");
  expect_error([&] { p.validate(); }, {"patch_size = -2000000000"});
  // The largest shape is valid, and validating it allocates nothing (it would be 1.8 GB).
  io::apply_override(p, "ssl.patch_size=48");
  io::apply_override(p, "ssl.textons=65535");
  io::apply_override(p, "ssl.patch_budget=65535");
  EXPECT_NO_THROW(p.validate());
}

// --- image_io and sequence ------------------------------------------------------------------

void write_png(const fs::path& p, const Image& img) {
  const cv::Mat m(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()));
  ASSERT_TRUE(cv::imwrite(p.string(), m));
}

TEST(ImageIo, ReadsGreyAndReportsBadFiles) {
  TempDir dir;
  const Image img = test::textured_image(40, 30, 5);
  write_png(dir / "ok.png", img);
  const cv::Mat m = io::read_grey_image(dir / "ok.png");
  ASSERT_EQ(m.cols, 40);
  ASSERT_EQ(m.rows, 30);
  EXPECT_EQ(m.at<std::uint8_t>(7, 11), img.at(11, 7));

  expect_error([&] { io::read_grey_image(dir / "missing.png"); }, {"missing.png", "no such file"});
  expect_error([&] { io::read_grey_image(dir.path()); }, {"folder"});
  std::mt19937 rng(3);
  std::string noise(1000, '\0');
  for (auto& c : noise) c = static_cast<char>(rng());
  write_text(dir / "noise.png", noise);
  expect_error([&] { io::read_grey_image(dir / "noise.png"); },
               {"cannot decode image", "noise.png", "truncated or not an image"});
  const std::string full = read_text(dir / "ok.png");
  write_text(dir / "half.png", full.substr(0, full.size() / 2));
  expect_error([&] { io::read_grey_image(dir / "half.png"); }, {"cannot decode image", "half.png"});
  write_text(dir / "empty.png", "");
  expect_error([&] { io::read_grey_image(dir / "empty.png"); }, {"empty.png"});
}

TEST(Sequence, FolderSortedByNameWithNumbers) {
  TempDir dir;
  for (int i : {12, 10, 11}) write_png(dir / ("img_" + std::to_string(i) + ".png"), test::textured_image(20, 16, static_cast<std::uint32_t>(i)));
  write_text(dir / "notes.txt", "not a frame");
  auto seq = io::Sequence::open(dir.path());
  EXPECT_EQ(seq.frame_count(), 3);
  io::Frame f;
  std::vector<long> numbers;
  while (seq.next(f)) {
    EXPECT_EQ(f.grey.type(), CV_8UC1);
    numbers.push_back(f.number);
  }
  EXPECT_EQ(numbers, (std::vector<long>{10, 11, 12}));
  EXPECT_EQ(io::number_in_file_name("00600.png"), 600);
  EXPECT_EQ(io::number_in_file_name("cam2_frame0042.jpg"), 42);
  EXPECT_FALSE(io::number_in_file_name("frame.png").has_value());
}

TEST(Sequence, Errors) {
  TempDir dir;
  expect_error([&] { io::Sequence::open(dir / "missing"); }, {"no such file"});
  expect_error([&] { io::Sequence::open(dir.path()); }, {"no image files"});
  write_png(dir / "a0.png", test::textured_image(20, 16, 1));
  write_png(dir / "a1.png", test::textured_image(24, 16, 2));
  write_text(dir / "a2.png", "garbage");
  expect_error([&] { io::Sequence::open(dir / "a0.png"); }, {"single image"});
  auto seq = io::Sequence::open(dir.path());
  io::Frame f;
  ASSERT_TRUE(seq.next(f));
  expect_error([&] { seq.next(f); }, {"a1.png", "24x16", "20x16"});
  fs::remove(dir / "a1.png");
  auto seq3 = io::Sequence::open(dir.path());
  ASSERT_TRUE(seq3.next(f));
  expect_error([&] { seq3.next(f); }, {"a2.png", "cannot decode"});
  write_text(dir / "video.avi", "not a video");
  expect_error([&] { io::Sequence::open(dir / "video.avi"); }, {"cannot open video"});
}

// --- sample_sequence ------------------------------------------------------------------------

TEST(SampleFlight, DeterministicAndConsistentWithItsLog) {
  io::SampleFlightParams p;
  p.frames = 12;
  p.width = 96;
  p.height = 72;
  const auto a = io::render_sample_flight(p);
  const auto b = io::render_sample_flight(p);
  ASSERT_EQ(a.size(), 12u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].width(), 96);
    EXPECT_TRUE(std::equal(a[i].data(), a[i].data() + 96 * 72, b[i].data())) << "frame " << i;
  }
  p.seed = 2;
  const auto c = io::render_sample_flight(p);
  EXPECT_FALSE(std::equal(a[0].data(), a[0].data() + 96 * 72, c[0].data()));

  // The state is the integral of the velocity it reports (central difference of the height
  // equals the mean vz over the step, to second order).
  p.frames = 120;
  for (int i = 1; i + 1 < p.frames; ++i) {
    const auto s0 = io::sample_state(p, i - 1), s1 = io::sample_state(p, i), s2 = io::sample_state(p, i + 1);
    EXPECT_NEAR((s2.z - s0.z) / (s2.time - s0.time), s1.vz, 1e-3);
    EXPECT_NEAR((s2.x - s0.x) / (s2.time - s0.time), s1.vx, 1e-12);
    EXPECT_GT(s1.z, 0.5 * p.h0);
  }
  // Long flights stay above half the start height.
  p.frames = 6000;
  EXPECT_NO_THROW(p.validate());
  EXPECT_GT(io::sample_state(p, 5999).z, 0.5 * p.h0);
}

TEST(SampleFlight, WritesFramesAndCanonicalLog) {
  TempDir dir;
  io::SampleFlightParams p;
  p.frames = 5;
  p.width = 64;
  p.height = 48;
  io::write_sample_flight(dir / "out", p);
  for (int i = 0; i < 5; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%05d.png", i);
    const cv::Mat m = io::read_grey_image(dir.path() / "out" / "frames" / name);
    EXPECT_EQ(m.cols, 64);
  }
  const auto log = io::FlightLog::read(dir.path() / "out" / "log.csv");
  ASSERT_EQ(log.entries().size(), 5u);
  EXPECT_EQ(log.match_mode(), io::LogMatch::by_frame);
  EXPECT_TRUE(log.has_gyro());
  const auto* e = log.find(3, 3, p.fps);
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(*e->time, 3 / p.fps, 1e-9);
  EXPECT_NEAR(*e->height, io::sample_state(p, 3).z, 1e-9);
  EXPECT_NEAR(*e->horizontal_speed(), std::hypot(p.vx, p.vy), 1e-9);
}

}  // namespace
}  // namespace landsight
