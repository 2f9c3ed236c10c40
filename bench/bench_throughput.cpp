// throughput/flow/<auto|scalar>/320x240/<N>streams and throughput/judge/<auto|scalar>/...
// (with --sweeps): N streams side by side in N threads, 1, 2 and nproc of them, each with its
// own pipeline object (the rule of README "Thread safety": one object per thread).
//  - flow: FlowPipeline::process() over the benchmark sequence, forth and back as
//    pipeline/<backend>/320x240 visits it, kFlowFrames frame pairs per stream and iteration;
//  - judge: the texton work of judging a still image with a 3x3 grid (25 patches for the whole
//    image and for each cell, one TextonBatch run, ten eps-hats), kJudgeFrames per stream.
// auto: every stage on the backend `auto` picks here (the label names them); scalar: the
// reference. Wall-clock time per iteration (the threads start and join inside it, a few tens
// of microseconds against milliseconds of work); counter `frames` = frames of all streams per
// iteration, so frames per second = frames / time (table.md). Checked first: every stream's
// result on the first frame pair equals that of the same pipeline run alone.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "bench_sequence.h"
#include "landsight/backend.h"
#include "landsight/flow_pipeline.h"
#include "landsight/judge.h"
#include "landsight/landing.h"

namespace landsight::bench {
namespace {

constexpr int kFlowFrames = 16;
constexpr int kJudgeFrames = 64;

template <typename Body>
void in_threads(int n, const Body& body) {
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(n));
  for (int t = 0; t < n; ++t) threads.emplace_back([&body, t] { body(t); });
  for (auto& t : threads) t.join();
}

struct Stream {
  FlowPipeline pipeline;
  std::ptrdiff_t at = 1, step = 1;
  std::uint64_t frame = 0;
};

void flow_streams(benchmark::State& state, BackendRequest request, int n) {
  const Sequence& seq = flow_sequence();
  const auto count = static_cast<std::ptrdiff_t>(seq.frames.size());
  FlowConfig config;
  config.fast_backend = resolve_backend(request, "fast");
  config.lk_backend = resolve_backend(request, "lk");
  config.fit_backend = resolve_backend(request, "fit");
  std::vector<Stream> streams(static_cast<std::size_t>(n));
  for (Stream& s : streams) s.pipeline.configure(seq.frames[0].shape(), config);
  // The first pair, alone and then in every stream at once: the same result.
  FlowPipeline alone;
  alone.configure(seq.frames[0].shape(), config);
  const FramePairFlow want = alone.process(seq.frames[0].view(), seq.frames[1].view(), 1.0 / 30, std::nullopt, 0);
  std::vector<FitResult> got(streams.size());
  in_threads(n, [&](int t) {
    Stream& s = streams[static_cast<std::size_t>(t)];
    got[static_cast<std::size_t>(t)] =
        s.pipeline.process(seq.frames[0].view(), seq.frames[1].view(), 1.0 / 30, std::nullopt, s.frame++).fit;
  });
  for (const FitResult& r : got) {
    if (r.valid != want.fit.valid || r.inliers_u != want.fit.inliers_u || r.inliers_v != want.fit.inliers_v ||
        r.pu != want.fit.pu || r.pv != want.fit.pv || r.eps != want.fit.eps) {
      state.SkipWithError("a stream's fit differs from the same pipeline run alone");
      return;
    }
  }
  for (auto _ : state) {
    in_threads(n, [&](int t) {
      Stream& s = streams[static_cast<std::size_t>(t)];
      for (int k = 0; k < kFlowFrames; ++k) {
        if (s.at + s.step < 0 || s.at + s.step >= count) s.step = -s.step;
        const FramePairFlow r = s.pipeline.process(seq.frames[static_cast<std::size_t>(s.at)].view(),
                                                   seq.frames[static_cast<std::size_t>(s.at + s.step)].view(),
                                                   1.0 / 30, std::nullopt, s.frame++);
        s.at += s.step;
        benchmark::DoNotOptimize(r.fit.eps);
      }
    });
  }
  state.counters["frames"] = static_cast<double>(n) * kFlowFrames;
  state.counters["streams"] = n;
  state.SetLabel("fast=" + std::string(backend_name(config.fast_backend)) + " lk=" +
                 std::string(backend_name(config.lk_backend)) + " fit=" +
                 std::string(backend_name(config.fit_backend)));
}

struct JudgeInput {
  std::vector<PatchPosition> positions;  // whole image (seed 1), then cell i (seed 2 + i)
  std::vector<std::size_t> sizes;
};

JudgeInput judge_input(const ImageView& image, int patch_size, int patches) {
  std::vector<CellRect> rects = {{0, 0, image.width, image.height}};
  for (const CellRect& r : grid_cells(image.width, image.height, 3, 3)) rects.push_back(r);
  JudgeInput in;
  in.positions.resize(rects.size() * static_cast<std::size_t>(patches));
  in.sizes.assign(rects.size(), static_cast<std::size_t>(patches));
  for (std::size_t i = 0; i < rects.size(); ++i)
    draw_patch_positions(rects[i].x, rects[i].y, rects[i].width, rects[i].height, patch_size, 1 + i,
                         std::span<PatchPosition>(in.positions)
                             .subspan(i * static_cast<std::size_t>(patches), static_cast<std::size_t>(patches)));
  return in;
}

void judge_streams(benchmark::State& state, BackendRequest request, int n) {
  const AppearanceData& d = appearance_data(320, 240);
  const ImageView image = d.colour.view();
  const JudgeInput in = judge_input(image, d.dictionary.patch_size, 25);
  const Backend backend = resolve_backend(request, "texton");
  const std::size_t hist_size = in.sizes.size() * static_cast<std::size_t>(d.dictionary.textons);
  std::vector<TextonBatch> batches;
  std::vector<std::vector<float>> hists(static_cast<std::size_t>(n), std::vector<float>(hist_size));
  for (int t = 0; t < n; ++t) {
    batches.emplace_back(backend);
    batches.back().configure({image.width, image.height}, d.dictionary, static_cast<int>(in.positions.size()));
  }
  TextonBatch alone(Backend::scalar);
  alone.configure({image.width, image.height}, d.dictionary, static_cast<int>(in.positions.size()));
  std::vector<float> want(hist_size);
  alone.run(image, in.positions, in.sizes, want);
  in_threads(n, [&](int t) {
    batches[static_cast<std::size_t>(t)].run(image, in.positions, in.sizes, hists[static_cast<std::size_t>(t)]);
  });
  for (const auto& h : hists) {
    if (h != want) {
      state.SkipWithError("a stream's histograms differ from texton/scalar's");
      return;
    }
  }
  const auto textons = static_cast<std::size_t>(d.dictionary.textons);
  for (auto _ : state) {
    in_threads(n, [&](int t) {
      std::vector<float>& h = hists[static_cast<std::size_t>(t)];
      for (int k = 0; k < kJudgeFrames; ++k) {
        batches[static_cast<std::size_t>(t)].run(image, in.positions, in.sizes, h);
        double sum = 0;
        for (std::size_t g = 0; g < in.sizes.size(); ++g)
          sum += d.regression.predict(std::span<const float>(h).subspan(g * textons, textons));
        benchmark::DoNotOptimize(sum);
      }
    });
  }
  state.counters["frames"] = static_cast<double>(n) * kJudgeFrames;
  state.counters["streams"] = n;
  state.SetLabel("texton=" + std::string(backend_name(backend)));
}

}  // namespace

void register_throughput_benchmarks() {
  std::vector<int> counts = {1, 2, static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))};
  std::sort(counts.begin(), counts.end());
  counts.erase(std::unique(counts.begin(), counts.end()), counts.end());
  for (const char* what : {"flow", "judge"}) {
    for (BackendRequest request : {kAutoBackend, BackendRequest{Backend::scalar}}) {
      for (int n : counts) {
        const std::string name = "throughput/" + std::string(what) + "/" + backend_request_name(request) +
                                 "/320x240/" + std::to_string(n) + "streams";
        const bool flow = what[0] == 'f';
        benchmark::RegisterBenchmark(name.c_str(),
                                     [flow, request, n](benchmark::State& s) {
                                       flow ? flow_streams(s, request, n) : judge_streams(s, request, n);
                                     })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Repetitions(3)
            ->MinTime(0.2);
      }
    }
  }
}

}  // namespace landsight::bench
