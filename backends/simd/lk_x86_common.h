// What the two x86 lk backends (lk_sse41.cpp, lk_avx2.cpp) share: the workspace layout (the
// same buffers, aligned to each backend's vector width) and the exact-order float fallback of
// the mismatch vector, which uses SSE only. Every function has internal linkage and uses no
// standard-library templates, so each backend file compiles its own copy with its own flags
// (see simd/fast_driver.h for why that matters).
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace landsight::lk_x86 {
namespace {

// Groups: rows of `ts` int16 values, 8 permuted values per group. Tail: rows of 8 int32 values
// in natural column order, zero beyond tw.
struct Ws {
  int win, ng, tw, ts, gs;
  std::int16_t* iv;    // win x ts: template intensities x32
  std::int16_t* tgx;   // win x ts: template gradients
  std::int16_t* tgy;
  std::int16_t* diff;  // win x ts: last iteration's differences (for the exact fallback)
  std::int32_t* tiv;   // win x 8: tail intensities x32
  std::int32_t* tgx32;  // win x 8: tail gradients in the low 16 bits (high 16 bits zero)
  std::int32_t* tgy32;
  std::int32_t* tdiff;  // win x 8: tail differences
  std::int16_t* bx;    // (win+1) x gs: Scharr derivatives of the block
  std::int16_t* by;
};

template <std::size_t Align>
constexpr std::size_t round_up(std::size_t n) {
  return (n + Align - 1) & ~(Align - 1);
}

// The workspace size for window `win` with gradient rows of `gs` values; every buffer starts
// on an `Align`-byte boundary (given an aligned base).
template <std::size_t Align>
std::size_t workspace_bytes(int win, int gs) {
  const int ts = 8 * (win / 8);
  return 4 * round_up<Align>(static_cast<std::size_t>(win) * ts * 2) +
         4 * round_up<Align>(static_cast<std::size_t>(win) * 8 * 4) +
         2 * round_up<Align>(static_cast<std::size_t>(win + 1) * gs * 2);
}

template <std::size_t Align>
Ws carve(void* base, int win, int gs) {
  Ws s{};
  s.win = win;
  s.ng = win / 8;
  s.tw = win - 8 * s.ng;
  s.ts = 8 * s.ng;
  s.gs = gs;
  const std::size_t t16 = round_up<Align>(static_cast<std::size_t>(win) * s.ts * 2);
  const std::size_t t32 = round_up<Align>(static_cast<std::size_t>(win) * 8 * 4);
  const std::size_t b16 = round_up<Align>(static_cast<std::size_t>(win + 1) * s.gs * 2);
  auto* p = static_cast<std::uint8_t*>(base);
  s.iv = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgx = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tgy = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.diff = reinterpret_cast<std::int16_t*>(p), p += t16;
  s.tiv = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tgx32 = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tgy32 = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.tdiff = reinterpret_cast<std::int32_t*>(p), p += t32;
  s.bx = reinterpret_cast<std::int16_t*>(p), p += b16;
  s.by = reinterpret_cast<std::int16_t*>(p);
  return s;
}

// Four float lanes summed in the scalar kernel's pairwise order, plus the tail's sum.
inline float combine(__m128 l, float tail) {
  alignas(16) float f[4];
  _mm_store_ps(f, l);
  return tail + ((f[0] + f[2]) + (f[1] + f[3]));
}

// The float chains of the scalar order, from the stored differences (used when the exactness
// check fails).
inline void mismatch_float(const Ws& s, float* b) {
  __m128 px = _mm_setzero_ps(), py = _mm_setzero_ps();
  float tx = 0, ty = 0;
  for (int y = 0; y < s.win; ++y) {
    const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * s.ts;
    for (int g = 0; g < s.ng; ++g) {
      const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.diff + o + 8 * g));
      const __m128i gx = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.tgx + o + 8 * g));
      const __m128i gy = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.tgy + o + 8 * g));
      px = _mm_add_ps(px, _mm_cvtepi32_ps(_mm_madd_epi16(d, gx)));
      py = _mm_add_ps(py, _mm_cvtepi32_ps(_mm_madd_epi16(d, gy)));
    }
    const std::int32_t* d = s.tdiff + 8 * y;
    const std::int32_t* gx = s.tgx32 + 8 * y;
    const std::int32_t* gy = s.tgy32 + 8 * y;
    for (int c = 0; c < s.tw; ++c) {
      tx += static_cast<float>(d[c] * static_cast<std::int16_t>(gx[c]));
      ty += static_cast<float>(d[c] * static_cast<std::int16_t>(gy[c]));
    }
  }
  b[0] = combine(px, tx);
  b[1] = combine(py, ty);
}

}  // namespace
}  // namespace landsight::lk_x86
