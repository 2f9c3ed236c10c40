// Vector-width traits for x86 kernels written once as templates: one struct per target, each a
// set of static inline functions over that target's registers (int32 / int16 lanes in I, double
// lanes in D). A kernel template takes the struct as its parameter and is instantiated in one
// translation unit per target, compiled with that target's flags:
//   Sse41  128-bit: 4 int32 / 8 int16 / 2 double lanes (-msse4.1)
//   Avx2   256-bit: 8 int32 / 16 int16 / 4 double lanes (-mavx2)
// Lane order is memory order: lane l of load(p) is element l of p; movemask bit l is lane l.
//
// Why each struct is only defined in its own translation units: their member functions are
// inline, so a definition compiled with -mavx2 (VEX encodings) and one compiled with -msse4.1
// would be two copies of one entity, and the linker may keep either. So Sse41 exists only where
// AVX2 is off, Avx2 only where it is on, and this header must be included from the per-target
// files only (never from generic code: there it defines nothing usable). Kernel templates
// instantiated on these structs have distinct names per target because the structs differ.
// Nothing here uses the standard library, for the same reason.
#pragma once

#if !defined(__SSE4_1__)
#error "simd/x86_vec.h is for the translation units compiled with -msse4.1 or -mavx2"
#endif

#include <immintrin.h>

#include <cstdint>

namespace landsight::simd_x86 {

#if !defined(__AVX2__)
struct Sse41 {
  using I = __m128i;
  using D = __m128d;
  static constexpr int kLanes32 = 4;
  static constexpr int kLanes64 = 2;

  // Integer lanes.
  static I zero() { return _mm_setzero_si128(); }
  static I load(const void* p) { return _mm_loadu_si128(static_cast<const I*>(p)); }
  static void store(void* p, I v) { _mm_storeu_si128(static_cast<I*>(p), v); }
  static I set1_32(std::int32_t v) { return _mm_set1_epi32(v); }
  static I add32(I a, I b) { return _mm_add_epi32(a, b); }
  static I sub16(I a, I b) { return _mm_sub_epi16(a, b); }
  static I sub64(I a, I b) { return _mm_sub_epi64(a, b); }
  static I madd16(I a, I b) { return _mm_madd_epi16(a, b); }  // a0 b0 + a1 b1 per int32 lane
  static I min32(I a, I b) { return _mm_min_epi32(a, b); }
  static I cmpeq32(I a, I b) { return _mm_cmpeq_epi32(a, b); }
  static I blend(I a, I b, I mask) { return _mm_blendv_epi8(a, b, mask); }  // mask ? b : a
  static int movemask32(I v) { return _mm_movemask_ps(_mm_castsi128_ps(v)); }
  static std::int32_t hmin32(I v) {
    v = _mm_min_epi32(v, _mm_shuffle_epi32(v, 0x4e));
    v = _mm_min_epi32(v, _mm_shuffle_epi32(v, 0xb1));
    return _mm_cvtsi128_si32(v);
  }
  static std::int64_t hsum64(I v) {
    return _mm_cvtsi128_si64(v) + _mm_extract_epi64(v, 1);
  }

  // Double lanes.
  static D zerod() { return _mm_setzero_pd(); }
  static D loadd(const double* p) { return _mm_loadu_pd(p); }
  static void stored(double* p, D v) { _mm_storeu_pd(p, v); }
  static D set1d(double v) { return _mm_set1_pd(v); }
  static D addd(D a, D b) { return _mm_add_pd(a, b); }
  static D subd(D a, D b) { return _mm_sub_pd(a, b); }
  static D muld(D a, D b) { return _mm_mul_pd(a, b); }
  static D absd(D v) { return _mm_andnot_pd(_mm_set1_pd(-0.0), v); }
  static D andd(D a, D b) { return _mm_and_pd(a, b); }
  static D cmpltd(D a, D b) { return _mm_cmplt_pd(a, b); }  // ordered: false for NaN
  static I castd(D v) { return _mm_castpd_si128(v); }
  static double hsumd(D v) { return _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))); }
};
#endif  // !__AVX2__

#if defined(__AVX2__)
struct Avx2 {
  using I = __m256i;
  using D = __m256d;
  static constexpr int kLanes32 = 8;
  static constexpr int kLanes64 = 4;

  static I zero() { return _mm256_setzero_si256(); }
  static I load(const void* p) { return _mm256_loadu_si256(static_cast<const I*>(p)); }
  static void store(void* p, I v) { _mm256_storeu_si256(static_cast<I*>(p), v); }
  static I set1_32(std::int32_t v) { return _mm256_set1_epi32(v); }
  static I add32(I a, I b) { return _mm256_add_epi32(a, b); }
  static I sub16(I a, I b) { return _mm256_sub_epi16(a, b); }
  static I sub64(I a, I b) { return _mm256_sub_epi64(a, b); }
  static I madd16(I a, I b) { return _mm256_madd_epi16(a, b); }
  static I min32(I a, I b) { return _mm256_min_epi32(a, b); }
  static I cmpeq32(I a, I b) { return _mm256_cmpeq_epi32(a, b); }
  static I blend(I a, I b, I mask) { return _mm256_blendv_epi8(a, b, mask); }
  static int movemask32(I v) { return _mm256_movemask_ps(_mm256_castsi256_ps(v)); }
  static std::int32_t hmin32(I v) {
    __m128i h = _mm_min_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    h = _mm_min_epi32(h, _mm_shuffle_epi32(h, 0x4e));
    h = _mm_min_epi32(h, _mm_shuffle_epi32(h, 0xb1));
    return _mm_cvtsi128_si32(h);
  }
  static std::int64_t hsum64(I v) {
    const __m128i h = _mm_add_epi64(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    return _mm_cvtsi128_si64(h) + _mm_extract_epi64(h, 1);
  }

  static D zerod() { return _mm256_setzero_pd(); }
  static D loadd(const double* p) { return _mm256_loadu_pd(p); }
  static void stored(double* p, D v) { _mm256_storeu_pd(p, v); }
  static D set1d(double v) { return _mm256_set1_pd(v); }
  static D addd(D a, D b) { return _mm256_add_pd(a, b); }
  static D subd(D a, D b) { return _mm256_sub_pd(a, b); }
  static D muld(D a, D b) { return _mm256_mul_pd(a, b); }
  static D absd(D v) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), v); }
  static D andd(D a, D b) { return _mm256_and_pd(a, b); }
  static D cmpltd(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
  static I castd(D v) { return _mm256_castpd_si256(v); }
  static double hsumd(D v) {
    const __m128d h = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
    return _mm_cvtsd_f64(_mm_add_sd(h, _mm_unpackhi_pd(h, h)));
  }
};
#endif  // __AVX2__

}  // namespace landsight::simd_x86
