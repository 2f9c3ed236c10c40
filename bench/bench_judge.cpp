// judge/<backend>/320x240/3x3grid/<K>patches: the texton work of judging a still image with a
// 3x3 grid (what `landsight predict --grid 3x3` and the hovering loop compute): the whole image's
// K patches and every cell's K in one texton run (TextonBatch, as judge_frame and the loop use
// it), then the ten eps-hats, on real colour frames, for every texton backend available here.
// judge/<backend>/320x240/3x3grid/every_position[/50-textons]: judge_frame itself judging every patch
// position (ssl.judge = every_position, the landsight preset's) with the segment stage of
// <backend>: the label grid, the ten histograms counted from it, the entropy's K = 250 positions
// read off it, the eps-hats and the landing choice; judge_frame configures its stage on every
// call, and that is included (the loop configures once).
// judge-per-group/...: the same ten histograms with one stage run each (the way they were
// computed before batching), to show what batching saves; on OpenCL each run is one queue round
// trip.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "landsight/judge.h"

namespace landsight::bench {
namespace {

Model bench_model(int patches, int textons = 30) {
  const AppearanceData& d = appearance_data(320, 240, textons);
  Model m;
  m.dictionary = d.dictionary;
  m.regression = d.regression;
  m.params.format = PixelFormat::bgr;
  m.params.patches_per_image = patches;
  m.params.roughness_threshold = 0.2;
  return m;
}

// The ten groups' positions (whole image, seed 1; cell i, seed 2 + i), back to back.
std::vector<PatchPosition> group_positions(const ImageView& image, int p, int patches,
                                           std::vector<CellRect>& rects) {
  rects = {{0, 0, image.width, image.height}};
  for (const CellRect& r : grid_cells(image.width, image.height, 3, 3)) rects.push_back(r);
  std::vector<PatchPosition> positions(rects.size() * static_cast<std::size_t>(patches));
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const CellRect& r = rects[i];
    draw_patch_positions(r.x, r.y, r.width, r.height, p, 1 + i,
                         std::span<PatchPosition>(positions).subspan(i * static_cast<std::size_t>(patches),
                                                                     static_cast<std::size_t>(patches)));
  }
  return positions;
}

void judge_batched(benchmark::State& state, Backend backend, int patches) {
  const Model model = bench_model(patches);
  const ImageView image = appearance_data(320, 240).colour.view();
  std::vector<CellRect> rects;
  const std::vector<PatchPosition> positions =
      group_positions(image, model.dictionary.patch_size, patches, rects);
  const std::vector<std::size_t> sizes(rects.size(), static_cast<std::size_t>(patches));
  const auto textons = static_cast<std::size_t>(model.dictionary.textons);
  std::vector<float> histograms(rects.size() * textons);
  TextonBatch batch(backend);
  batch.configure({image.width, image.height}, model.dictionary, static_cast<int>(positions.size()));
  for (auto _ : state) {
    batch.run(image, positions, sizes, histograms);
    double sum = 0;
    for (std::size_t i = 0; i < rects.size(); ++i) {
      sum += model.regression.predict(std::span<const float>(histograms).subspan(i * textons, textons));
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["patches"] = 10.0 * patches;
}

void judge_per_group(benchmark::State& state, Backend backend, int patches) {
  const Model model = bench_model(patches);
  const ImageView image = appearance_data(320, 240).colour.view();
  std::vector<CellRect> rects;
  const std::vector<PatchPosition> all = group_positions(image, model.dictionary.patch_size, patches, rects);
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(patches));
  std::vector<float> histogram(static_cast<std::size_t>(model.dictionary.textons));
  auto stage = make_texton(backend);
  stage->configure({image.width, image.height}, model.dictionary, patches);
  for (auto _ : state) {
    double sum = 0;
    for (std::size_t i = 0; i < rects.size(); ++i) {
      stage->run(image, std::span<const PatchPosition>(all).subspan(i * labels.size(), labels.size()),
                 labels, histogram);
      sum += model.regression.predict(histogram);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["patches"] = 10.0 * patches;
}

void judge_every_position(benchmark::State& state, Backend backend, int textons) {
  const Model model = bench_model(250, textons);
  const ImageView image = appearance_data(320, 240, textons).colour.view();
  JudgeParams p;
  p.every_position = true;
  p.grid_rows = 3;
  p.grid_cols = 3;
  p.segment_backend = backend;
  std::size_t patches = 0;
  for (auto _ : state) {
    const FrameJudgement j = judge_frame(model, image, p);
    patches = j.whole.patches;
    benchmark::DoNotOptimize(j.landing);
  }
  state.counters["patches"] = static_cast<double>(patches);
}

}  // namespace

void register_judge_benchmarks() {
  for (Backend b : stage_ports("segment")) {
    if (!backend_status(b).available) continue;
    for (int textons : {30, 50}) {  // the bench's dictionary; the landsight preset's
      std::string name = "judge/";
      name.append(backend_name(b)).append("/320x240/3x3grid/every_position");
      if (textons != 30) name.append("/").append(std::to_string(textons)).append("-textons");
      auto* bm = benchmark::RegisterBenchmark(name.c_str(),
          [b, textons](benchmark::State& s) { judge_every_position(s, b, textons); });
      bm->Unit(benchmark::kMicrosecond);
      if (b == Backend::opencl) bm->UseRealTime();
    }
  }
  for (Backend b : stage_ports("texton")) {
    if (!backend_status(b).available) continue;
    for (int k : {25, 100, 250, 1000}) {
      const std::string tail = std::string(backend_name(b)) + "/320x240/3x3grid/" + std::to_string(k) + "patches";
      auto* batched = benchmark::RegisterBenchmark(("judge/" + tail).c_str(),
                                                   [b, k](benchmark::State& s) { judge_batched(s, b, k); });
      auto* per_group = benchmark::RegisterBenchmark(("judge-per-group/" + tail).c_str(),
                                                     [b, k](benchmark::State& s) { judge_per_group(s, b, k); });
      for (auto* bm : {batched, per_group}) {
        bm->Unit(benchmark::kMicrosecond);
        if (b == Backend::opencl) bm->UseRealTime();
      }
    }
  }
}

}  // namespace landsight::bench
