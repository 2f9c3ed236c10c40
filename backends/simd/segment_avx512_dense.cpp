// segment/avx512's dense label grid (simd/segment_driver.h, "The dense path"): every texton's
// exact distance at every position, the positions as the lanes, by VNNI byte products. Compiled
// with -mavx512f -mavx512bw -mavx512vl -mavx512vnni, like segment_avx512.cpp.
//
// Per output row, blocks of 64 positions (four registers of 16) against T textons at a time
// (T = 4, 5 or 6, whichever pads the dictionary least): T x 4 int32 accumulators, and for each
// (patch row, word) four loads of 16 positions' words from the row's phase, T broadcasts of the
// textons' words, T x 4 vpdpbusd (four u8 x s8 products per lane). Then key_k - 2 s.t per lane,
// and a running minimum over the textons in index order (strictly smaller replaces: ties to the
// lowest index). The work is textons x patch x ceil(patch * channels / 4) vpdpbusd per 16
// positions (50 x 6 x 5 at the landsight preset's settings) whatever the image shows; the
// bounds kernel of segment_avx512.cpp prunes well on smooth ground and poorly on fine,
// high-contrast texture.
// GCC 12's -Wmaybe-uninitialized false positive in its AVX-512 intrinsics (GCC bug 105593, see
// segment_avx512.cpp): silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "simd/segment_driver.h"

namespace landsight::avx512 {
namespace {

using segment_driver::DenseTables;
using segment_driver::GridJob;
using segment_driver::kDenseBlock;
using segment_driver::kDenseMaxQuads;

constexpr int kGroups = kDenseBlock / 16;  // registers of positions per block

// Phase r of one image row (simd/segment_driver.h): word x = bytes C x + r .. C x + r + 3 of
// the row, each minus 128 (xor 0x80), for x in [0, stride). Bytes past the row's end read as
// zero (masked loads): they meet only zero texton bytes or positions past the last one.
// Sixteen words per step: the 128-bit lane L of the result needs the row's bytes from 4 C L on
// (dword C L), gathered by one vpermd, then word i of the lane is bytes C i + j of it (vpshufb).
void build_phase(std::uint32_t* out, const std::uint8_t* row, int row_bytes, int channels, int r, int stride) {
  alignas(64) std::int32_t dwords[16];
  alignas(64) std::int8_t bytes[64];
  for (int lane = 0; lane < 4; ++lane) {
    for (int i = 0; i < 4; ++i) {
      dwords[4 * lane + i] = channels * lane + i;
      for (int j = 0; j < 4; ++j) bytes[16 * lane + 4 * i + j] = static_cast<std::int8_t>(channels * i + j);
    }
  }
  const __m512i gather = _mm512_load_si512(dwords);
  const __m512i shuffle = _mm512_load_si512(bytes);
  const __m512i bias = _mm512_set1_epi8(static_cast<char>(0x80));
  for (int x0 = 0; x0 < stride; x0 += 16) {
    const std::ptrdiff_t start = static_cast<std::ptrdiff_t>(channels) * x0 + r;
    const std::ptrdiff_t left = row_bytes - start;
    __m512i v;
    if (left >= 64) {
      v = _mm512_loadu_si512(row + start);
    } else if (left > 0) {
      v = _mm512_maskz_loadu_epi8(~std::uint64_t{0} >> (64 - left), row + start);
    } else {
      v = _mm512_setzero_si512();
    }
    v = _mm512_shuffle_epi8(_mm512_permutexvar_epi32(gather, v), shuffle);
    _mm512_storeu_si512(out + x0, _mm512_xor_si512(v, bias));
  }
}

// The labels of output row y, T textons at a time. `slots[dy]`: the phases of image row y + dy.
template <int T>
void label_row(const DenseTables& t, const std::uint32_t* const* slots, const int* offset, int cols,
               std::uint16_t* out) {
  const int p = t.patch, quads = t.quads;
  const std::ptrdiff_t texton_words = static_cast<std::ptrdiff_t>(p) * quads;
  for (int x0 = 0; x0 < cols; x0 += kDenseBlock) {
    __m512i best[kGroups], label[kGroups];
    for (int g = 0; g < kGroups; ++g) {
      best[g] = _mm512_set1_epi32(0x7fffffff);
      label[g] = _mm512_setzero_si512();
    }
    for (int k0 = 0; k0 < t.textons; k0 += T) {
      __m512i acc[T][kGroups];
#pragma GCC unroll 8
      for (int i = 0; i < T; ++i)
#pragma GCC unroll 4
        for (int g = 0; g < kGroups; ++g) acc[i][g] = _mm512_setzero_si512();
      const std::uint32_t* words = t.words + k0 * texton_words;
      for (int dy = 0; dy < p; ++dy, words += quads) {
        const std::uint32_t* row = slots[dy] + x0;
        for (int q = 0; q < quads; ++q) {
          const std::uint32_t* src = row + offset[q];
          __m512i v[kGroups];
#pragma GCC unroll 4
          for (int g = 0; g < kGroups; ++g) v[g] = _mm512_loadu_si512(src + 16 * g);
#pragma GCC unroll 8
          for (int i = 0; i < T; ++i) {
            const __m512i w = _mm512_set1_epi32(static_cast<int>(words[i * texton_words + q]));
#pragma GCC unroll 4
            for (int g = 0; g < kGroups; ++g) acc[i][g] = _mm512_dpbusd_epi32(acc[i][g], w, v[g]);
          }
        }
      }
#pragma GCC unroll 8
      for (int i = 0; i < T; ++i) {
        const __m512i key = _mm512_set1_epi32(t.keys[k0 + i]);
        const __m512i k = _mm512_set1_epi32(k0 + i);
#pragma GCC unroll 4
        for (int g = 0; g < kGroups; ++g) {
          const __m512i d = _mm512_sub_epi32(key, _mm512_add_epi32(acc[i][g], acc[i][g]));
          const __mmask16 closer = _mm512_cmplt_epi32_mask(d, best[g]);
          best[g] = _mm512_mask_mov_epi32(best[g], closer, d);
          label[g] = _mm512_mask_mov_epi32(label[g], closer, k);
        }
      }
    }
    for (int g = 0; g < kGroups; ++g) {
      const int x = x0 + 16 * g;
      if (x >= cols) break;
      const int n = cols - x < 16 ? cols - x : 16;
      _mm512_mask_cvtepi32_storeu_epi16(out + x, static_cast<__mmask16>((1u << n) - 1), label[g]);
    }
  }
}

template <int T>
void label_rows(const GridJob& job) {
  const DenseTables& t = *job.dense;
  const int p = t.patch, ch = t.channels, stride = job.phase_stride;
  const int cols = job.width - p + 1, rows = job.height - p + 1, row_bytes = job.width * ch;
  // Word q of a patch row: phase (4 q) % C, word x + (4 q) / C; the phases in use.
  int offset[kDenseMaxQuads];
  bool used[segment_driver::kMaxChannels] = {};
  for (int q = 0; q < t.quads; ++q) {
    offset[q] = (4 * q) % ch * stride + (4 * q) / ch;
    used[(4 * q) % ch] = true;
  }
  auto enter = [&](int image_row) {
    std::uint32_t* slot = job.phases + static_cast<std::ptrdiff_t>(image_row % p) * ch * stride;
    const std::uint8_t* src = job.image + static_cast<std::ptrdiff_t>(image_row) * job.stride;
    for (int r = 0; r < ch; ++r) {
      if (used[r]) build_phase(slot + static_cast<std::ptrdiff_t>(r) * stride, src, row_bytes, ch, r, stride);
    }
  };
  for (int r = 0; r + 1 < p; ++r) enter(r);
  const std::uint32_t* slots[segment_driver::kDenseMaxPatch];
  for (int y = 0; y < rows; ++y) {
    enter(y + p - 1);
    for (int dy = 0; dy < p; ++dy) {
      slots[dy] = job.phases + static_cast<std::ptrdiff_t>((y + dy) % p) * ch * stride;
    }
    label_row<T>(t, slots, offset, cols, job.labels + static_cast<std::ptrdiff_t>(y) * cols);
  }
}

}  // namespace

// T: the textons per pass that pad the dictionary least (the padding textons cost as much as
// real ones), 5 where that ties (measured the fastest of the three at 30 and 50 textons).
void dense_label_grid(const GridJob& job) {
  const int k = job.dense->textons;
  auto padded = [k](int per_pass) { return (k + per_pass - 1) / per_pass * per_pass; };
  const int p5 = padded(5), p4 = padded(4), p6 = padded(6);
  if (p5 <= p4 && p5 <= p6) {
    label_rows<5>(job);
  } else if (p6 <= p4) {
    label_rows<6>(job);
  } else {
    label_rows<4>(job);
  }
}

}  // namespace landsight::avx512
