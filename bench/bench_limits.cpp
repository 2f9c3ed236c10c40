// limits/peak/<isa>/<class> and limits/memory/<kernel>/<level>: this machine's limits, the
// denominators of the roofline in table.md (with --sweeps).
//
// Peak: per instruction set a backend is built for (scalar, sse41, avx2, avx512 here; neon on ARM) and
// per element type of work.h (u8, i16, f32, f64), a loop of independent dependency chains of
// the instructions the ports use, so that only the execution ports limit it: ops per call in
// the counter `ops`. What counts as an op is work.h's convention: an add, a multiply or a
// compare on one element; i16 is a subtract, a 16-bit multiply-add (pmaddwd: a multiply and an
// add per value) and a 32-bit accumulate, the texton kernels' instructions (avx512: the subtract
// and one VNNI vpdpwssd, which multiplies, adds the pair and accumulates, as segment/avx512's
// bounds kernel does); avx512 also has u8dot, VNNI vpdpbusd's byte products (a multiply and an
// add per byte), the instruction of segment/avx512's dense label grid. No FMA: the avx2 ports are compiled with -mavx2 only (their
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
// Each peak runs 9 short repetitions, each memory case 5; table.md takes the fastest (a limit is
// the best the machine does; on a shared machine a repetition can lose its core to other work).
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

constexpr int kChains = 6;    // independent chains per kind: latency x ports, within 16 registers
constexpr long kReps = 4096;  // loop trips per call

// The chains are named variables p0..p5 and q0..q5, and the vector kernels pin them to
// registers every trip with an empty asm (LS_KEEP_VEC): without it GCC keeps a memory copy of
// an integer vector carried as __m128i while the intrinsics work on bytes or halfwords, and
// stores it every trip, so that the stores, not the arithmetic, set the pace.
#define LS_REP6(M, ...) M(0, __VA_ARGS__) M(1, __VA_ARGS__) M(2, __VA_ARGS__) M(3, __VA_ARGS__) \
  M(4, __VA_ARGS__) M(5, __VA_ARGS__)
#define LS_DECL(i, T, INIT) T p##i = INIT(i), q##i = INIT(i);
// Two independent chains per i: p = OPP(p, KP), q = OPQ(q, KQ).
#define LS_STEP2(i, OPP, KP, OPQ, KQ, KEEP) p##i = OPP(p##i, KP); q##i = OPQ(q##i, KQ); KEEP(i)
// A dot-product chain per i: p = SUB(p, K); q = ADD(q, MADD(p, p)).
#define LS_STEP_DOT(i, SUB, K, ADD, MADD, KEEP) p##i = SUB(p##i, K); q##i = ADD(q##i, MADD(p##i, p##i)); KEEP(i)
#define LS_KEEP_NONE(i)
#if defined(__x86_64__) || defined(__i386__)
#define LS_KEEP_VEC(i) __asm__("" : "+x"(p##i), "+x"(q##i));
#else
#define LS_KEEP_VEC(i) __asm__("" : "+w"(p##i), "+w"(q##i));
#endif
#define LS_SUM(i, FIRST) s += static_cast<double>(FIRST(p##i)) + static_cast<double>(FIRST(q##i));

#define LS_KERNEL2(ATTR, NAME, T, INIT, SETUP, OPP, KP, OPQ, KQ, FIRST, KEEP) \
  ATTR double NAME() {                                                  \
    SETUP;                                                              \
    LS_REP6(LS_DECL, T, INIT)                                           \
    for (long r = 0; r < kReps; ++r) {                                  \
      LS_REP6(LS_STEP2, OPP, KP, OPQ, KQ, KEEP)                         \
    }                                                                   \
    double s = 0;                                                       \
    LS_REP6(LS_SUM, FIRST)                                              \
    return s;                                                           \
  }
#define LS_KERNEL_DOT(ATTR, NAME, T, INIT, SETUP, SUB, K, ADD, MADD, FIRST, KEEP) \
  ATTR double NAME() {                                                     \
    SETUP;                                                                 \
    LS_REP6(LS_DECL, T, INIT)                                              \
    for (long r = 0; r < kReps; ++r) {                                     \
      LS_REP6(LS_STEP_DOT, SUB, K, ADD, MADD, KEEP)                        \
    }                                                                      \
    double s = 0;                                                          \
    LS_REP6(LS_SUM, FIRST)                                                 \
    return s;                                                              \
  }

// ---- scalar ------------------------------------------------------------------------------
// Per trip and i: an add and a multiply (f32, f64); subtract, multiply and add in 32-bit
// registers (i16, as the scalar port computes it); two byte operations (u8).
#define LS_PLUS(a, b) ((a) + (b))
#define LS_TIMES(a, b) ((a) * (b))
#define LS_MINUS(a, b) ((a) - (b))
#define LS_ADD_U8(a, b) static_cast<std::uint8_t>((a) + (b))
#define LS_XOR_U8(a, b) static_cast<std::uint8_t>((a) ^ (b))
#define LS_SAME(a) (a)
#define LS_INIT_F(i) (1.0f + static_cast<float>(i))
#define LS_INIT_D(i) (1.0 + (i))
#define LS_INIT_U32(i) static_cast<std::uint32_t>(i)
#define LS_INIT_U8(i) static_cast<std::uint8_t>(i)

LS_KERNEL2(LANDSIGHT_NO_VECTORIZE, scalar_f32, float, LS_INIT_F,
           const float one = g_one_f; const float tiny = g_tiny_f, LS_PLUS, tiny, LS_TIMES, one, LS_SAME, LS_KEEP_NONE)
LS_KERNEL2(LANDSIGHT_NO_VECTORIZE, scalar_f64, double, LS_INIT_D,
           const double one = g_one_d; const double tiny = g_tiny_d, LS_PLUS, tiny, LS_TIMES, one, LS_SAME, LS_KEEP_NONE)
LS_KERNEL_DOT(LANDSIGHT_NO_VECTORIZE, scalar_i16, std::uint32_t, LS_INIT_U32,
              const auto t = static_cast<std::uint32_t>(g_small_i), LS_MINUS, t, LS_PLUS, LS_TIMES, LS_SAME, LS_KEEP_NONE)
LS_KERNEL2(LANDSIGHT_NO_VECTORIZE, scalar_u8, std::uint8_t, LS_INIT_U8,
           const auto t = static_cast<std::uint8_t>(g_small_i), LS_ADD_U8, t, LS_XOR_U8, t, LS_SAME, LS_KEEP_NONE)

#if defined(LANDSIGHT_LIMITS_X86)
// ---- SSE4.1 (128-bit) and AVX2 (256-bit): the same kernels -------------------------------
__attribute__((target("sse4.1"))) inline float sse_first_ps(__m128 v) { return _mm_cvtss_f32(v); }
__attribute__((target("sse4.1"))) inline double sse_first_pd(__m128d v) { return _mm_cvtsd_f64(v); }
__attribute__((target("sse4.1"))) inline int sse_first_si(__m128i v) { return _mm_cvtsi128_si32(v); }
__attribute__((target("avx2"))) inline float avx_first_ps(__m256 v) { return _mm256_cvtss_f32(v); }
__attribute__((target("avx2"))) inline double avx_first_pd(__m256d v) { return _mm256_cvtsd_f64(v); }
__attribute__((target("avx2"))) inline int avx_first_si(__m256i v) { return _mm256_cvtsi256_si32(v); }

#define LS_SSE __attribute__((noinline, target("sse4.1")))
#define LS_AVX __attribute__((noinline, target("avx2")))
#define LS_SSE_INIT_PS(i) _mm_set1_ps(1.0f + static_cast<float>(i))
#define LS_SSE_INIT_PD(i) _mm_set1_pd(1.0 + (i))
#define LS_SSE_INIT_SI(i) _mm_set1_epi16(static_cast<short>(i))
#define LS_AVX_INIT_PS(i) _mm256_set1_ps(1.0f + static_cast<float>(i))
#define LS_AVX_INIT_PD(i) _mm256_set1_pd(1.0 + (i))
#define LS_AVX_INIT_SI(i) _mm256_set1_epi16(static_cast<short>(i))

LS_KERNEL2(LS_SSE, sse41_f32, __m128, LS_SSE_INIT_PS,
           const __m128 one = _mm_set1_ps(g_one_f); const __m128 tiny = _mm_set1_ps(g_tiny_f),
           _mm_add_ps, tiny, _mm_mul_ps, one, sse_first_ps, LS_KEEP_VEC)
LS_KERNEL2(LS_SSE, sse41_f64, __m128d, LS_SSE_INIT_PD,
           const __m128d one = _mm_set1_pd(g_one_d); const __m128d tiny = _mm_set1_pd(g_tiny_d),
           _mm_add_pd, tiny, _mm_mul_pd, one, sse_first_pd, LS_KEEP_VEC)
LS_KERNEL_DOT(LS_SSE, sse41_i16, __m128i, LS_SSE_INIT_SI,
              const __m128i t = _mm_set1_epi16(static_cast<short>(g_small_i)), _mm_sub_epi16, t,
              _mm_add_epi32, _mm_madd_epi16, sse_first_si, LS_KEEP_VEC)
LS_KERNEL2(LS_SSE, sse41_u8, __m128i, LS_SSE_INIT_SI,
           const __m128i t = _mm_set1_epi8(static_cast<char>(g_small_i)), _mm_adds_epu8, t, _mm_subs_epu8, t,
           sse_first_si, LS_KEEP_VEC)
LS_KERNEL2(LS_AVX, avx2_f32, __m256, LS_AVX_INIT_PS,
           const __m256 one = _mm256_set1_ps(g_one_f); const __m256 tiny = _mm256_set1_ps(g_tiny_f),
           _mm256_add_ps, tiny, _mm256_mul_ps, one, avx_first_ps, LS_KEEP_VEC)
LS_KERNEL2(LS_AVX, avx2_f64, __m256d, LS_AVX_INIT_PD,
           const __m256d one = _mm256_set1_pd(g_one_d); const __m256d tiny = _mm256_set1_pd(g_tiny_d),
           _mm256_add_pd, tiny, _mm256_mul_pd, one, avx_first_pd, LS_KEEP_VEC)
LS_KERNEL_DOT(LS_AVX, avx2_i16, __m256i, LS_AVX_INIT_SI,
              const __m256i t = _mm256_set1_epi16(static_cast<short>(g_small_i)), _mm256_sub_epi16, t,
              _mm256_add_epi32, _mm256_madd_epi16, avx_first_si, LS_KEEP_VEC)
LS_KERNEL2(LS_AVX, avx2_u8, __m256i, LS_AVX_INIT_SI,
           const __m256i t = _mm256_set1_epi8(static_cast<char>(g_small_i)), _mm256_adds_epu8, t,
           _mm256_subs_epu8, t, avx_first_si, LS_KEEP_VEC)

// ---- AVX-512 (512-bit; F, BW, VL, VNNI: what segment/avx512 is compiled for) ---------------
// GCC 12's AVX-512 intrinsics fill an unused operand from a self-initialised variable, which
// -W(maybe-)uninitialized reports at every use (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define LS_AVX512 __attribute__((noinline, target("avx512f,avx512bw,avx512vl,avx512vnni")))
#define LS_AVX512_INLINE __attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni"))) inline
LS_AVX512_INLINE float avx512_first_ps(__m512 v) { return _mm512_cvtss_f32(v); }
LS_AVX512_INLINE double avx512_first_pd(__m512d v) { return _mm512_cvtsd_f64(v); }
LS_AVX512_INLINE int avx512_first_si(__m512i v) { return _mm_cvtsi128_si32(_mm512_castsi512_si128(v)); }
LS_AVX512_INLINE __m512i avx512_dpwssd_self(__m512i acc, __m512i p) { return _mm512_dpwssd_epi32(acc, p, p); }
#define LS_AVX512_INIT_PS(i) _mm512_set1_ps(1.0f + static_cast<float>(i))
#define LS_AVX512_INIT_PD(i) _mm512_set1_pd(1.0 + (i))
#define LS_AVX512_INIT_SI(i) _mm512_set1_epi16(static_cast<short>(i))
LS_KERNEL2(LS_AVX512, avx512_f32, __m512, LS_AVX512_INIT_PS,
           const __m512 one = _mm512_set1_ps(g_one_f); const __m512 tiny = _mm512_set1_ps(g_tiny_f),
           _mm512_add_ps, tiny, _mm512_mul_ps, one, avx512_first_ps, LS_KEEP_VEC)
LS_KERNEL2(LS_AVX512, avx512_f64, __m512d, LS_AVX512_INIT_PD,
           const __m512d one = _mm512_set1_pd(g_one_d); const __m512d tiny = _mm512_set1_pd(g_tiny_d),
           _mm512_add_pd, tiny, _mm512_mul_pd, one, avx512_first_pd, LS_KEEP_VEC)
LS_KERNEL2(LS_AVX512, avx512_u8, __m512i, LS_AVX512_INIT_SI,
           const __m512i t = _mm512_set1_epi8(static_cast<char>(g_small_i)), _mm512_adds_epu8, t,
           _mm512_subs_epu8, t, avx512_first_si, LS_KEEP_VEC)
// i16, written out: each trip and chain a subtract and one vpdpwssd on the 32 values.
LS_AVX512 double avx512_i16() {
  const __m512i t = _mm512_set1_epi16(static_cast<short>(g_small_i));
  LS_REP6(LS_DECL, __m512i, LS_AVX512_INIT_SI)
  for (long r = 0; r < kReps; ++r) {
#define LS_AVX512_STEP(i, unused) p##i = _mm512_sub_epi16(p##i, t); q##i = avx512_dpwssd_self(q##i, p##i); LS_KEEP_VEC(i)
    LS_REP6(LS_AVX512_STEP, 0)
#undef LS_AVX512_STEP
  }
  double s = 0;
  LS_REP6(LS_SUM, avx512_first_si)
  return s;
}
// u8dot, written out: each trip and chain two vpdpbusd (into p and q, independent: twelve
// accumulators cover the instruction's latency x ports, as the kernel's twenty do), each 64 byte
// products accumulated four to a 32-bit lane (a multiply and an add per byte: 2 ops), the
// instruction of segment/avx512's dense label grid.
// Two source registers, as the kernel has (a texton word, the patch words).
LS_AVX512 double avx512_u8dot() {
  const __m512i t = _mm512_set1_epi8(static_cast<char>(g_small_i));
  const __m512i w = _mm512_set1_epi8(static_cast<char>(g_small_i + 2));
  LS_REP6(LS_DECL, __m512i, LS_AVX512_INIT_SI)
  for (long r = 0; r < kReps; ++r) {
#define LS_AVX512_STEP(i, unused) \
  q##i = _mm512_dpbusd_epi32(q##i, t, w); p##i = _mm512_dpbusd_epi32(p##i, t, w); LS_KEEP_VEC(i)
    LS_REP6(LS_AVX512_STEP, 0)
#undef LS_AVX512_STEP
  }
  double s = 0;
  LS_REP6(LS_SUM, avx512_first_si)
  return s;
}
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic pop
#endif
#endif

#if defined(LANDSIGHT_LIMITS_NEON)
// ---- NEON (128-bit) -------------------------------------------------------------------
#define LS_NEON __attribute__((noinline))
#define LS_NEON_INIT_F(i) vdupq_n_f32(1.0f + static_cast<float>(i))
#define LS_NEON_INIT_U8(i) vdupq_n_u8(static_cast<std::uint8_t>(i))
#define LS_NEON_FIRST_F(v) vgetq_lane_f32(v, 0)
#define LS_NEON_FIRST_U8(v) vgetq_lane_u8(v, 0)
LS_KERNEL2(LS_NEON, neon_f32, float32x4_t, LS_NEON_INIT_F,
           const float32x4_t one = vdupq_n_f32(g_one_f); const float32x4_t tiny = vdupq_n_f32(g_tiny_f),
           vaddq_f32, tiny, vmulq_f32, one, LS_NEON_FIRST_F, LS_KEEP_VEC)
LS_KERNEL2(LS_NEON, neon_u8, uint8x16_t, LS_NEON_INIT_U8,
           const uint8x16_t t = vdupq_n_u8(static_cast<std::uint8_t>(g_small_i)), vqaddq_u8, t, vqsubq_u8, t,
           LS_NEON_FIRST_U8, LS_KEEP_VEC)
#if defined(__aarch64__)
#define LS_NEON_INIT_D(i) vdupq_n_f64(1.0 + (i))
#define LS_NEON_FIRST_D(v) vgetq_lane_f64(v, 0)
LS_KERNEL2(LS_NEON, neon_f64, float64x2_t, LS_NEON_INIT_D,
           const float64x2_t one = vdupq_n_f64(g_one_d); const float64x2_t tiny = vdupq_n_f64(g_tiny_d),
           vaddq_f64, tiny, vmulq_f64, one, LS_NEON_FIRST_D, LS_KEEP_VEC)
#endif
// i16: 8 values per trip and chain: the subtract, then both halves' multiply-accumulate into 32
// bits (p holds the 16-bit values, q the 32-bit sums: different types, so written out).
__attribute__((noinline)) double neon_i16() {
  const int16x8_t t = vdupq_n_s16(static_cast<std::int16_t>(g_small_i));
#define LS_NEON_DECL(i, unused) int16x8_t p##i = vdupq_n_s16(static_cast<std::int16_t>(i)); int32x4_t q##i = vdupq_n_s32(i);
#define LS_NEON_STEP(i, unused)                                    \
  p##i = vsubq_s16(p##i, t);                                       \
  q##i = vmlal_s16(q##i, vget_low_s16(p##i), vget_low_s16(p##i)); \
  q##i = vmlal_s16(q##i, vget_high_s16(p##i), vget_high_s16(p##i));    \
  LS_KEEP_VEC(i)
#define LS_NEON_SUM(i, unused) s += vgetq_lane_s32(q##i, 0) + vgetq_lane_s16(p##i, 0);
  LS_REP6(LS_NEON_DECL, 0)
  for (long r = 0; r < kReps; ++r) {
    LS_REP6(LS_NEON_STEP, 0)
  }
  double s = 0;
  LS_REP6(LS_NEON_SUM, 0)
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
    case Backend::avx512:
      return {{"f32", avx512_f32, n * 2 * 16}, {"f64", avx512_f64, n * 2 * 8}, {"i16", avx512_i16, n * 3 * 32},
              {"u8", avx512_u8, n * 2 * 64}, {"u8dot", avx512_u8dot, n * 2 * 2 * 64}};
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
  for (Backend isa : {Backend::scalar, Backend::sse41, Backend::avx2, Backend::avx512, Backend::neon}) {
    if (!backend_status(isa).available) continue;
    for (const Peak& p : peaks_of(isa)) {
      benchmark::RegisterBenchmark(("limits/peak/" + std::string(backend_name(isa)) + "/" + p.cls).c_str(),
                                   [p](benchmark::State& s) { peak(s, p); })
          ->Unit(benchmark::kMicrosecond)
          ->Repetitions(9)
          ->MinTime(0.02);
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
