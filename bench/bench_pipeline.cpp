// pipeline/<backend>/320x240: FlowPipeline::process() (FAST -> selection -> LK -> de-rotation
// -> fit, paper settings) over consecutive real frames, fast, lk and fit all on one backend
// (scalar, the SIMD ports, opencl; opencl runs device-resident). The frames are visited forth
// and back (0, 1, ..., N-1, N-2, ..., 0, 1, ...), so every call's prev is the last call's next,
// as in a flight: the steady state. Counter waits_per_frame: the host waits for the device per
// frame pair (FlowPipeline::device_waits(); 0 on the CPU backends). The CPU ports are checked
// against the scalar pipeline first (compare_with_scalar); a mismatch is an error, not a time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "bench_frames.h"
#include "bench_registry.h"
#include "bench_sequence.h"
#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"

namespace landsight::bench {
namespace {

Image to_image(const cv::Mat& grey) {
  Image img(grey.cols, grey.rows);
  for (int y = 0; y < grey.rows; ++y)
    std::copy(grey.ptr<std::uint8_t>(y), grey.ptr<std::uint8_t>(y) + grey.cols, img.row(y));
  return img;
}

}  // namespace

const Sequence& flow_sequence() {
  static const Sequence seq = [] {
    Sequence s;
    const std::filesystem::path dir =
        std::filesystem::path(LANDSIGHT_SHARED_DATA) / "ris-downward" / "frames";
    for (int i = 700; i < 716 && !user_frames(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%05d.png", i);
      const std::filesystem::path p = dir / name;
      const cv::Mat m = std::filesystem::exists(p) ? cv::imread(p.string(), cv::IMREAD_GRAYSCALE)
                                                   : cv::Mat();
      if (m.empty() || m.cols != 320 || m.rows != 240) {
        s.frames.clear();
        break;
      }
      s.frames.push_back(to_image(m));
    }
    if (!s.frames.empty()) {
      s.source = "ris-downward frames 700-715";
    } else {
      const FramePair& pair = frame_pair(320, 240);
      s.frames.push_back(Image::copy_of(pair.first.view()));
      s.frames.push_back(Image::copy_of(pair.second.view()));
      s.source = pair.source;
    }
    return s;
  }();
  return seq;
}

namespace {

// Empty when `backend`'s pipeline gives pipeline/scalar's corners, tracked points, fit inliers
// and eps (within fit's 1e-4 px) on the sequence's first pairs, else what differs. CPU backends
// only: their fast and lk are bit-exact with scalar, so the whole pipeline is; opencl's lk has
// a tolerance (lk/opencl checks it), under which the fit may pick other inliers.
std::string compare_with_scalar(Backend backend, const Sequence& seq) {
  FlowPipeline mine, reference;
  FlowConfig config;
  config.fast_backend = config.lk_backend = config.fit_backend = backend;
  mine.configure(seq.frames[0].shape(), config);
  reference.configure(seq.frames[0].shape(), FlowConfig{});  // every stage scalar
  for (std::size_t i = 0; i + 1 < seq.frames.size() && i < 4; ++i) {
    const FramePairFlow a = reference.process(seq.frames[i].view(), seq.frames[i + 1].view(), 1.0 / 30,
                                              std::nullopt, i);
    const FramePairFlow b = mine.process(seq.frames[i].view(), seq.frames[i + 1].view(), 1.0 / 30,
                                         std::nullopt, i);
    if (a.corners != b.corners || a.tracked != b.tracked) return "corners or tracked points differ from pipeline/scalar";
    if (a.fit.valid != b.fit.valid || a.fit.inliers_u != b.fit.inliers_u || a.fit.inliers_v != b.fit.inliers_v)
      return "fit validity or inliers differ from pipeline/scalar";
    if (!(std::abs(a.fit.eps - b.fit.eps) <= 1e-4)) return "fit eps differs from pipeline/scalar by > 1e-4 px";
  }
  return {};
}

void pipeline_backend(benchmark::State& state, Backend backend) {
  const Sequence& seq = flow_sequence();
  if (backend != Backend::scalar && backend != Backend::opencl) {
    if (const std::string why = compare_with_scalar(backend, seq); !why.empty()) {
      state.SkipWithError(why.c_str());
      return;
    }
  }
  const auto count = static_cast<std::ptrdiff_t>(seq.frames.size());
  FlowConfig config;
  config.fast_backend = config.lk_backend = config.fit_backend = backend;
  FlowPipeline pipeline;
  pipeline.configure(seq.frames[0].shape(), config);
  std::ptrdiff_t at = 0, step = 1;
  std::uint64_t frame = 0;
  // One call outside the timing: the first pair of a sequence is a discontinuity.
  pipeline.process(seq.frames[0].view(), seq.frames[1].view(), 1.0 / 30, std::nullopt, frame++);
  at = 1;
  const std::uint64_t waits_before = pipeline.device_waits();
  long tracked = 0;
  for (auto _ : state) {
    if (at + step < 0 || at + step >= count) step = -step;
    const FramePairFlow r = pipeline.process(seq.frames[static_cast<std::size_t>(at)].view(),
                                             seq.frames[static_cast<std::size_t>(at + step)].view(),
                                             1.0 / 30, std::nullopt, frame++);
    tracked += r.tracked;
    at += step;
    benchmark::DoNotOptimize(r.fit.eps);
  }
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["waits_per_frame"] =
      iterations > 0 ? static_cast<double>(pipeline.device_waits() - waits_before) / iterations : 0.0;
  state.counters["tracked"] = iterations > 0 ? static_cast<double>(tracked) / iterations : 0.0;
  state.counters["resident"] = pipeline.device_resident() ? 1 : 0;
  state.SetLabel(seq.source);
}

}  // namespace

void register_pipeline_benchmarks() {
  for (Backend b : kAllBackends) {
    if (!backend_status(b).available) continue;
    try {  // available, but does it have every flow stage?
      make_fast(b);
      make_lk(b);
      make_fit(b);
    } catch (const Error&) {
      continue;
    }
    auto* bm = benchmark::RegisterBenchmark(
        ("pipeline/" + std::string(backend_name(b)) + "/320x240").c_str(),
        [b](benchmark::State& s) { pipeline_backend(s, b); });
    bm->Unit(benchmark::kMicrosecond);
    if (b == Backend::opencl) bm->UseRealTime();
  }
}

}  // namespace landsight::bench
