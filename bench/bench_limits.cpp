// limits/peak/<isa>/<class> and limits/memory/<kernel>/<level>: this machine's limits, the
// denominators of the roofline in table.md (with --sweeps).
//
// Peak: per instruction set a backend is built for (scalar, sse41, avx2 here; neon on ARM) and
// per element type of work.h (u8, i16, f32, f64), a loop of independent dependency chains of
// the instructions the ports use, so that only the execution ports limit it: ops per call in
// the counter `ops`. What counts as an op is work.h's convention: an add, a multiply or a
// compare on one element; i16 is a subtract, a 16-bit multiply-add (pmaddwd: a multiply and an
// add per value) and a 32-bit accumulate, the texton kernels' instructions. No FMA: the avx2 ports are compiled with -mavx2 only (their
// results must equal scalar's bit for bit), so the avx2 peak is that of separate multiplies
// and adds. The scalar loops are kept scalar (no auto-vectorisation): the one-lane peak. The
// scalar port itself is compiled for the baseline (SSE2 on x86-64, NEON on the ARM presets),
// which -O3 vectorises, so table.md bounds it by the 128-bit peak (the sse41 loops use SSE2
// instructions only).
//
// Memory: STREAM's copy (a = b) and triad (a = b + s c) on double arrays, single-threaded like
// the stages, at two sizes: `cache` (three arrays of 64 KiB together 192 KiB, inside a 256 KiB
// or larger L2) and `dram` (three arrays of 32 MiB, past any L3 here). Bytes per call in the
// counter `bytes`, STREAM's convention: every array element read or written once (the extra
// line fill a write can cost is not counted).
// Each case runs 5 repetitions; table.md takes the fastest (a limit is the best the machine
// does; on a shared machine a repetition can lose its core to other work).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bench_registry.h"
#include "landsight/backend.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define LANDSIGHT_LIMITS_X86 1
#endif
#if defined(__ARM_NEON)
#include <arm_neon.h>
#define LANDSIGHT_LIMITS_NEON 1
#endif

// Keeps the scalar loops scalar, whatever -O3 would vectorise.
#if defined(__GNUC__) && !defined(__clang__)
#define LANDSIGHT_NO_VECTORIZE __attribute__((noinline, optimize("no-tree-loop-vectorize", "no-tree-slp-vectorize")))
#else
#define LANDSIGHT_NO_VECTORIZE __attribute__((noinline))
#endif

namespace landsight::bench {
namespace {

// Values the compiler cannot see, so that it cannot fold x * 1 or hoist the chains.
volatile float g_one_f = 1.0f, g_tiny_f = 1e-7f;
volatile double g_one_d = 1.0, g_tiny_d = 1e-12;
volatile int g_small_i = 3;

constexpr int kChains = 6;  // independent chains per kind: latency x ports, and few enough to stay in 16 registers
constexpr long kReps = 4096;    // loop trips per call

// ---- scalar ------------------------------------------------------------------------------
// Each trip: kChains adds and kChains multiplies (f32, f64); kChains subtract + multiply + add
// (i16 work in 32-bit registers, as the scalar port does it); 2 kChains byte adds (u8).
LANDSIGHT_NO_VECTORIZE double scalar_f32() {
  float a[kChains], m[kChains];
  const float one = g_one_f, tiny = g_tiny_f;
  for (int i = 0; i < kChains; ++i) a[i] = m[i] = 1.0f + static_cast<float>(i);
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      a[i] += tiny;
      m[i] *= one;
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += a[i] + m[i];
  return s;
}
LANDSIGHT_NO_VECTORIZE double scalar_f64() {
  double a[kChains], m[kChains];
  const double one = g_one_d, tiny = g_tiny_d;
  for (int i = 0; i < kChains; ++i) a[i] = m[i] = 1.0 + i;
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      a[i] += tiny;
      m[i] *= one;
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += a[i] + m[i];
  return s;
}
LANDSIGHT_NO_VECTORIZE double scalar_i16() {
  std::uint32_t x[kChains], acc[kChains];
  const std::uint32_t t = static_cast<std::uint32_t>(g_small_i);
  for (int i = 0; i < kChains; ++i) x[i] = acc[i] = static_cast<std::uint32_t>(i);
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      x[i] -= t;
      acc[i] += x[i] * x[i];
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += acc[i];
  return s;
}
LANDSIGHT_NO_VECTORIZE double scalar_u8() {
  std::uint8_t x[kChains], y[kChains];
  const auto t = static_cast<std::uint8_t>(g_small_i);
  for (int i = 0; i < kChains; ++i) x[i] = y[i] = static_cast<std::uint8_t>(i);
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      x[i] = static_cast<std::uint8_t>(x[i] + t);
      y[i] = static_cast<std::uint8_t>(y[i] ^ t);
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += x[i] + y[i];
  return s;
}

#if defined(LANDSIGHT_LIMITS_X86)
// ---- SSE4.1 (128-bit) and AVX2 (256-bit), the same loops --------------------------------
#define LANDSIGHT_X86_PEAKS(ISA, TARGET, PS, PD, SI, SET1PS, SET1PD, SET1EPI16, ADDPS, MULPS, ADDPD, \
                            MULPD, SUB16, MADD16, ADD32, ADDSU8, SUBSU8, CVTSS, CVTSD, CVTSI)       \
  __attribute__((noinline, target(TARGET))) double ISA##_f32() {                                   \
    PS a[kChains], m[kChains];                                                                      \
    const PS one = SET1PS(g_one_f), tiny = SET1PS(g_tiny_f);                                        \
    for (int i = 0; i < kChains; ++i) a[i] = m[i] = SET1PS(1.0f + static_cast<float>(i));           \
    for (long r = 0; r < kReps; ++r)                                                                \
      for (int i = 0; i < kChains; ++i) {                                                           \
        a[i] = ADDPS(a[i], tiny);                                                                   \
        m[i] = MULPS(m[i], one);                                                                    \
      }                                                                                             \
    double s = 0;                                                                                   \
    for (int i = 0; i < kChains; ++i) s += CVTSS(ADDPS(a[i], m[i]));                                \
    return s;                                                                                       \
  }                                                                                                 \
  __attribute__((noinline, target(TARGET))) double ISA##_f64() {                                   \
    PD a[kChains], m[kChains];                                                                      \
    const PD one = SET1PD(g_one_d), tiny = SET1PD(g_tiny_d);                                        \
    for (int i = 0; i < kChains; ++i) a[i] = m[i] = SET1PD(1.0 + i);                                \
    for (long r = 0; r < kReps; ++r)                                                                \
      for (int i = 0; i < kChains; ++i) {                                                           \
        a[i] = ADDPD(a[i], tiny);                                                                   \
        m[i] = MULPD(m[i], one);                                                                    \
      }                                                                                             \
    double s = 0;                                                                                   \
    for (int i = 0; i < kChains; ++i) s += CVTSD(ADDPD(a[i], m[i]));                                \
    return s;                                                                                       \
  }                                                                                                 \
  __attribute__((noinline, target(TARGET))) double ISA##_i16() {                                   \
    SI x[kChains], acc[kChains];                                                                    \
    const SI t = SET1EPI16(static_cast<short>(g_small_i));                                          \
    for (int i = 0; i < kChains; ++i) x[i] = acc[i] = SET1EPI16(static_cast<short>(i));             \
    for (long r = 0; r < kReps; ++r)                                                                \
      for (int i = 0; i < kChains; ++i) {                                                           \
        x[i] = SUB16(x[i], t);                                                                      \
        acc[i] = ADD32(acc[i], MADD16(x[i], x[i]));                                                 \
      }                                                                                             \
    double s = 0;                                                                                   \
    for (int i = 0; i < kChains; ++i) s += CVTSI(acc[i]);                                           \
    return s;                                                                                       \
  }                                                                                                 \
  __attribute__((noinline, target(TARGET))) double ISA##_u8() {                                    \
    SI x[kChains], y[kChains];                                                                      \
    const SI t = SET1EPI16(static_cast<short>(g_small_i));                                          \
    for (int i = 0; i < kChains; ++i) x[i] = y[i] = SET1EPI16(static_cast<short>(i));               \
    for (long r = 0; r < kReps; ++r)                                                                \
      for (int i = 0; i < kChains; ++i) {                                                           \
        x[i] = ADDSU8(x[i], t);                                                                     \
        y[i] = SUBSU8(y[i], t);                                                                     \
      }                                                                                             \
    double s = 0;                                                                                   \
    for (int i = 0; i < kChains; ++i) s += CVTSI(x[i]) + CVTSI(y[i]);                               \
    return s;                                                                                       \
  }

__attribute__((target("sse4.1"))) inline float sse_first_ps(__m128 v) { return _mm_cvtss_f32(v); }
__attribute__((target("sse4.1"))) inline double sse_first_pd(__m128d v) { return _mm_cvtsd_f64(v); }
__attribute__((target("sse4.1"))) inline int sse_first_si(__m128i v) { return _mm_cvtsi128_si32(v); }
__attribute__((target("avx2"))) inline float avx_first_ps(__m256 v) { return _mm256_cvtss_f32(v); }
__attribute__((target("avx2"))) inline double avx_first_pd(__m256d v) { return _mm256_cvtsd_f64(v); }
__attribute__((target("avx2"))) inline int avx_first_si(__m256i v) { return _mm256_cvtsi256_si32(v); }

LANDSIGHT_X86_PEAKS(sse41, "sse4.1", __m128, __m128d, __m128i, _mm_set1_ps, _mm_set1_pd, _mm_set1_epi16,
                    _mm_add_ps, _mm_mul_ps, _mm_add_pd, _mm_mul_pd, _mm_sub_epi16, _mm_madd_epi16,
                    _mm_add_epi32, _mm_adds_epu8, _mm_subs_epu8, sse_first_ps, sse_first_pd, sse_first_si)
LANDSIGHT_X86_PEAKS(avx2, "avx2", __m256, __m256d, __m256i, _mm256_set1_ps, _mm256_set1_pd,
                    _mm256_set1_epi16, _mm256_add_ps, _mm256_mul_ps, _mm256_add_pd, _mm256_mul_pd,
                    _mm256_sub_epi16, _mm256_madd_epi16, _mm256_add_epi32, _mm256_adds_epu8,
                    _mm256_subs_epu8, avx_first_ps, avx_first_pd, avx_first_si)
#undef LANDSIGHT_X86_PEAKS
#endif

#if defined(LANDSIGHT_LIMITS_NEON)
// ---- NEON (128-bit) -------------------------------------------------------------------
__attribute__((noinline)) double neon_f32() {
  float32x4_t a[kChains], m[kChains];
  const float32x4_t one = vdupq_n_f32(g_one_f), tiny = vdupq_n_f32(g_tiny_f);
  for (int i = 0; i < kChains; ++i) a[i] = m[i] = vdupq_n_f32(1.0f + static_cast<float>(i));
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      a[i] = vaddq_f32(a[i], tiny);
      m[i] = vmulq_f32(m[i], one);
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += vgetq_lane_f32(vaddq_f32(a[i], m[i]), 0);
  return s;
}
#if defined(__aarch64__)
__attribute__((noinline)) double neon_f64() {
  float64x2_t a[kChains], m[kChains];
  const float64x2_t one = vdupq_n_f64(g_one_d), tiny = vdupq_n_f64(g_tiny_d);
  for (int i = 0; i < kChains; ++i) a[i] = m[i] = vdupq_n_f64(1.0 + i);
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      a[i] = vaddq_f64(a[i], tiny);
      m[i] = vmulq_f64(m[i], one);
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += vgetq_lane_f64(vaddq_f64(a[i], m[i]), 0);
  return s;
}
#endif
// 8 values per trip and chain: subtract, then the two halves' multiply-accumulate into 32 bits.
__attribute__((noinline)) double neon_i16() {
  int16x8_t x[kChains];
  int32x4_t acc[kChains];
  const int16x8_t t = vdupq_n_s16(static_cast<std::int16_t>(g_small_i));
  for (int i = 0; i < kChains; ++i) {
    x[i] = vdupq_n_s16(static_cast<std::int16_t>(i));
    acc[i] = vdupq_n_s32(i);
  }
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      x[i] = vsubq_s16(x[i], t);
      acc[i] = vmlal_s16(acc[i], vget_low_s16(x[i]), vget_low_s16(x[i]));
      acc[i] = vmlal_s16(acc[i], vget_high_s16(x[i]), vget_high_s16(x[i]));
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += vgetq_lane_s32(acc[i], 0);
  return s;
}
__attribute__((noinline)) double neon_u8() {
  uint8x16_t x[kChains], y[kChains];
  const uint8x16_t t = vdupq_n_u8(static_cast<std::uint8_t>(g_small_i));
  for (int i = 0; i < kChains; ++i) x[i] = y[i] = vdupq_n_u8(static_cast<std::uint8_t>(i));
  for (long r = 0; r < kReps; ++r)
    for (int i = 0; i < kChains; ++i) {
      x[i] = vqaddq_u8(x[i], t);
      y[i] = vqsubq_u8(y[i], t);
    }
  double s = 0;
  for (int i = 0; i < kChains; ++i) s += vgetq_lane_u8(x[i], 0) + vgetq_lane_u8(y[i], 0);
  return s;
}
#endif

struct Peak {
  const char* cls;
  double (*kernel)();
  double ops_per_call;
};

// ops per call: trips x chains x (ops per chain and trip) x lanes.
std::vector<Peak> peaks_of(Backend isa) {
  constexpr double n = static_cast<double>(kReps) * kChains;
  switch (isa) {
    case Backend::scalar:
      return {{"f32", scalar_f32, n * 2}, {"f64", scalar_f64, n * 2}, {"i16", scalar_i16, n * 3},
              {"u8", scalar_u8, n * 2}};
#if defined(LANDSIGHT_LIMITS_X86)
    case Backend::sse41:
      return {{"f32", sse41_f32, n * 2 * 4}, {"f64", sse41_f64, n * 2 * 2}, {"i16", sse41_i16, n * 3 * 8},
              {"u8", sse41_u8, n * 2 * 16}};
    case Backend::avx2:
      return {{"f32", avx2_f32, n * 2 * 8}, {"f64", avx2_f64, n * 2 * 4}, {"i16", avx2_i16, n * 3 * 16},
              {"u8", avx2_u8, n * 2 * 32}};
#endif
#if defined(LANDSIGHT_LIMITS_NEON)
    case Backend::neon:
      return {{"f32", neon_f32, n * 2 * 4},
#if defined(__aarch64__)
              {"f64", neon_f64, n * 2 * 2},
#else
              {"f64", scalar_f64, n * 2},  // ARMv7 NEON has no double lanes: VFP, one at a time
#endif
              {"i16", neon_i16, n * 3 * 8}, {"u8", neon_u8, n * 2 * 16}};
#endif
    default:
      return {};
  }
}

void peak(benchmark::State& state, const Peak& p) {
  for (auto _ : state) benchmark::DoNotOptimize(p.kernel());
  state.counters["ops"] = p.ops_per_call;
}

struct Streams {
  std::vector<double> a, b, c;
};

void memory(benchmark::State& state, bool triad, std::size_t n) {
  Streams s{std::vector<double>(n, 1.0), std::vector<double>(n, 2.0), std::vector<double>(n, 0.5)};
  const double k = 3.0;
  for (auto _ : state) {
    double* a = s.a.data();
    const double* b = s.b.data();
    const double* c = s.c.data();
    if (triad) {
      for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + k * c[i];
    } else {
      for (std::size_t i = 0; i < n; ++i) a[i] = b[i];
    }
    benchmark::DoNotOptimize(a);
    benchmark::ClobberMemory();
  }
  state.counters["bytes"] = static_cast<double>(n) * sizeof(double) * (triad ? 3.0 : 2.0);
}

}  // namespace

void register_limit_benchmarks() {
  for (Backend isa : {Backend::scalar, Backend::sse41, Backend::avx2, Backend::neon}) {
    if (!backend_status(isa).available) continue;
    for (const Peak& p : peaks_of(isa)) {
      benchmark::RegisterBenchmark(("limits/peak/" + std::string(backend_name(isa)) + "/" + p.cls).c_str(),
                                   [p](benchmark::State& s) { peak(s, p); })
          ->Unit(benchmark::kMicrosecond)
          ->Repetitions(5)
          ->MinTime(0.05);
    }
  }
  for (bool triad : {false, true}) {
    for (auto [level, n] : {std::pair{"cache", std::size_t{8192}}, std::pair{"dram", std::size_t{4} << 20}}) {
      benchmark::RegisterBenchmark(
          ("limits/memory/" + std::string(triad ? "triad" : "copy") + "/" + level).c_str(),
          [triad, n = n](benchmark::State& s) { memory(s, triad, n); })
          ->Unit(benchmark::kMicrosecond)
          ->Repetitions(5)
          ->MinTime(0.1);
    }
  }
}

}  // namespace landsight::bench
