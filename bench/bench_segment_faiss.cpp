// faiss/segment/320x240/exact: the peer of segment/<backend>/320x240/exact. faiss's brute-force
// exact search (IndexFlatL2, k = 1, one OpenMP thread) labels the same 74,025 patch positions of
// the same frame with the same dictionary (bench_appearance_data.h: 6x6x3 patches, 30 textons;
// .../exact/50-textons: the landsight preset's 50, beside segment/<backend>/.../exact/50-textons).
//
// What each side's timed part holds (compare like with like):
//  - segment/<backend>/.../exact times SegmentStage::run(): it reads the 8-bit image itself (its
//    patch extraction is part of the label grid's row pipeline), labels every position, and then
//    builds the integral image and the window map.
//  - this case times IndexFlatL2::search() only: the float patch vectors of every position
//    (patch rows concatenated, channels interleaved: the dictionary's layout) are built once,
//    outside the timed loop, and no map is made. So faiss is given strictly less work, and the
//    ratio faiss / landsight is a lower bound of the speed-up on equal work.
// Checked first: faiss's labels equal segment/scalar's label grid at every position, except
// where the two textons are at exactly the same distance (a tie; both sides' distances are exact
// integers here: values 0..255, sums below 2^24, so float loses nothing). A mismatch is an
// error instead of a time.
//
// faiss searches more than 20 queries with BLAS (sgemm): its speed is that of the BLAS library
// it was linked with, recorded in the context as faiss.blas. Debian's default libblas.so.3 is
// the reference (netlib) implementation; with OpenBLAS installed as the alternative the search
// is about 10x faster (measured); OpenBLAS is then held to one thread as well
// (openblas_set_num_threads(1), found at run time, before any case runs).
//
// Measured (x86-64-epyc-2core: 2 vCPUs of a shared AMD EPYC, faiss 1.7.3 from Debian 12; CPU
// time, medians of 5 repetitions; each pair of figures from one run of
// `landsight_bench --benchmark_filter=segment/.*exact --benchmark_repetitions=5`):
//   faiss on the reference BLAS (the default):  faiss 271 ms, best CPU backend (sse41) 4.65 ms:
//     58x;
//   faiss on OpenBLAS 0.3.21 (OPENBLAS_NUM_THREADS=1, libblas.so.3 from libopenblas0-pthread):
//     faiss 40.4 ms, best CPU backend (avx2) 4.43 ms: 9.1x (a loaded machine); on the same
//     machine quiet (load 1.6): faiss 21.8 ms, avx2 1.98 ms: 11.0x; again (load 0.9,
//     results/x86-64-epyc-2core): faiss 22.75 ms, avx2 1.98 ms: 11.5x; the latest run there:
//     faiss 20.60 ms, avx2 1.85 ms: 11.1x, and with the landsight preset's 50 textons faiss
//     27.64 ms, avx2 2.89 ms: 9.6x (faiss's sgemm gains with more centroids; landsight's bounds
//     take a second lane group).
//   On a Zen 5 EPYC (x86-64-epyc-zen5-2core, repetitions interleaved), avx512: faiss 15.30 ms,
//     avx512 1.00 ms, avx2 1.58 ms: 15.2x; 50 textons faiss 20.38 ms, avx512 1.33 ms: 15.3x.
//     Runs with each case's repetitions back to back gave 14.9x-17.9x for the same pair as the
//     machine's speed changed.
//   With avx512's exact distances by byte products (e6d1cf9, the same machine on a slower day,
//     every stage 1.2-1.4x slower than before): faiss 19.54 ms, avx512 1.11 ms: 17.7x; 50
//     textons faiss 22.73 ms, avx512 1.47 ms: 15.4x (results/x86-64-epyc-zen5-2core). Four
//     more runs of the pair, repetitions interleaved: 16.8x-17.1x, and 15.0x-16.0x at 50.
// The second is the fair peer (an optimised sgemm) and is short of 16x at AVX2: landsight's label grid
// costs per position one 12 x 32 int16 matrix-vector product for the bounds (24 pmaddwd at
// AVX2), one 108-value dot product for the first texton (7 pmaddwd) and ~0.5 more for the
// survivors, i.e. ~35 multiply instructions against faiss's 30 x 108 float multiply-adds.
// Profiled (perf, AVX2, this frame): the label rows 76 % of the time (the bounds and the first
// texton's choice 46 % of that, its exact distance 17 %, the pruning 6 %, the survivors 30 %:
// 0.47 per position, none at 70 % of them), the row preparation 14 %, integral image and map
// 3 %. The first texton (smallest bound) is the nearest at 95 % of positions.
#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <faiss/IndexFlat.h>
#include <omp.h>

#include <climits>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_appearance_data.h"
#include "bench_registry.h"
#include "landsight/segment.h"

// The Fortran BLAS entry point faiss calls, only to find the library that provides it.
extern "C" int sgemm_(const char*, const char*, const int*, const int*, const int*, const float*,
                      const float*, const int*, const float*, const int*, const float*, float*,
                      const int*);

namespace landsight::bench {
namespace {

// OpenBLAS's own thread control, looked up at run time: present only when the BLAS alternative
// is OpenBLAS. The peer must be one thread, and OpenBLAS starts one per core unless told.
// Returns the thread count the library reports afterwards, or 0 when it is not OpenBLAS.
int hold_openblas_to_one_thread() {
  using SetThreads = void (*)(int);
  using GetThreads = int (*)();
  auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (set == nullptr || get == nullptr) return 0;
  set(1);
  return get();
}

std::string blas_library() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&sgemm_), &info) == 0 || info.dli_fname == nullptr) {
    return "unknown";
  }
  char resolved[PATH_MAX];
  return realpath(info.dli_fname, resolved) != nullptr ? resolved : info.dli_fname;
}

void faiss_exact(benchmark::State& state, int w, int h, int textons) {
  omp_set_num_threads(1);
  const AppearanceData& d = appearance_data(w, h, textons);
  const TextonDictionary& dict = d.dictionary;
  const int p = dict.patch_size, ch = dict.channels();
  const int cols = w - p + 1, rows = h - p + 1, dim = static_cast<int>(dict.texton_length());
  const std::size_t positions = static_cast<std::size_t>(cols) * rows;

  // The reference: scalar's exact label grid of the same frame.
  auto stage = make_segment(Backend::scalar);
  SegmentParams params;
  params.mode = SegmentMode::exact;
  stage->configure(d.colour.shape(), dict, d.regression, params);
  std::vector<float> map(static_cast<std::size_t>(stage->grid().rows) * stage->grid().cols);
  stage->run(d.colour.view(), map);
  const auto ref = stage->labels();

  std::vector<float> queries(positions * dim);
  const ImageView image = d.colour.view();
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      float* q = queries.data() + (static_cast<std::size_t>(y) * cols + x) * dim;
      for (int r = 0; r < p; ++r) {
        const std::uint8_t* src = image.row(y + r) + static_cast<std::ptrdiff_t>(x) * ch;
        for (int j = 0; j < p * ch; ++j) *q++ = src[j];
      }
    }
  }
  faiss::IndexFlatL2 index(dim);
  index.add(dict.textons, dict.values.data());
  std::vector<float> distances(positions);
  std::vector<faiss::Index::idx_t> labels(positions);
  index.search(static_cast<faiss::Index::idx_t>(positions), queries.data(), 1, distances.data(),
               labels.data());

  // Exact integer squared distance, for telling ties from errors.
  auto dist = [&](std::size_t pos, int k) {
    const float* q = queries.data() + pos * dim;
    const float* t = dict.values.data() + static_cast<std::size_t>(k) * dim;
    std::int64_t s = 0;
    for (int i = 0; i < dim; ++i) {
      const auto e = static_cast<std::int64_t>(q[i]) - static_cast<std::int64_t>(t[i]);
      s += e * e;
    }
    return s;
  };
  std::size_t ties = 0;
  for (std::size_t i = 0; i < positions; ++i) {
    const int a = static_cast<int>(labels[i]), b = ref[i];
    if (a == b) continue;
    if (a < 0 || a >= dict.textons || dist(i, a) != dist(i, b)) {
      state.SkipWithError(("faiss label differs from segment/scalar at position " +
                           std::to_string(i) + " (not a tie)")
                              .c_str());
      return;
    }
    ++ties;
  }

  for (auto _ : state) {
    index.search(static_cast<faiss::Index::idx_t>(positions), queries.data(), 1, distances.data(),
                 labels.data());
    benchmark::DoNotOptimize(labels.data());
  }
  state.counters["ties"] = static_cast<double>(ties);
  state.counters["positions/s"] = benchmark::Counter(static_cast<double>(positions),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

void register_segment_faiss_benchmarks() {
  benchmark::AddCustomContext("faiss.threads", "1 (omp_set_num_threads)");
  const int openblas_threads = hold_openblas_to_one_thread();
  benchmark::AddCustomContext(
      "faiss.blas", blas_library() + (openblas_threads > 0
                                          ? ", OpenBLAS threads " + std::to_string(openblas_threads)
                                          : std::string()));
  benchmark::RegisterBenchmark("faiss/segment/320x240/exact",
                               [](benchmark::State& s) { faiss_exact(s, 320, 240, 30); })
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("faiss/segment/320x240/exact/50-textons",
                               [](benchmark::State& s) { faiss_exact(s, 320, 240, 50); })
      ->Unit(benchmark::kMillisecond);
}

}  // namespace landsight::bench
