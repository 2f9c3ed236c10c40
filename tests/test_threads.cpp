// The thread-safety rule of the library (README "Thread safety", backend.h): one stage or
// pipeline object per thread; separate objects in separate threads are safe, OpenCL included.
//
// Each test first runs the work serially (the reference), then runs it again in several
// threads at once, every thread with its own objects on the same input, and requires every
// thread's result to be identical to the serial one: bit for bit, since each backend is
// deterministic for the same input and seed. A race on shared state (a lazy cache, a shared
// scratch buffer, the OpenCL runtime, program cache or queue) shows as a differing result here,
// and as a report under ThreadSanitizer (the `tsan` preset, scripts/ci-tsan.sh).
//
// Input: the real frames of shared/data/ris-downward (skipped, with a message, when absent;
// this binary is built without OpenCV on boards, where it has no decoder and skips the same
// way). Backends: every one compiled in and available (LANDSIGHT_REQUIRE_BACKENDS turns a skip
// into a failure), each run in its own threads, and all of them at once in one test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "landsight/flow_pipeline.h"
#include "landsight/segment.h"
#include "landsight/ssl_loop.h"
#include "test_support.h"

#if LANDSIGHT_TEST_IMAGE_IO
#include "io/image_io.h"
#endif

namespace landsight {
namespace {

constexpr int kThreads = 3;
constexpr int kFlowFrames = 12;
constexpr int kSslFrames = 40;
constexpr double kFps = 60.0;
constexpr double kFocalPx = 235.5;  // ris-downward's camera (see test_flow_ris.cpp)

// The first `count` frames of ris-downward (sorted by name), decoded once on the main thread;
// empty when the data or a decoder is absent (the caller skips).
const std::vector<Image>& ris_frames(int count) {
  static const std::vector<Image> frames = [] {
    std::vector<Image> out;
#if LANDSIGHT_TEST_IMAGE_IO
    const std::string dir = test::shared_data("ris-downward/frames");
    if (dir.empty()) return out;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (std::size_t i = 0; i < files.size() && i < static_cast<std::size_t>(kSslFrames); ++i) {
      const cv::Mat grey = io::read_grey_image(files[i]);
      Image img(grey.cols, grey.rows, 1);
      for (int y = 0; y < grey.rows; ++y)
        std::memcpy(img.row(y), grey.ptr(y), static_cast<std::size_t>(grey.cols));
      out.push_back(std::move(img));
    }
#endif
    return out;
  }();
  static const std::vector<Image> none;
  return static_cast<int>(frames.size()) >= count ? frames : none;
}

#define LANDSIGHT_NEED_FRAMES(frames)                                                        \
  if ((frames).empty())                                                                      \
  GTEST_SKIP() << (LANDSIGHT_TEST_IMAGE_IO ? "shared/data/ris-downward is absent"            \
                                           : "built without an image decoder (no OpenCV)")

// Runs work(0..n-1) in n threads at once, released together so that they overlap.
void run_in_threads(int n, const std::function<void(int)>& work) {
  std::vector<std::thread> threads;
  std::vector<std::string> failures(static_cast<std::size_t>(n));
  for (int t = 0; t < n; ++t) {
    threads.emplace_back([&, t] {
      try {
        work(t);
      } catch (const std::exception& e) {
        failures[static_cast<std::size_t>(t)] = e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < n; ++t)
    EXPECT_EQ(failures[static_cast<std::size_t>(t)], "") << "thread " << t << " threw";
}

// ---------------------------------------------------------------------------------------------
// FlowPipeline

// Everything a frame pair's flow yields, in a form that compares exactly.
struct PairResult {
  int corners = 0;
  int tracked = 0;
  FitResult fit;
  double divergence = 0;
  std::vector<Corner> selected;
  std::vector<FlowVector> flow;
};

bool same(const FlowVector& a, const FlowVector& b) {
  return a.x == b.x && a.y == b.y && a.u == b.u && a.v == b.v;
}

bool same(const PairResult& a, const PairResult& b) {
  return a.corners == b.corners && a.tracked == b.tracked && a.fit.valid == b.fit.valid &&
         a.fit.points == b.fit.points && a.fit.inliers_u == b.fit.inliers_u &&
         a.fit.inliers_v == b.fit.inliers_v && a.fit.eps == b.fit.eps &&
         a.fit.eps_u == b.fit.eps_u && a.fit.eps_v == b.fit.eps_v && a.fit.pu == b.fit.pu &&
         a.fit.pv == b.fit.pv && a.divergence == b.divergence && a.selected == b.selected &&
         std::equal(a.flow.begin(), a.flow.end(), b.flow.begin(), b.flow.end(),
                    [](const FlowVector& x, const FlowVector& y) { return same(x, y); });
}

FlowConfig flow_config(Backend backend) {
  FlowConfig c;
  c.fast_backend = c.lk_backend = c.fit_backend = backend;
  c.select.max_corners = 50;
  c.camera = Intrinsics{kFocalPx, kFocalPx, -1.0, -1.0};
  c.seed = 7;
  return c;
}

// The flow of every consecutive pair of `frames`, on a fresh pipeline.
std::vector<PairResult> run_flow(const std::vector<Image>& frames, const FlowConfig& config) {
  FlowPipeline pipeline;
  pipeline.configure(frames.front().shape(), config);
  std::vector<PairResult> out;
  for (int i = 1; i < kFlowFrames; ++i) {
    const FramePairFlow f =
        pipeline.process(frames[static_cast<std::size_t>(i) - 1].view(),
                         frames[static_cast<std::size_t>(i)].view(), 1.0 / kFps,
                         std::nullopt, static_cast<std::uint64_t>(i));
    out.push_back({f.corners, f.tracked, f.fit, f.divergence,
                   std::vector<Corner>(f.selected.begin(), f.selected.end()),
                   std::vector<FlowVector>(f.flow.begin(), f.flow.end())});
  }
  return out;
}

void expect_same_flow(const std::vector<PairResult>& expect, const std::vector<PairResult>& got,
                      const std::string& what) {
  ASSERT_EQ(got.size(), expect.size()) << what;
  int differing = 0;
  for (std::size_t i = 0; i < got.size(); ++i) differing += !same(got[i], expect[i]);
  EXPECT_EQ(differing, 0) << what << ": " << differing << " of " << got.size()
                          << " frame pairs differ from the serial run";
}

class ThreadsFlow : public ::testing::TestWithParam<Backend> {};

TEST_P(ThreadsFlow, PipelinesInThreadsMatchTheSerialRun) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  if (!stage_has_port("fast", backend)) GTEST_SKIP() << "no flow ports (segment only)";
  const std::vector<Image>& frames = ris_frames(kFlowFrames);
  LANDSIGHT_NEED_FRAMES(frames);
  const FlowConfig config = flow_config(backend);
  const std::vector<PairResult> serial = run_flow(frames, config);
  int valid = 0;
  for (const PairResult& r : serial) valid += r.fit.valid;
  ASSERT_GT(valid, kFlowFrames / 2) << "the reference run should fit most pairs of a flat floor";

  std::vector<std::vector<PairResult>> results(kThreads);
  run_in_threads(kThreads, [&](int t) { results[static_cast<std::size_t>(t)] = run_flow(frames, config); });
  for (int t = 0; t < kThreads; ++t)
    expect_same_flow(serial, results[static_cast<std::size_t>(t)], "thread " + std::to_string(t));
}

// Every available backend at once, one thread each (two for each of them): the registry, the
// CPU feature checks and the OpenCL runtime are touched by all of them together.
TEST(ThreadsFlowMixed, EveryBackendAtOnceMatchesItsSerialRun) {
  const std::vector<Image>& frames = ris_frames(kFlowFrames);
  LANDSIGHT_NEED_FRAMES(frames);
  std::vector<Backend> backends;
  for (Backend b : kAllBackends)
    if (backend_status(b).available && stage_has_port("fast", b)) backends.push_back(b);
  std::vector<std::vector<PairResult>> serial;
  for (Backend b : backends) serial.push_back(run_flow(frames, flow_config(b)));
  const int n = 2 * static_cast<int>(backends.size());
  std::vector<std::vector<PairResult>> results(static_cast<std::size_t>(n));
  run_in_threads(n, [&](int t) {
    results[static_cast<std::size_t>(t)] =
        run_flow(frames, flow_config(backends[static_cast<std::size_t>(t) / 2]));
  });
  for (int t = 0; t < n; ++t) {
    const std::size_t b = static_cast<std::size_t>(t) / 2;
    expect_same_flow(serial[b], results[static_cast<std::size_t>(t)],
                     std::string(backend_name(backends[b])) + ", thread " + std::to_string(t));
  }
}

// ---------------------------------------------------------------------------------------------
// The self-supervised loop (flow + texton histograms + dictionary learning + regression +
// Naive Bayes), then segmentation with the model it learned.

SslParams ssl_params(Backend backend) {
  SslParams p;
  p.dictionary.format = PixelFormat::grey;
  p.dictionary.textons = 12;
  p.dictionary_frames = 8;
  p.min_samples = 12;
  p.retrain_interval = 4;
  p.max_nrmse = 10.0;  // accept the first model: the appearance phase runs too
  p.texton_backend = backend;
  return p;
}

struct SslRun {
  std::vector<SslDecision> decisions;
  std::string model;  // serialized, empty when none was learned
};

bool same(const SslDecision& a, const SslDecision& b) {
  const bool grid = a.grid.has_value() == b.grid.has_value() &&
                    (!a.grid || (a.grid->index == b.grid->index && a.grid->value == b.grid->value &&
                                 a.grid->no_safe_cell == b.grid->no_safe_cell));
  return a.frame == b.frame && a.phase == b.phase && a.flow_valid == b.flow_valid &&
         a.eps_star == b.eps_star && a.divergence == b.divergence && a.threshold == b.threshold &&
         a.have_model == b.have_model && a.eps_hat == b.eps_hat && a.entropy == b.entropy &&
         a.obstacle == b.obstacle && a.samples == b.samples && a.switched == b.switched && grid;
}

SslRun run_ssl(const std::vector<Image>& frames, Backend backend) {
  SelfSupervisedLoop loop;
  loop.configure(frames.front().shape(), flow_config(backend), ssl_params(backend));
  SslRun out;
  for (int i = 0; i < kSslFrames; ++i) {
    SslFrame in;
    in.grey = frames[static_cast<std::size_t>(i)].view();
    in.appearance = frames[static_cast<std::size_t>(i)].view();
    in.number = i;
    in.dt = i == 0 ? 0.0 : 1.0 / kFps;
    out.decisions.push_back(loop.process(in));
  }
  if (loop.model()) out.model = serialize_model(*loop.model());
  return out;
}

class ThreadsSsl : public ::testing::TestWithParam<Backend> {};

TEST_P(ThreadsSsl, LoopsInThreadsMatchTheSerialRun) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  if (!stage_has_port("texton", backend)) GTEST_SKIP() << "no flow or texton ports (segment only)";
  const std::vector<Image>& frames = ris_frames(kSslFrames);
  LANDSIGHT_NEED_FRAMES(frames);
  const SslRun serial = run_ssl(frames, backend);
  ASSERT_FALSE(serial.model.empty()) << "the reference run should learn a model";
  int appearance = 0;
  for (const SslDecision& d : serial.decisions) appearance += d.have_model;
  EXPECT_GT(appearance, 0) << "the reference run should judge frames from appearance";

  std::vector<SslRun> results(kThreads);
  run_in_threads(kThreads, [&](int t) { results[static_cast<std::size_t>(t)] = run_ssl(frames, backend); });
  for (int t = 0; t < kThreads; ++t) {
    const SslRun& r = results[static_cast<std::size_t>(t)];
    ASSERT_EQ(r.decisions.size(), serial.decisions.size());
    int differing = 0;
    for (std::size_t i = 0; i < r.decisions.size(); ++i) differing += !same(r.decisions[i], serial.decisions[i]);
    EXPECT_EQ(differing, 0) << "thread " << t << ": " << differing << " decisions differ";
    EXPECT_TRUE(r.model == serial.model) << "thread " << t << ": the learned model differs";
  }
}

class ThreadsSegment : public ::testing::TestWithParam<Backend> {};

TEST_P(ThreadsSegment, StagesInThreadsMatchTheSerialRun) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const std::vector<Image>& frames = ris_frames(kSslFrames);
  LANDSIGHT_NEED_FRAMES(frames);
  // The scalar loop's model, learned once for every backend's test (it is the same each time).
  static const std::string learned = run_ssl(frames, Backend::scalar).model;
  ASSERT_FALSE(learned.empty());
  const Model model = deserialize_model(learned, "learned");
  const auto run_segment = [&](SegmentMode mode) {
    SegmentParams params;
    params.mode = mode;
    params.window = 40;
    params.stride = 16;  // a coarse grid: enough windows, and fast under ThreadSanitizer
    auto stage = make_segment(backend);
    stage->configure(frames.front().shape(), model.dictionary, model.regression, params);
    std::vector<float> maps;
    std::vector<std::uint16_t> labels;
    for (int i = 0; i < kSslFrames; i += 20) {
      std::vector<float> map(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
      stage->run(frames[static_cast<std::size_t>(i)].view(), map);
      maps.insert(maps.end(), map.begin(), map.end());
      labels.insert(labels.end(), stage->labels().begin(), stage->labels().end());
    }
    return std::make_pair(maps, labels);
  };
  for (SegmentMode mode : {SegmentMode::exact, SegmentMode::sampled}) {
    SCOPED_TRACE(std::string(segment_mode_name(mode)));
    const auto serial = run_segment(mode);
    ASSERT_FALSE(serial.first.empty());
    std::vector<std::pair<std::vector<float>, std::vector<std::uint16_t>>> results(kThreads);
    run_in_threads(kThreads, [&](int t) { results[static_cast<std::size_t>(t)] = run_segment(mode); });
    for (int t = 0; t < kThreads; ++t) {
      EXPECT_TRUE(results[static_cast<std::size_t>(t)].first == serial.first)
          << "thread " << t << ": the map differs from the serial run";
      EXPECT_TRUE(results[static_cast<std::size_t>(t)].second == serial.second)
          << "thread " << t << ": the labels differ from the serial run";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ThreadsFlow, ::testing::ValuesIn(kAllBackends), test::BackendName());
INSTANTIATE_TEST_SUITE_P(AllBackends, ThreadsSsl, ::testing::ValuesIn(kAllBackends), test::BackendName());
INSTANTIATE_TEST_SUITE_P(AllBackends, ThreadsSegment, ::testing::ValuesIn(kAllBackends), test::BackendName());

}  // namespace
}  // namespace landsight
