// Vector-width traits for the x86 kernels of the flow and segment stages (fast_x86.h, lk_x86.h,
// segment_x86.h): each kernel is written once as a template over one of these structs and
// instantiated once per target, in that target's file (fast_sse41.cpp, fast_avx2.cpp, ...).
//
//  - Sse41: 128-bit registers; compiled with -msse4.1.
//  - Avx2:  256-bit registers; compiled with -mavx2 (only defined where __AVX2__ is). Its 256-bit
//    integer operations work inside each 128-bit half (unpack, blend, pack), as SSE's do on the
//    one register; where a kernel needs lanes across the halves the struct says how (fold, the
//    packed orders), so the kernels stay free of width tests except for layout choices.
//
// Each struct has V (the integer register), F (the float register), the widths in lanes
// (Width), the operations that are one intrinsic at either width (written once, as a table of
// both intrinsics: LANDSIGHT_FLOW_OPS), and, written per struct, those that differ in form
// (widening loads, reductions across the halves, pack orders). Half is the 128-bit struct, for
// the kernels' odd 8-column groups.
//
// Why a macro-named namespace: this header and the kernel templates are compiled in each
// target's file with that target's -m flags. Their inline functions and template instantiations
// have vague (COMDAT) linkage, and if two files instantiated the same name the linker would keep
// one copy for both: AVX2 instructions in the SSE4.1 backend, which must run on CPUs without
// AVX2. So the file that includes these headers defines LANDSIGHT_X86_TARGET (sse41 or avx2)
// first, and everything here lives in landsight::<target> (the backend's own namespace), inside
// an unnamed namespace: every name is distinct per target and has internal linkage as well. The
// kernels use no standard-library templates for the same reason (see simd/fast_driver.h).
#pragma once

#include <immintrin.h>

#include <cstdint>

#ifndef LANDSIGHT_X86_TARGET
#error "define LANDSIGHT_X86_TARGET (the target's namespace: sse41 or avx2) before including"
#endif

namespace landsight::LANDSIGHT_X86_TARGET {
namespace {

// The operations that are one intrinsic at either width, one row each: (shape, name, SSE4.1
// intrinsic, AVX2 intrinsic). Each struct expands the table with its column; the shapes are the
// signatures below. Names: 8/16/32 the lane width, u8 unsigned bytes, _ps float lanes.
#define LANDSIGHT_FLOW_OPS(X)                                           \
  X(LOAD, load, _mm_loadu_si128, _mm256_loadu_si256)                    \
  X(LOAD, load_aligned, _mm_load_si128, _mm256_load_si256)              \
  X(STORE, store, _mm_storeu_si128, _mm256_storeu_si256)                \
  X(STORE, store_aligned, _mm_store_si128, _mm256_store_si256)          \
  X(NULLARY, zero, _mm_setzero_si128, _mm256_setzero_si256)             \
  X(SET1, set1_8, _mm_set1_epi8, _mm256_set1_epi8)                      \
  X(SET1, set1_16, _mm_set1_epi16, _mm256_set1_epi16)                   \
  X(SET1, set1_32, _mm_set1_epi32, _mm256_set1_epi32)                   \
  X(BINARY, or_, _mm_or_si128, _mm256_or_si256)                         \
  X(BINARY, and_, _mm_and_si128, _mm256_and_si256)                      \
  X(BINARY, andnot, _mm_andnot_si128, _mm256_andnot_si256) /* ~a & b */ \
  X(TESTZ, all_zero, _mm_testz_si128, _mm256_testz_si256)               \
  X(BINARY, add8, _mm_add_epi8, _mm256_add_epi8)                        \
  X(BINARY, sub8, _mm_sub_epi8, _mm256_sub_epi8)                        \
  X(BINARY, cmpeq8, _mm_cmpeq_epi8, _mm256_cmpeq_epi8)                  \
  X(MASK, movemask8, _mm_movemask_epi8, _mm256_movemask_epi8)           \
  X(BINARY, min_u8, _mm_min_epu8, _mm256_min_epu8)                      \
  X(BINARY, max_u8, _mm_max_epu8, _mm256_max_epu8)                      \
  X(BINARY, adds_u8, _mm_adds_epu8, _mm256_adds_epu8)                   \
  X(BINARY, subs_u8, _mm_subs_epu8, _mm256_subs_epu8)                   \
  X(BINARY, add16, _mm_add_epi16, _mm256_add_epi16)                     \
  X(BINARY, sub16, _mm_sub_epi16, _mm256_sub_epi16)                     \
  X(BINARY, mullo16, _mm_mullo_epi16, _mm256_mullo_epi16)               \
  X(SHIFT, slli16, _mm_slli_epi16, _mm256_slli_epi16)                   \
  X(BINARY, cmpgt16, _mm_cmpgt_epi16, _mm256_cmpgt_epi16)               \
  X(BINARY, madd16, _mm_madd_epi16, _mm256_madd_epi16)                  \
  X(BINARY, unpacklo16, _mm_unpacklo_epi16, _mm256_unpacklo_epi16)      \
  X(BINARY, unpackhi16, _mm_unpackhi_epi16, _mm256_unpackhi_epi16)      \
  X(BINARY, add32, _mm_add_epi32, _mm256_add_epi32)                     \
  X(BINARY, sub32, _mm_sub_epi32, _mm256_sub_epi32)                     \
  X(SHIFT, srai32, _mm_srai_epi32, _mm256_srai_epi32)                   \
  X(SHIFT, slli32, _mm_slli_epi32, _mm256_slli_epi32)                   \
  X(SHIFT, srli32, _mm_srli_epi32, _mm256_srli_epi32)                   \
  X(BINARY, cmpgt32, _mm_cmpgt_epi32, _mm256_cmpgt_epi32)               \
  X(BINARY, cmpeq32, _mm_cmpeq_epi32, _mm256_cmpeq_epi32)               \
  X(BINARY, min32, _mm_min_epi32, _mm256_min_epi32)                     \
  X(BINARY, max32, _mm_max_epi32, _mm256_max_epi32)                     \
  X(UNARY, abs32, _mm_abs_epi32, _mm256_abs_epi32)                      \
  X(CVT, cvt_ps, _mm_cvtepi32_ps, _mm256_cvtepi32_ps)                   \
  X(FBINARY, mul_ps, _mm_mul_ps, _mm256_mul_ps)                         \
  X(FSTORE, store_ps_aligned, _mm_store_ps, _mm256_store_ps)

#define LANDSIGHT_FLOW_LOAD(name, f) \
  static V name(const void* p) { return f(static_cast<const V*>(p)); }
#define LANDSIGHT_FLOW_STORE(name, f) \
  static void name(void* p, V v) { f(static_cast<V*>(p), v); }
#define LANDSIGHT_FLOW_NULLARY(name, f) \
  static V name() { return f(); }
#define LANDSIGHT_FLOW_SET1(name, f) \
  static V name(int x) { return f(x); }  // the low bits of x in every lane
#define LANDSIGHT_FLOW_UNARY(name, f) \
  static V name(V v) { return f(v); }
#define LANDSIGHT_FLOW_BINARY(name, f) \
  static V name(V a, V b) { return f(a, b); }
#define LANDSIGHT_FLOW_SHIFT(name, f) \
  static V name(V v, int bits) { return f(v, bits); }
#define LANDSIGHT_FLOW_TESTZ(name, f) \
  static bool name(V v) { return f(v, v) != 0; }
#define LANDSIGHT_FLOW_MASK(name, f) \
  static unsigned name(V v) { return static_cast<unsigned>(f(v)); }
#define LANDSIGHT_FLOW_CVT(name, f) \
  static F name(V v) { return f(v); }
#define LANDSIGHT_FLOW_FBINARY(name, f) \
  static F name(F a, F b) { return f(a, b); }
#define LANDSIGHT_FLOW_FSTORE(name, f) \
  static void name(float* p, F v) { f(p, v); }
#define LANDSIGHT_FLOW_SSE41(shape, name, sse41, avx2) LANDSIGHT_FLOW_##shape(name, sse41)
#define LANDSIGHT_FLOW_AVX2(shape, name, sse41, avx2) LANDSIGHT_FLOW_##shape(name, avx2)

// What the widths share: the lane counts.
template <int kWidth>
struct Width {
  static constexpr int kBytes = kWidth;
  static constexpr int kI16 = kWidth / 2;  // int16 lanes
  static constexpr int kI32 = kWidth / 4;  // int32 (and float) lanes
  // The bits movemask8 can set.
  static constexpr unsigned kByteMask = kWidth == 32 ? 0xFFFFFFFFu : (1u << kWidth) - 1;
};

struct Sse41 : Width<16> {
  using V = __m128i;
  using F = __m128;
  LANDSIGHT_FLOW_OPS(LANDSIGHT_FLOW_SSE41)

  // kI16 bytes from p, zero-extended to int16 lanes.
  static V load_u8_to16(const std::uint8_t* p) {
    return _mm_cvtepu8_epi16(_mm_loadl_epi64(static_cast<const V*>(static_cast<const void*>(p))));
  }
  static V iota16() { return _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7); }
  static V iota32() { return _mm_setr_epi32(0, 1, 2, 3); }
  // The even int16 lanes of a, the odd ones of b.
  static V blend16_odd(V a, V b) { return _mm_blend_epi16(a, b, 0xAA); }
  // Bit j set when int32 lane j has its sign bit set.
  static unsigned movemask32(V v) {
    return static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(v)));
  }
  // The 4-lane float group h (0 .. kI32/4 - 1).
  static __m128 ps_group(F v, int /*h*/) { return v; }

  // The 128-bit halves combined (int32 add, or); the register itself here.
  static __m128i fold_add32(V v) { return v; }
  static __m128i fold_or(V v) { return v; }
  // The lanes, reduced to lane 0 (and read from there).
  static std::int32_t hsum32(V h) {
    h = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0x4e));
    h = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0xb1));
    return _mm_cvtsi128_si32(h);
  }
  static std::int32_t hmin32(V m) {
    m = _mm_min_epi32(m, _mm_shuffle_epi32(m, 0x4e));
    m = _mm_min_epi32(m, _mm_shuffle_epi32(m, 0xb1));
    return _mm_cvtsi128_si32(m);
  }
  static std::int64_t lanes_sum64(V v) {
    alignas(16) std::int32_t a[4];
    _mm_store_si128(reinterpret_cast<V*>(a), v);
    return static_cast<std::int64_t>(a[0]) + a[1] + a[2] + a[3];
  }

  // Four int32 compare masks (all ones / zero lanes) packed to bytes, in lane order: lane j of
  // c[i] is byte 4 i + j.
  static V pack_masks32(V c0, V c1, V c2, V c3) {
    return _mm_packs_epi16(_mm_packs_epi32(c0, c1), _mm_packs_epi32(c2, c3));
  }
  static constexpr bool kPackPermutes = false;

  // Two int32 vectors of values 0..255 stored as 2 kI32 bytes in lane order.
  static void store_u8_from32(std::uint8_t* out, V a, V b) {
    const V p16 = _mm_packus_epi32(a, b);
    _mm_storel_epi64(reinterpret_cast<V*>(out), _mm_packus_epi16(p16, p16));
  }

  // The 8 columns of an lk tail group from p as (pixel, right neighbour) int16 pairs, natural
  // column order, in 8 / kI32 registers (two here).
  static void tail_pairs_u8(const std::uint8_t* p, V* out) {
    const V a = load_u8_to16(p), b = load_u8_to16(p + 1);
    out[0] = _mm_unpacklo_epi16(a, b);
    out[1] = _mm_unpackhi_epi16(a, b);
  }
  static void tail_pairs_i16(const std::int16_t* p, V* out) {
    const V a = load(p), b = load(p + 1);
    out[0] = _mm_unpacklo_epi16(a, b);
    out[1] = _mm_unpackhi_epi16(a, b);
  }

  using Half = Sse41;
};

#if defined(__AVX2__)
struct Avx2 : Width<32> {
  using V = __m256i;
  using F = __m256;
  LANDSIGHT_FLOW_OPS(LANDSIGHT_FLOW_AVX2)

  static V load_u8_to16(const std::uint8_t* p) {
    return _mm256_cvtepu8_epi16(
        _mm_loadu_si128(static_cast<const __m128i*>(static_cast<const void*>(p))));
  }
  static V iota16() {
    return _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  }
  static V iota32() { return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7); }
  static V blend16_odd(V a, V b) { return _mm256_blend_epi16(a, b, 0xAA); }  // per half
  static unsigned movemask32(V v) {
    return static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(v)));
  }
  static __m128 ps_group(F v, int h) {
    return h == 0 ? _mm256_castps256_ps128(v) : _mm256_extractf128_ps(v, 1);
  }

  static __m128i fold_add32(V v) {
    return _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  }
  static __m128i fold_or(V v) {
    return _mm_or_si128(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  }
  static std::int32_t hsum32(V v) { return Sse41::hsum32(fold_add32(v)); }
  static std::int32_t hmin32(V v) {
    return Sse41::hmin32(_mm_min_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1)));
  }
  static std::int64_t lanes_sum64(V v) {
    alignas(32) std::int32_t a[8];
    _mm256_store_si256(reinterpret_cast<V*>(a), v);
    std::int64_t t = 0;
    for (int i = 0; i < 8; ++i) t += a[i];
    return t;
  }

  // The packs work per 128-bit half: byte b of the result is lane kPackedLane[b] of the 32 lanes
  // of c0..c3 (lane 8 i + j is lane j of c[i]); kPackedByte is the inverse. Cheaper than putting
  // the bytes in order (a cross-lane permute per position); the segment kernel maps its bits.
  static V pack_masks32(V c0, V c1, V c2, V c3) {
    return _mm256_packs_epi16(_mm256_packs_epi32(c0, c1), _mm256_packs_epi32(c2, c3));
  }
  static constexpr bool kPackPermutes = true;
  static constexpr std::uint8_t kPackedLane[32] = {0,  1,  2,  3,  8,  9,  10, 11, 16, 17, 18,
                                                   19, 24, 25, 26, 27, 4,  5,  6,  7,  12, 13,
                                                   14, 15, 20, 21, 22, 23, 28, 29, 30, 31};
  static constexpr std::uint8_t kPackedByte[32] = {0,  1,  2,  3,  16, 17, 18, 19, 4,  5,  6,
                                                   7,  20, 21, 22, 23, 8,  9,  10, 11, 24, 25,
                                                   26, 27, 12, 13, 14, 15, 28, 29, 30, 31};

  // packus works per half ([a 0..3, b 0..3 | a 4..7, b 4..7]): one cross-lane permute orders it.
  static void store_u8_from32(std::uint8_t* out, V a, V b) {
    const V p16 = _mm256_packus_epi32(a, b);
    const V p8 = _mm256_packus_epi16(p16, p16);
    const V ordered = _mm256_permutevar8x32_epi32(p8, _mm256_setr_epi32(0, 4, 1, 5, 0, 0, 0, 0));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm256_castsi256_si128(ordered));
  }

  // The lk tail group in one register: bytes interleaved first, then widened.
  static void tail_pairs_u8(const std::uint8_t* p, V* out) {
    const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + 1));
    out[0] = _mm256_cvtepu8_epi16(_mm_unpacklo_epi8(a, b));
  }
  static void tail_pairs_i16(const std::int16_t* p, V* out) {
    const __m128i a = Sse41::load(p), b = Sse41::load(p + 1);
    out[0] = _mm256_set_m128i(_mm_unpackhi_epi16(a, b), _mm_unpacklo_epi16(a, b));
  }

  using Half = Sse41;
};
#endif

#undef LANDSIGHT_FLOW_OPS
#undef LANDSIGHT_FLOW_LOAD
#undef LANDSIGHT_FLOW_STORE
#undef LANDSIGHT_FLOW_NULLARY
#undef LANDSIGHT_FLOW_SET1
#undef LANDSIGHT_FLOW_UNARY
#undef LANDSIGHT_FLOW_BINARY
#undef LANDSIGHT_FLOW_SHIFT
#undef LANDSIGHT_FLOW_TESTZ
#undef LANDSIGHT_FLOW_MASK
#undef LANDSIGHT_FLOW_CVT
#undef LANDSIGHT_FLOW_FBINARY
#undef LANDSIGHT_FLOW_FSTORE
#undef LANDSIGHT_FLOW_SSE41
#undef LANDSIGHT_FLOW_AVX2

}  // namespace
}  // namespace landsight::LANDSIGHT_X86_TARGET
