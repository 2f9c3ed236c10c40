// Every backend through the command, against the scalar reference: flow, exact segmentation and
// prediction give the scalar results on every backend usable here (bit-identical on the CPU
// ports; OpenCL's LK within its stated tolerance), the default is auto, and auto's output is the
// output of the backend it picks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "landsight/backend.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::run_cli;
using test::TempDir;

const char* const kFlowStages[] = {"fast", "lk", "fit"};

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

std::vector<Backend> usable_non_scalar() {
  std::vector<Backend> out;
  for (Backend b : kAllBackends) {
    if (b != Backend::scalar && backend_status(b).available) out.push_back(b);
  }
  return out;
}

// The flow CSV of a backend against scalar's: corners exactly (FAST is bit-exact on every
// backend and selection runs on the host); the rest exactly on CPU ports. OpenCL's LK is held to
// 0.01 px for 99 % of points, so tracked counts may differ by a point and eps by a few
// hundredths of a pixel; the frames' validity must agree.
void expect_flow_matches(const std::string& got, const std::string& ref, Backend b, double eps_tolerance) {
  if (b != Backend::opencl) {
    EXPECT_EQ(got, ref) << backend_name(b);
    return;
  }
  const auto g = csv_rows(got), r = csv_rows(ref);
  ASSERT_EQ(g.size(), r.size());
  double worst_eps = 0;
  int valid_differs = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    ASSERT_EQ(g[i].size(), 10u);
    EXPECT_EQ(g[i][1], r[i][1]) << "corners, row " << i;
    EXPECT_LE(std::abs(std::stoi(g[i][2]) - std::stoi(r[i][2])), 1) << "tracked, row " << i;
    if (g[i][9] != r[i][9]) {
      ++valid_differs;
      continue;
    }
    worst_eps = std::max(worst_eps, std::abs(std::stod(g[i][7]) - std::stod(r[i][7])));
  }
  std::cout << "flow/" << backend_name(b) << ": worst |eps - eps_scalar| " << worst_eps << " px over "
            << g.size() << " frames, validity differs on " << valid_differs << "\n";
  EXPECT_LE(worst_eps, eps_tolerance);
  EXPECT_LE(valid_differs, static_cast<int>(g.size() / 50));
}

// --backend for every flow stage: where a stage has no port to the backend it runs the scalar
// reference and says so; the output equals scalar's; a per-stage flag naming a missing port
// is an error.
TEST(CliBackends, FlowOnEveryBackendGivesTheScalarResults) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "6", "--size", "160x120"}, dir).code, 0);
  const CliResult ref = run_cli({"flow", dir / "s/frames", "--backend", "scalar"}, dir);
  ASSERT_EQ(ref.code, 0) << ref.err;
  EXPECT_EQ(ref.err.find("port"), std::string::npos) << ref.err;
  for (Backend b : usable_non_scalar()) {
    const std::string name(backend_name(b));
    const CliResult r = run_cli({"flow", dir / "s/frames", "--backend", name}, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* stage : kFlowStages) {
      const bool says = r.err.find(std::string(stage) + ": no " + name + " port yet, runs scalar") != std::string::npos;
      EXPECT_EQ(says, !stage_has_port(stage, b)) << stage << "/" << name << ": " << r.err;
      if (!stage_has_port(stage, b)) {
        const CliResult bad = run_cli({"flow", dir / "s/frames", "--" + std::string(stage) + "-backend", name}, dir);
        EXPECT_EQ(bad.code, 1);
        EXPECT_NE(bad.err.find("stage '" + std::string(stage) + "' has no '" + name + "' backend"), std::string::npos)
            << bad.err;
      }
    }
    expect_flow_matches(r.out, ref.out, b, 0.02);
  }
}

// No --backend: auto, unless LANDSIGHT_BACKEND says otherwise; auto's output is that of the
// backends it picks, and --backend auto is accepted.
TEST(CliBackends, DefaultIsAutoAndTheEnvironmentOverridesIt) {
  TempDir dir;
  ASSERT_EQ(run_cli({"sample", dir / "s", "--frames", "4", "--size", "160x120"}, dir).code, 0);
  const CliResult plain = run_cli({"flow", dir / "s/frames"}, dir, "env -u LANDSIGHT_BACKEND");
  const CliResult named = run_cli({"flow", dir / "s/frames", "--backend", "auto"}, dir);
  const CliResult picked = run_cli({"flow", dir / "s/frames", "--fast-backend",
                                    std::string(backend_name(auto_backend("fast"))), "--lk-backend",
                                    std::string(backend_name(auto_backend("lk"))), "--fit-backend",
                                    std::string(backend_name(auto_backend("fit")))}, dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  ASSERT_EQ(named.code, 0) << named.err;
  ASSERT_EQ(picked.code, 0) << picked.err;
  EXPECT_EQ(plain.out, named.out);
  EXPECT_EQ(plain.out, picked.out);
  EXPECT_EQ(plain.err.find("port"), std::string::npos) << plain.err;  // auto never falls back
  const CliResult env = run_cli({"flow", dir / "s/frames"}, dir, "LANDSIGHT_BACKEND=scalar");
  const CliResult scalar = run_cli({"flow", dir / "s/frames", "--backend", "scalar"}, dir);
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_EQ(env.out, scalar.out);
  const CliResult bad = run_cli({"flow", dir / "s/frames"}, dir, "LANDSIGHT_BACKEND=fastest");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("LANDSIGHT_BACKEND: unknown backend 'fastest' (valid: auto,"), std::string::npos) << bad.err;
}

// The real ris-downward flight (flat floor, 320x240): flow on every backend against scalar.
TEST(CliBackends, FlowOnTheRealSequenceOnEveryBackend) {
  const std::string frames = test::shared_data("ris-downward/frames");
  if (frames.empty()) GTEST_SKIP() << "shared data ris-downward absent";
  TempDir dir;
  // 60 consecutive frames of the flight, linked into a folder of their own.
  fs::create_directories(dir.path() / "frames");
  for (int n = 700; n < 760; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d.png", n);
    fs::create_symlink(fs::path(frames) / name, dir.path() / "frames" / name);
  }
  const CliResult ref = run_cli({"flow", dir / "frames", "--backend", "scalar"}, dir);
  ASSERT_EQ(ref.code, 0) << ref.err;
  for (Backend b : usable_non_scalar()) {
    const CliResult r = run_cli({"flow", dir / "frames", "--backend", std::string(backend_name(b))}, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    expect_flow_matches(r.out, ref.out, b, 0.02);
  }
}

// The on-board model (imported, 16 fraction bits) on a real frame: predict with every patch
// position and exact segmentation give scalar's numbers on every backend.
TEST(CliBackends, PredictAndExactSegmentationOnEveryBackend) {
  const std::string pp = test::shared_data("paparazzi-ssl");
  const std::string frames = test::shared_data("ris-downward/frames");
  if (pp.empty() || frames.empty()) GTEST_SKIP() << "shared data (paparazzi-ssl, ris-downward) absent";
  TempDir dir;
  CliResult r = run_cli({"model", "import-paparazzi", "--dictionary", pp + "/Dictionary_00000.dat", "--linear-map",
                         pp + "/LinearMap_00000.dat", "-o", dir / "pp.lsm"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string image = frames + "/00650.png";
  // Every position is labelled by the segment stage, K random positions by the texton stage.
  const auto predict = [&](const std::string& backend, const std::string& patches) {
    return run_cli({"predict", image, "--model", dir / "pp.lsm", "--patches", patches, "--grid", "3x3",
                    "--threshold", "3000", "--json", "--backend", backend}, dir);
  };
  const auto segment = [&](const std::string& backend, const std::string& csv) {
    return run_cli({"segment", image, "--model", dir / "pp.lsm", "--mode", "exact", "--csv", dir / csv,
                    "--backend", backend}, dir);
  };
  const CliResult ref_predict = predict("scalar", "all");
  ASSERT_EQ(ref_predict.code, 0) << ref_predict.err;
  const CliResult ref_predict_k = predict("scalar", "500");
  ASSERT_EQ(ref_predict_k.code, 0) << ref_predict_k.err;
  EXPECT_NE(ref_predict_k.out, ref_predict.out);
  ASSERT_EQ(segment("scalar", "scalar.csv").code, 0);
  const auto ref_map = csv_rows(test::read_text(dir / "scalar.csv"));
  ASSERT_GT(ref_map.size(), 100u);
  for (Backend b : usable_non_scalar()) {
    const std::string name(backend_name(b));
    for (const bool every : {true, false}) {
      const std::string stage = every ? "segment" : "texton";
      const CliResult p = predict(name, every ? "all" : "500");
      if (!stage_has_port(stage, b)) {
        // A single-stage command naming a missing port is an error, never a fallback.
        EXPECT_EQ(p.code, 1);
        EXPECT_NE(p.err.find("stage '" + stage + "' has no '" + name + "' backend"), std::string::npos) << p.err;
      } else {
        ASSERT_EQ(p.code, 0) << p.err;
        // Labels are exact integers on every backend: the same histogram, to the last digit.
        EXPECT_EQ(p.out, every ? ref_predict.out : ref_predict_k.out) << name << " " << stage;
      }
    }
    if (!stage_has_port("segment", b)) continue;
    const CliResult s = segment(name, name + ".csv");
    ASSERT_EQ(s.code, 0) << s.err;
    const auto map = csv_rows(test::read_text(dir / (name + ".csv")));
    ASSERT_EQ(map.size(), ref_map.size()) << name;
    double worst = 0;
    for (std::size_t i = 0; i < map.size(); ++i) {
      ASSERT_EQ(map[i].size(), 5u);
      for (int c = 0; c < 4; ++c) EXPECT_EQ(map[i][c], ref_map[i][c]) << name << " row " << i;
      const double a = std::stod(map[i][4]), e = std::stod(ref_map[i][4]);
      worst = std::max(worst, std::abs(a - e) / std::max(1e-12, std::abs(e)));
    }
    std::cout << "segment/" << name << ": worst relative map difference " << worst << "\n";
    EXPECT_LE(worst, 1e-5) << name;
  }
}

}  // namespace
}  // namespace landsight
