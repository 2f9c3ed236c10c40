// segment/avx2 — the exact-mode label grid's fast path (simd/segment_driver.h) with AVX2; the
// shared driver does everything else (sampled mode, integral image, box sums, the wide path).
//
// Lanes: the (up to 32) textons are the int32 lanes of four 8-lane vectors. Per position, the
// bounds g_k = ||T_k||^2 - 2 P.T_k are `pairs` vpmaddwd of a broadcast pair of int16 block sums
// with the texton table's matching pairs (6 x 4 at 3 channels). The first texton is the lane with
// the smallest key (g & ~31) | lane (the smallest g to within 31: any texton would be correct,
// this one is the nearest ~95% of the time). Its e = ||t||^2 - 2 p.t is vpmaddwd over the
// patch's contiguous int16 values in the ring (7 vectors at 6x6x3; the padding multiplies texton
// zeros). Lanes with g > n e + c0 are pruned by one compare per vector; the others (the packed
// sign mask, ~0.5 per position) are kept per position and resolved after the row (positions
// with any found 8 at a time) with the same exact e, ties to the lowest index. Tails: none; rows of any width, textons <= 32 (more: the driver runs
// the scalar kernel). Every load stays inside the driver's buffers (the ring carries kValuePad
// spare values).
#include <immintrin.h>

#include <cstdint>

#include "simd/segment_driver.h"
#include "simd/segment_rows.h"

namespace landsight::avx2 {
namespace {

using segment_driver::FastTables;
using segment_driver::RowInputs;
using segment_driver::RowScratch;

using Vec = __m256i;

// Bit b of the mask packed from the four compare vectors (packs_epi32 then packs_epi16 work per
// 128-bit half) belongs to lane kBitLane[b]; kLaneBit is the inverse.
constexpr std::uint8_t kBitLane[32] = {0,  1,  2,  3,  8,  9,  10, 11, 16, 17, 18,
                                       19, 24, 25, 26, 27, 4,  5,  6,  7,  12, 13,
                                       14, 15, 20, 21, 22, 23, 28, 29, 30, 31};
constexpr std::uint8_t kLaneBit[32] = {0,  1,  2,  3,  16, 17, 18, 19, 4,  5,  6,
                                       7,  20, 21, 22, 23, 8,  9,  10, 11, 24, 25,
                                       26, 27, 12, 13, 14, 15, 28, 29, 30, 31};

inline Vec load(const void* p) { return _mm256_loadu_si256(static_cast<const Vec*>(p)); }

// sum_i a[i] * b[i] over kVectors x 16 int16 (kVectors = 0: `vectors`, a run-time count).
template <int kVectors>
inline std::int32_t dot(const std::int16_t* a, const std::int16_t* b, int vectors) {
  const int count = kVectors > 0 ? kVectors : vectors;
  Vec s0 = _mm256_madd_epi16(load(a), load(b));
  Vec s1 = _mm256_setzero_si256();
  int i = 1;
  for (; i + 2 <= count; i += 2) {
    s1 = _mm256_add_epi32(s1, _mm256_madd_epi16(load(a + 16 * i), load(b + 16 * i)));
    s0 = _mm256_add_epi32(s0, _mm256_madd_epi16(load(a + 16 * i + 16), load(b + 16 * i + 16)));
  }
  if (i < count) s1 = _mm256_add_epi32(s1, _mm256_madd_epi16(load(a + 16 * i), load(b + 16 * i)));
  const Vec s = _mm256_add_epi32(s0, s1);
  __m128i h = _mm_add_epi32(_mm256_castsi256_si128(s), _mm256_extracti128_si256(s, 1));
  h = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0x4e));
  h = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0xb1));
  return _mm_cvtsi128_si32(h);
}

// One output row. kPairs fixes the channel count (2: 1, 4: 2, 6: 3) and so the byte steps of
// the pair sources (segment_rows.h: channel pairs step 2 * channels, odd-channel pairs 4).
template <int kPairs, int kVectors>
void label_row(const FastTables& t, const RowInputs& in, const RowScratch& s, std::uint16_t* out) {
  constexpr int kChannels = kPairs == 6 ? 3 : (kPairs == 4 ? 2 : 1);
  constexpr int kChannelPairs = 4 * (kChannels / 2);
  const std::int32_t* tp = t.pair_weights;  // [pair][32 lanes]
  const std::int32_t* tn = t.block_norms;
  const Vec low = _mm256_set1_epi32(~31);
  const Vec id0 = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const Vec id1 = _mm256_add_epi32(id0, _mm256_set1_epi32(8));
  const Vec id2 = _mm256_add_epi32(id0, _mm256_set1_epi32(16));
  const Vec id3 = _mm256_add_epi32(id0, _mm256_set1_epi32(24));
  const std::uint8_t* base[kPairs];
  for (int i = 0; i < kPairs; ++i) base[i] = in.pair_base[i];
  const int pv = t.padded_values, vectors = pv / 16;
  const std::ptrdiff_t patch_step = static_cast<std::ptrdiff_t>(kChannels) * t.patch;
  const std::int16_t* ring = in.ring;
  const std::int16_t* textons = in.textons;
  const std::int32_t* tnorm = t.texton_norms;
  const std::int32_t* c0 = in.c0;
  std::int32_t* best_e = s.best;
  // Per position the lanes still to check (bit b: lane kBitLane[b]); 8 zeros past the row's end
  // for the scan below.
  std::uint32_t* live_mask = s.list;
  for (int i = 0; i < 8; ++i) live_mask[in.cols + i] = 0;

  for (int x = 0; x < in.cols; ++x) {
    Vec b[kPairs];
    for (int i = 0; i < kPairs; ++i) {
      const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(x) * (i < kChannelPairs ? 2 * kChannels : 4);
      b[i] = _mm256_set1_epi32(segment_rows::load32(base[i] + offset));
    }
    Vec g[4];
    for (int v = 0; v < 4; ++v) {
      Vec acc0 = load(tn + 8 * v);
      Vec acc1 = _mm256_madd_epi16(b[0], load(tp + 8 * v));
      for (int i = 1; i + 1 < kPairs; i += 2) {
        acc0 = _mm256_add_epi32(acc0, _mm256_madd_epi16(b[i], load(tp + 32 * i + 8 * v)));
        acc1 = _mm256_add_epi32(acc1, _mm256_madd_epi16(b[i + 1], load(tp + 32 * (i + 1) + 8 * v)));
      }
      if (kPairs % 2 == 0) acc0 = _mm256_add_epi32(acc0, _mm256_madd_epi16(b[kPairs - 1], load(tp + 32 * (kPairs - 1) + 8 * v)));
      g[v] = _mm256_add_epi32(acc0, acc1);
    }
    const Vec k0 = _mm256_or_si256(_mm256_and_si256(g[0], low), id0);
    const Vec k1 = _mm256_or_si256(_mm256_and_si256(g[1], low), id1);
    const Vec k2 = _mm256_or_si256(_mm256_and_si256(g[2], low), id2);
    const Vec k3 = _mm256_or_si256(_mm256_and_si256(g[3], low), id3);
    const Vec m = _mm256_min_epi32(_mm256_min_epi32(k0, k1), _mm256_min_epi32(k2, k3));
    __m128i m4 = _mm_min_epi32(_mm256_castsi256_si128(m), _mm256_extracti128_si256(m, 1));
    m4 = _mm_min_epi32(m4, _mm_shuffle_epi32(m4, 0x4e));
    m4 = _mm_min_epi32(m4, _mm_shuffle_epi32(m4, 0xb1));
    const int first = _mm_cvtsi128_si32(m4) & 31;

    const std::int16_t* patch = ring + x * patch_step;
    const std::int32_t e =
        dot<kVectors>(patch, textons + static_cast<std::ptrdiff_t>(first) * pv, vectors) + tnorm[first];
    const Vec h = _mm256_set1_epi32(e + c0[x]);
    const Vec p01 = _mm256_packs_epi32(_mm256_cmpgt_epi32(g[0], h), _mm256_cmpgt_epi32(g[1], h));
    const Vec p23 = _mm256_packs_epi32(_mm256_cmpgt_epi32(g[2], h), _mm256_cmpgt_epi32(g[3], h));
    std::uint32_t live = ~static_cast<std::uint32_t>(_mm256_movemask_epi8(_mm256_packs_epi16(p01, p23)));
    live &= ~(1u << kLaneBit[first]);
    best_e[x] = e;
    out[x] = static_cast<std::uint16_t>(first);
    live_mask[x] = live;
  }

  // The survivors, found 8 positions at a time (most positions have none).
  for (int x0 = 0; x0 < in.cols; x0 += 8) {
    const Vec m = load(live_mask + x0);
    std::uint32_t any = static_cast<std::uint32_t>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(m, _mm256_setzero_si256()))));
    any = ~any & 0xffu;
    while (any != 0) {
      const int x = x0 + __builtin_ctz(any);
      any &= any - 1;
      const std::int16_t* patch = ring + x * patch_step;
      std::uint32_t live = live_mask[x];
      std::int32_t be = best_e[x];
      int best = out[x];
      do {
        const int k = kBitLane[__builtin_ctz(live)];
        live &= live - 1;
        const std::int32_t e = dot<kVectors>(patch, textons + static_cast<std::ptrdiff_t>(k) * pv, vectors) + tnorm[k];
        if (e < be || (e == be && k < best)) {
          be = e;
          best = k;
        }
      } while (live != 0);
      out[x] = static_cast<std::uint16_t>(best);
    }
  }
}

struct Row {
  template <int kPairs, int kVectors>
  static void run(const FastTables& t, const RowInputs& in, const RowScratch& scratch,
                  std::uint16_t* out) {
    label_row<kPairs, kVectors>(t, in, scratch, out);
  }
};

void label_grid(const segment_driver::GridJob& job) { segment_rows::label_grid_by_shape<Row>(job); }

constexpr segment_driver::SegmentKernels kKernels = {"avx2", 32, &label_grid};

}  // namespace

const segment_driver::SegmentKernels* segment_kernels() { return &kKernels; }

}  // namespace landsight::avx2
