// ssl/<phase>/320x240: one frame of the self-supervised loop (paper settings: 25 corners, 25
// texton patches) on real frames, alternating two consecutive frames; FAST on the fastest
// available backend.
//  - learning: flow (FAST + LK + fit) for eps*, one texton histogram, the sample stored; the
//    dictionary is already learned and min_samples is out of reach, so the phase never changes.
//  - appearance: the histogram, eps-hat, and a 3x3 grid of per-cell histograms for landing.
// Checked first: the phase is the intended one and the outputs are finite.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "bench_appearance_data.h"
#include "bench_frames.h"
#include "bench_registry.h"
#include "landsight/ssl_loop.h"

namespace landsight::bench {
namespace {

SslFrame make_frame(const Image& grey, const Image& colour, std::int64_t number) {
  SslFrame f;
  f.grey = grey.view();
  f.appearance = colour.view();
  f.number = number;
  f.dt = 1.0 / 60;
  f.height = 1.5;
  f.speed = 1.0;
  f.position = std::array<double, 3>{0.0, 0.0, 1.5};
  return f;
}

void ssl_frame(benchmark::State& state, SslPhase phase) {
  const FramePair& pair = frame_pair(320, 240);
  const AppearanceData& d = appearance_data(320, 240);
  SslParams params;
  params.dictionary.format = PixelFormat::bgr;
  params.dictionary_frames = 1;
  params.min_samples = 1 << 30;  // never switch
  FlowConfig flow;
  // The fastest available FAST backend, as a board would run it (lk and fit are scalar-only).
  for (Backend b : {Backend::avx2, Backend::sse41, Backend::neon}) {
    if (backend_status(b).available) {
      flow.fast_backend = b;
      break;
    }
  }
  state.SetLabel("fast/" + std::string(backend_name(flow.fast_backend)));
  std::optional<Model> model;
  if (phase == SslPhase::appearance) {
    Model m;
    m.dictionary = d.dictionary;
    m.regression = d.regression;
    m.params.format = PixelFormat::bgr;
    m.params.patches_per_image = params.texton_patches;
    model = m;
  }
  SelfSupervisedLoop loop;
  loop.configure(pair.first.shape(), flow, params, model);
  std::int64_t n = 0;
  const Image* grey[2] = {&pair.first, &pair.second};
  SslDecision last;
  for (int i = 0; i < 4; ++i, ++n) last = loop.process(make_frame(*grey[n % 2], d.colour, n));
  if (last.phase != phase || !std::isfinite(last.eps_hat) || (phase == SslPhase::learning && !last.flow_valid)) {
    state.SkipWithError("loop not in the intended phase, or non-finite output");
    return;
  }
  for (auto _ : state) {
    last = loop.process(make_frame(*grey[n % 2], d.colour, n));
    ++n;
    benchmark::DoNotOptimize(last.eps_hat);
  }
}

}  // namespace

void register_ssl_benchmarks() {
  benchmark::RegisterBenchmark("ssl/learning/320x240",
                               [](benchmark::State& s) { ssl_frame(s, SslPhase::learning); })
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("ssl/appearance/320x240",
                               [](benchmark::State& s) { ssl_frame(s, SslPhase::appearance); })
      ->Unit(benchmark::kMicrosecond);
}

}  // namespace landsight::bench
