// segment/avx512's dense label grid (simd/segment_driver.h, "The dense path"): every texton's
// exact distance at every position, the positions as the lanes, by VNNI byte products. Compiled
// with -mavx512f -mavx512bw -mavx512vl -mavx512vnni, like segment_avx512.cpp.
//
// Per output row, blocks of 64 positions (four registers of 16) against T textons at a time
// (T = 4, 5 or 6, whichever pads the dictionary least): T x 4 int32 accumulators, and for each
// word of the plan four loads of 16 positions' words, T broadcasts of the textons' words, T x 4
// vpdpbusd (four u8 x s8 products per lane). Then key_k - 2 s.t per lane, and a running minimum
// over the textons in index order (strictly smaller replaces: ties to the lowest index). The
// work is textons x plan words vpdpbusd per 16 positions (50 x 27 at the landsight preset's
// settings) whatever the image shows; the bounds kernel of segment_avx512.cpp prunes well on
// smooth ground and poorly on fine, high-contrast texture.
//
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

constexpr int kGroups = kDenseBlock / 16;  // registers of positions per block

// The vpermd and vpshufb patterns for `channels` (built once per label grid, not per row).
struct PhaseShuffle {
  __m512i gather;
  __m512i shuffle;
};
PhaseShuffle phase_shuffle(int channels) {
  alignas(64) std::int32_t dwords[16];
  alignas(64) std::int8_t bytes[64];
  for (int lane = 0; lane < 4; ++lane) {
    for (int i = 0; i < 4; ++i) {
      dwords[4 * lane + i] = channels * lane + i;
      for (int j = 0; j < 4; ++j) bytes[16 * lane + 4 * i + j] = static_cast<std::int8_t>(channels * i + j);
    }
  }
  return {_mm512_load_si512(dwords), _mm512_load_si512(bytes)};
}

// Phase r of one image row (simd/segment_driver.h): word x = bytes C x + r .. C x + r + 3 of
// the row, each minus 128 (xor 0x80), for x in [0, stride). Bytes past the row's end are not
// read (masked loads) and hold -128: they meet only zero texton bytes or positions past the
// last one, whose labels are not stored.
// Sixteen words per step: the 128-bit lane L of the result needs the row's bytes from 4 C L on
// (dword C L), gathered by one vpermd, then word i of the lane is bytes C i + j of it (vpshufb).
void build_phase(std::uint32_t* out, const std::uint8_t* row, int row_bytes, int channels, int r, int stride,
                 const PhaseShuffle& pattern) {
  const __m512i gather = pattern.gather;
  const __m512i shuffle = pattern.shuffle;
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

// The seam of image row a (simd/segment_driver.h): word x = row a's bytes C x + L - 2 and
// C x + L - 1, then row a + 1's bytes C x and C x + 1, from their phases ((L - 2) % C at word
// x + (L - 2) / C, and 0 at word x). Words past the last whole step are zero.
void build_seam(std::uint32_t* out, const std::uint32_t* row_a, const std::uint32_t* row_b, int offset, int stride) {
  const __m512i low = _mm512_set1_epi32(0xffff);
  int x0 = 0;
  for (; x0 + 16 + offset <= stride; x0 += 16) {
    const __m512i a = _mm512_and_si512(_mm512_loadu_si512(row_a + x0 + offset), low);
    const __m512i b = _mm512_slli_epi32(_mm512_loadu_si512(row_b + x0), 16);
    _mm512_storeu_si512(out + x0, _mm512_or_si512(a, b));
  }
  for (; x0 < stride; x0 += 16) _mm512_storeu_si512(out + x0, _mm512_setzero_si512());
}

// The labels of output row y, T textons at a time; `words[j]` is plan word j's 32-bit word of
// position 0 in this row (its image row's buffer plus its offset).
template <int T>
void label_row(const DenseTables& t, const std::uint32_t* const* words, int cols, std::uint16_t* out) {
  const int n = t.words;
  // The running minimum and its texton live in memory between texton passes, leaving the 32
  // vector registers to the T x 4 accumulators, the 4 loads and the broadcast; the accumulators
  // are pinned to registers after every update (an empty asm): without it GCC 12 copied them
  // between registers and spilled some inside the inner loop, 1.6x slower.
  alignas(64) std::int32_t best[kDenseBlock];
  alignas(64) std::int32_t label[kDenseBlock];
  const std::uint32_t* at[segment_driver::kDenseMaxWords];  // words[j] + x0
  for (int x0 = 0; x0 < cols; x0 += kDenseBlock) {
    for (int j = 0; j < n; ++j) at[j] = words[j] + x0;
    for (int i = 0; i < kDenseBlock; ++i) {
      best[i] = 0x7fffffff;
      label[i] = 0;
    }
    for (int k0 = 0; k0 < t.textons; k0 += T) {
      __m512i acc[T][kGroups];
#pragma GCC unroll 8
      for (int i = 0; i < T; ++i)
#pragma GCC unroll 4
        for (int g = 0; g < kGroups; ++g) acc[i][g] = _mm512_setzero_si512();
      // Word j of textons k0 .. k0 + T - 1: tw[j * padded + i], one pointer with constant
      // offsets (few general registers: with T + 4 of them GCC spilled the vector ones).
      const std::uint32_t* tw = t.texton_words + k0;
      for (int j = 0; j < n; ++j, tw += t.padded) {
        const std::uint32_t* src = at[j];
        __m512i v[kGroups];
#pragma GCC unroll 4
        for (int g = 0; g < kGroups; ++g) v[g] = _mm512_loadu_si512(src + 16 * g);
#pragma GCC unroll 8
        for (int i = 0; i < T; ++i) {
          const __m512i w = _mm512_set1_epi32(static_cast<int>(tw[i]));
#pragma GCC unroll 4
          for (int g = 0; g < kGroups; ++g) {
            acc[i][g] = _mm512_dpbusd_epi32(acc[i][g], w, v[g]);
            __asm__("" : "+v"(acc[i][g]));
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
          const __m512i b = _mm512_load_si512(best + 16 * g);
          const __mmask16 closer = _mm512_cmplt_epi32_mask(d, b);
          _mm512_store_si512(best + 16 * g, _mm512_mask_mov_epi32(b, closer, d));
          _mm512_mask_store_epi32(label + 16 * g, closer, k);
        }
      }
    }
    for (int g = 0; g < kGroups; ++g) {
      const int x = x0 + 16 * g;
      if (x >= cols) break;
      const int left = cols - x < 16 ? cols - x : 16;
      _mm512_mask_cvtepi32_storeu_epi16(out + x, static_cast<__mmask16>((1u << left) - 1),
                                        _mm512_load_si512(label + 16 * g));
    }
  }
}

template <int T>
void label_rows(const GridJob& job) {
  const DenseTables& t = *job.dense;
  const int p = t.patch, ch = t.channels, stride = job.phase_stride;
  const int cols = job.width - p + 1, rows = job.height - p + 1, row_bytes = job.width * ch;
  const bool seam = t.buffers > ch;
  const int tail = p * ch - 2;  // the seam's first byte in its row
  auto slot = [&](int image_row) {
    return job.phases + static_cast<std::ptrdiff_t>(image_row % p) * t.buffers * stride;
  };
  const PhaseShuffle pattern = phase_shuffle(ch);
  auto enter = [&](int image_row) {
    std::uint32_t* into = slot(image_row);
    const std::uint8_t* src = job.image + static_cast<std::ptrdiff_t>(image_row) * job.stride;
    for (int r = 0; r < ch; ++r) build_phase(into + static_cast<std::ptrdiff_t>(r) * stride, src, row_bytes, ch, r, stride, pattern);
    if (seam && image_row > 0) {
      // The seam of the row above, now that both of its rows are in.
      std::uint32_t* above = slot(image_row - 1);
      build_seam(above + static_cast<std::ptrdiff_t>(ch) * stride, above + static_cast<std::ptrdiff_t>(tail % ch) * stride,
                 into, tail / ch, stride);
    }
  };
  for (int r = 0; r + 1 < p; ++r) enter(r);
  const std::uint32_t* words[segment_driver::kDenseMaxWords];
  for (int y = 0; y < rows; ++y) {
    enter(y + p - 1);
    for (int j = 0; j < t.words; ++j) {
      const segment_driver::DenseWord& w = t.plan[j];
      words[j] = slot(y + w.dy) + static_cast<std::ptrdiff_t>(w.buffer) * stride + w.offset;
    }
    label_row<T>(t, words, cols, job.labels + static_cast<std::ptrdiff_t>(y) * cols);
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
