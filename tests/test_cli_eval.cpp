// `landsight eval` spread over threads (--jobs) and over processes (--shard I/N, then
// --merge): the report and every plot must be byte-identical to a single run with one job,
// and bad values and bad merges must fail with one clear line and no report. Kept small: two
// built-in scenes (one per environment), 40 frames at 160x120, 50 patches per frame, 2 folds,
// procedural textures, no real sequence, 25 patches per histogram: about a second per run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

using test::CliResult;
using test::run_cli;
using test::TempDir;

const std::vector<std::string> kSweep = {"eval",       "meadow-cars", "office-tables", "--frames",
                                         "40",         "--size",      "160x120",       "--patches",
                                         "50",         "--kfold",     "2",             "--real",
                                         "none",       "--textures",  "procedural",    "--set",
                                         "ssl.texton_patches=25"};

std::vector<std::string> with(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// Every file under `dir` but the timing files (measured, different in every run), by relative
// path, with its bytes.
std::map<std::string, std::string> report_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    if (rel.find("-timing.") != std::string::npos) continue;
    out[rel] = test::read_text(e.path());
  }
  return out;
}

void expect_same_report(const fs::path& expect_dir, const fs::path& got_dir) {
  const auto expect = report_files(expect_dir);
  const auto got = report_files(got_dir);
  ASSERT_TRUE(expect.count("paper-experiments.md") && expect.count("paper-experiments.json"))
      << "no report in " << expect_dir;
  EXPECT_GE(expect.size(), 6u) << "the report should have its plots";
  for (const auto& [name, bytes] : expect) {
    const auto it = got.find(name);
    ASSERT_NE(it, got.end()) << name << " is missing from " << got_dir;
    EXPECT_TRUE(it->second == bytes) << name << " differs (" << bytes.size() << " vs "
                                     << it->second.size() << " bytes)";
  }
  for (const auto& [name, bytes] : got) EXPECT_TRUE(expect.count(name)) << "extra file " << name;
  EXPECT_TRUE(fs::exists(got_dir / "paper-experiments-timing.md"));
}

// Runs `args` in `cwd` and requires success.
void run_ok(const std::vector<std::string>& args, const TempDir& tmp, const fs::path& cwd) {
  fs::create_directories(cwd);
  const CliResult r = run_cli(args, tmp, "", cwd);
  ASSERT_EQ(r.code, 0) << r.err;
}

// One failing run: exit code 1, one line naming the problem.
void expect_error(const std::vector<std::string>& args, const std::string& message,
                  const TempDir& tmp, const fs::path& cwd) {
  fs::create_directories(cwd);
  const CliResult r = run_cli(args, tmp, "", cwd);
  EXPECT_NE(r.code, 0) << "should have failed: " << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected: " << r.err;
  EXPECT_FALSE(fs::exists(cwd / "out" / "paper-experiments.md")) << "a report was written";
}

// The same command in two folders, so that `-o out` (part of the report's text) is the same.
TEST(CliEval, JobsDoNotChangeTheReport) {
  TempDir tmp;
  run_ok(with(kSweep, {"--jobs", "1", "-o", "out"}), tmp, tmp.path() / "one");
  run_ok(with(kSweep, {"--jobs", "2", "-o", "out"}), tmp, tmp.path() / "two");
  expect_same_report(tmp.path() / "one" / "out", tmp.path() / "two" / "out");
}

TEST(CliEval, MergedShardsGiveTheSingleRunsReport) {
  TempDir tmp;
  run_ok(with(kSweep, {"--jobs", "1", "-o", "out"}), tmp, tmp.path() / "single");
  // Parts in their own folders, merged from both.
  const fs::path spread = tmp.path() / "spread";
  run_ok(with(kSweep, {"--shard", "1/2", "-o", "part1"}), tmp, spread);
  run_ok(with(kSweep, {"--shard", "2/2", "-o", "part2"}), tmp, spread);
  EXPECT_TRUE(fs::exists(spread / "part1" / "eval-part-1-of-2.lsev"));
  EXPECT_FALSE(fs::exists(spread / "part1" / "paper-experiments.md")) << "a part writes no report";
  run_ok({"eval", "--merge", "part1", "part2", "--jobs", "2", "-o", "out"}, tmp, spread);
  expect_same_report(tmp.path() / "single" / "out", spread / "out");
  // Three parts written into one folder (part 3 of 3 has no scene: two work units only).
  const fs::path shared = tmp.path() / "shared";
  for (const char* shard : {"1/3", "2/3", "3/3"}) run_ok(with(kSweep, {"--shard", shard, "-o", "parts"}), tmp, shared);
  run_ok({"eval", "--merge", "parts", "-o", "out"}, tmp, shared);
  expect_same_report(tmp.path() / "single" / "out", shared / "out");
}

TEST(CliEval, BadJobsShardsAndMergesFailClearly) {
  TempDir tmp;
  const fs::path cwd = tmp.path() / "w";
  expect_error(with(kSweep, {"--jobs", "0", "-o", "out"}), "--jobs 0 must be >= 1", tmp, cwd);
  expect_error(with(kSweep, {"--jobs", "-3", "-o", "out"}), "--jobs -3 must be >= 1", tmp, cwd);
  expect_error(with(kSweep, {"--shard", "3/2", "-o", "out"}), "part 3 of 2 does not exist", tmp, cwd);
  expect_error(with(kSweep, {"--shard", "0/2", "-o", "out"}), "part 0 of 2 does not exist", tmp, cwd);
  expect_error(with(kSweep, {"--shard", "1/0", "-o", "out"}), "N must be >= 1", tmp, cwd);
  expect_error(with(kSweep, {"--shard", "half", "-o", "out"}), "--shard 'half': expected I/N", tmp, cwd);
  expect_error(with(kSweep, {"--shard", "1/2x", "-o", "out"}), "--shard '1/2x': expected I/N", tmp, cwd);
  EXPECT_FALSE(fs::exists(cwd / "out")) << "a bad shard wrote something";

  run_ok(with(kSweep, {"--shard", "1/2", "-o", "a"}), tmp, cwd);
  run_ok(with(kSweep, {"--shard", "2/2", "--seed", "2", "-o", "b"}), tmp, cwd);
  run_ok(with(kSweep, {"--shard", "1/3", "-o", "c"}), tmp, cwd);
  fs::create_directories(cwd / "empty");
  expect_error({"eval", "--merge", "a", "-o", "out"}, "incomplete sweep: part(s) 2 of 2 missing", tmp, cwd);
  expect_error({"eval", "--merge", "a", "b", "-o", "out"}, "parts of different sweeps", tmp, cwd);
  expect_error({"eval", "--merge", "a", "b", "-o", "out"}, "seed 2 vs 1", tmp, cwd);
  expect_error({"eval", "--merge", "a", "c", "-o", "out"}, "parts of different splits", tmp, cwd);
  expect_error({"eval", "--merge", "a", "a", "-o", "out"}, "part 1 of 2 given twice", tmp, cwd);
  expect_error({"eval", "--merge", "empty", "-o", "out"}, "holds no eval part", tmp, cwd);
  expect_error({"eval", "--merge", "nowhere", "-o", "out"}, "'nowhere' is not a folder", tmp, cwd);
  expect_error({"eval", "--merge", "a", "--seed", "3", "-o", "out"}, "drop --seed", tmp, cwd);
  expect_error({"eval", "--merge", "a", "--shard", "1/2", "-o", "out"}, "do not go together", tmp, cwd);
  fs::create_directories(cwd / "bad");
  test::write_text(cwd / "bad" / "eval-part-1-of-1.lsev", "landsight eval part\n{\"format\": 2}\n");
  expect_error({"eval", "--merge", "bad", "-o", "out"}, "has a broken header", tmp, cwd);
}

// --heights: the same flights at 1x and at each factor, a row per environment and factor, the
// heights of the test frames scaled exactly (the first 40 frames of both scenes are a pass at
// constant height); bad factors and combinations fail with one line and no report.
TEST(CliEval, HeightsReportARowPerEnvironmentAndFactor) {
  TempDir tmp;
  const fs::path cwd = tmp.path() / "w";
  run_ok(with(kSweep, {"--heights", "1.5", "-o", "out"}), tmp, cwd);
  ASSERT_TRUE(fs::exists(cwd / "out" / "height-experiments.md"));
  EXPECT_FALSE(fs::exists(cwd / "out" / "paper-experiments.md")) << "--heights runs the height experiment alone";
  const nlohmann::json j = nlohmann::json::parse(test::read_text(cwd / "out" / "height-experiments.json"));
  ASSERT_EQ(j.at("rows").size(), 4u);
  std::map<std::string, double> height_1x;
  for (const nlohmann::json& row : j.at("rows")) {
    const std::string env = row.at("environment").get<std::string>();
    const double factor = row.at("factor").get<double>();
    const double height = row.at("median_height_m").get<double>();
    if (factor == 1.0) {
      height_1x[env] = height;
    } else {
      EXPECT_DOUBLE_EQ(factor, 1.5);
      ASSERT_TRUE(height_1x.count(env)) << "factor 1 comes first";
      EXPECT_NEAR(height, 1.5 * height_1x[env], 1e-6) << env;
    }
    EXPECT_EQ(row.at("frames").get<int>(), 8) << "the last 20 % of 40 frames";
  }
  EXPECT_EQ(height_1x.size(), 2u);
  expect_error(with(kSweep, {"--heights", "0.3", "-o", "out2"}), "scene 'office-tables': at height factor 0.3", tmp, cwd);
  expect_error(with(kSweep, {"--heights", "2", "--shard", "1/2", "-o", "out2"}), "does not go with --shard", tmp, cwd);
  expect_error(with(kSweep, {"--heights", "0", "-o", "out2"}), "--heights", tmp, cwd);
  EXPECT_FALSE(fs::exists(cwd / "out2" / "height-experiments.md"));
}

}  // namespace
}  // namespace landsight
