// segment/avx512 — the exact-mode label grid (simd/segment_driver.h) with 512-bit registers:
// AVX-512 F, BW, VL and VNNI. Compiled with those -m flags; runs only where the CPU has all four
// (cpu_has_avx512()). The shared driver does everything else, as for the other CPU backends.
//
// Two kernels. Dictionaries of bytes (every texton value an integer in 0..255: landsight's own,
// whatever their size) take the dense path of segment_avx512_dense.cpp, every distance by byte
// products, whose cost does not depend on the image; it measured faster than the bounds kernel
// below on every frame tried (landsight_bench segment/avx512/320x240/exact, minimum of two
// alternating runs' medians, Zen 5: the benchmark frame 1.55 -> 0.84 ms at 30 textons and
// 2.07 -> 1.38 ms at 50; two frames of the demo's hover over fine grass 2.17 -> 0.81 ms and
// 2.66 -> 1.30 ms). The bounds kernel here serves the other integer
// dictionaries (values beyond a byte, e.g. imported ones in fixed point), up to 64 textons.
//
// The bounds kernel: the same three steps as the x86 kernel of sse41 / avx2 (simd/segment_x86.h), in the same
// chunks of positions, with what 512-bit registers add:
//  - the textons are the int32 lanes of two (up to 32 textons) or four (up to 64) registers,
//    so one lane group is two registers where AVX2 needs four;
//  - every multiply-add of int16 pairs into int32 sums is one VNNI vpdpwssd (AVX2: pmaddwd and
//    an add). vpdpwssd wraps like pmaddwd + add, and the driver proves at configure() that no
//    sum of the fast path leaves int32, so the integers are those of the scalar kernel;
//  - the pruning compares write mask registers, whose bits are the textons in order (no pack of
//    compare results, no movemask, no lane permutation);
//  - exact distances by int16 products, 3.5 registers for 6x6x3 (the last half a masked load,
//    so no read passes the tables' end). Its dictionaries are never bytes (those take the dense
//    path), so the byte products it once had for them are gone;
//  - the two reductions across lanes per position (the smallest key, the first texton's dot
//    product) run for 16 positions at once (reduce16): one by one they were a fifth of the time.
// Labels are exact: the same bounds and the same exact distances, ties to the lowest index.
// Measured against avx2 on the benchmark frame (Zen 5, 320x240, 30 textons, with byte products
// then): 1.11 ms against 1.68 ms.
//
// GCC 12's AVX-512 intrinsics (min, extract, ...) fill their unused merge operand from a
// self-initialised variable, which -Wmaybe-uninitialized reports at every use (GCC bug 105593,
// fixed in GCC 13): silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "simd/segment_driver.h"
#include "simd/segment_rows.h"

namespace landsight::avx512 {
namespace {

using segment_driver::FastTables;
using segment_driver::RowInputs;
using segment_driver::RowScratch;
using segment_rows::MaskOf;

// The sum of the 16 lanes.
inline std::int32_t hsum32(__m512i v) {
  __m256i h = _mm256_add_epi32(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
  __m128i q = _mm_add_epi32(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1));
  q = _mm_add_epi32(q, _mm_shuffle_epi32(q, 0x4e));
  q = _mm_add_epi32(q, _mm_shuffle_epi32(q, 0xb1));
  return _mm_cvtsi128_si32(q);
}

// The 16 int32 lanes of sum_i a[i] * b[i] over kVectors x 16 int16 (kVectors = 0: `vectors`, a
// run-time count), still to be summed across lanes.
template <int kVectors>
[[gnu::always_inline]] inline __m512i dot_lanes(const std::int16_t* a, const std::int16_t* b,
                                                int vectors) {
  const int n = kVectors > 0 ? kVectors : vectors;  // 16-value halves
  __m512i s0 = _mm512_setzero_si512();
  __m512i s1 = _mm512_setzero_si512();
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 = _mm512_dpwssd_epi32(s0, _mm512_loadu_si512(a + 16 * i), _mm512_loadu_si512(b + 16 * i));
    s1 = _mm512_dpwssd_epi32(s1, _mm512_loadu_si512(a + 16 * i + 32),
                             _mm512_loadu_si512(b + 16 * i + 32));
  }
  if (i + 2 <= n) {
    s0 = _mm512_dpwssd_epi32(s0, _mm512_loadu_si512(a + 16 * i), _mm512_loadu_si512(b + 16 * i));
    i += 2;
  }
  if (i < n) {
    const __mmask32 half = 0xffffu;
    s1 = _mm512_dpwssd_epi32(s1, _mm512_maskz_loadu_epi16(half, a + 16 * i),
                             _mm512_maskz_loadu_epi16(half, b + 16 * i));
  }
  return _mm512_add_epi32(s0, s1);
}

// Sixteen reductions at once: lane j of the result is op over the 16 lanes of v[slot_of(j)].
// Four levels, each halving the lanes per input with two shuffles and one op (45 instructions
// for 16 reductions, against 8 per reduction one by one). The shuffles' order transposes a
// 4 x 4 grid, so the input of position j goes in slot slot_of(j) = 4 (j % 4) + j / 4 (its own
// inverse) for the results to come out in order.
constexpr int slot_of(int j) { return 4 * (j % 4) + j / 4; }
template <class Op>
[[gnu::always_inline]] inline __m512i reduce16(const __m512i* v, Op op) {
  __m512i a[8], b[4], c[2];
  for (int i = 0; i < 8; ++i) {
    a[i] = op(_mm512_shuffle_i64x2(v[2 * i], v[2 * i + 1], 0x44),
              _mm512_shuffle_i64x2(v[2 * i], v[2 * i + 1], 0xee));
  }
  for (int i = 0; i < 4; ++i) {
    b[i] = op(_mm512_shuffle_i64x2(a[2 * i], a[2 * i + 1], 0x88),
              _mm512_shuffle_i64x2(a[2 * i], a[2 * i + 1], 0xdd));
  }
  for (int i = 0; i < 2; ++i) {
    c[i] = op(_mm512_unpacklo_epi64(b[2 * i], b[2 * i + 1]),
              _mm512_unpackhi_epi64(b[2 * i], b[2 * i + 1]));
  }
  const __m512 r = _mm512_castsi512_ps(c[0]), q = _mm512_castsi512_ps(c[1]);
  return op(_mm512_castps_si512(_mm512_shuffle_ps(r, q, 0x88)),
            _mm512_castps_si512(_mm512_shuffle_ps(r, q, 0xdd)));
}
struct Min {
  __m512i operator()(__m512i a, __m512i b) const { return _mm512_min_epi32(a, b); }
};
struct Add {
  __m512i operator()(__m512i a, __m512i b) const { return _mm512_add_epi32(a, b); }
};

// One output row; kPairs, kVectors and kSets as in simd/segment_x86.h.
template <int kPairs, int kVectors, int kSets>
void label_row(const FastTables& t, const RowInputs& in, const RowScratch& s, std::uint16_t* out) {
  using Mask = MaskOf<kSets>;
  constexpr int kLanes = 16;
  constexpr int kTextonLanes = 32 * kSets;
  constexpr int kGroups = kTextonLanes / kLanes;
  constexpr int kChannels = kPairs == 6 ? 3 : (kPairs == 4 ? 2 : 1);
  constexpr int kChannelPairs = 4 * (kChannels / 2);
  const std::int32_t* tp = t.pair_weights;
  const std::int32_t* tn = t.block_norms;
  const __m512i low = _mm512_set1_epi32(~(kTextonLanes - 1));
  __m512i id[kGroups];
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int v = 0; v < kGroups; ++v) id[v] = _mm512_add_epi32(iota, _mm512_set1_epi32(kLanes * v));
  __m512i weights[kPairs][kGroups];
  __m512i norms[kGroups];
  for (int v = 0; v < kGroups; ++v) {
    norms[v] = _mm512_loadu_si512(tn + kLanes * v);
    for (int j = 0; j < kPairs; ++j) weights[j][v] = _mm512_loadu_si512(tp + kTextonLanes * j + kLanes * v);
  }
  const std::uint8_t* base[kPairs];
  for (int i = 0; i < kPairs; ++i) base[i] = in.pair_base[i];
  const int pv = t.padded_values, vectors = pv / 16;
  const std::ptrdiff_t patch_step = static_cast<std::ptrdiff_t>(kChannels) * t.patch;
  const std::int16_t* ring = in.ring;
  const std::int16_t* textons = in.textons;
  const std::int32_t* tnorm = t.texton_norms;
  const std::int32_t* c0 = in.c0;
  std::int32_t* best_e = s.best;

  constexpr int kChunk = 64;
  alignas(64) std::int32_t g_buf[kChunk * kTextonLanes];
  alignas(64) std::int32_t h_buf[kChunk];
  // The live textons of each position of the chunk (bits 0-31, and 32-63 in live_high), then
  // 16 zeros: a group of 16 read past the chunk's last position sees no survivors there.
  alignas(64) std::uint32_t live_mask[kChunk + kLanes];
  alignas(64) std::uint32_t live_high[kChunk + kLanes];
  for (int x0 = 0; x0 < in.cols; x0 += kChunk) {
    const int n = in.cols - x0 < kChunk ? in.cols - x0 : kChunk;
    // Passes 1 and 2 in groups of 16 positions, whose reductions run side by side (reduce16).
    // A group past the row's end repeats its last position in the spare lanes, which are not
    // stored.
    for (int i0 = 0; i0 < n; i0 += kLanes) {
      const int valid = n - i0 < kLanes ? n - i0 : kLanes;
      const __mmask16 store = static_cast<__mmask16>((1u << valid) - 1);
      __m512i keys[kLanes];
      for (int slot = 0; slot < kLanes; ++slot) {
        const int j = slot_of(slot) < valid ? slot_of(slot) : valid - 1, x = x0 + i0 + j;
        __m512i b[kPairs];
        for (int p = 0; p < kPairs; ++p) {
          const std::ptrdiff_t offset =
              static_cast<std::ptrdiff_t>(x) * (p < kChannelPairs ? 2 * kChannels : 4);
          b[p] = _mm512_set1_epi32(segment_rows::load32(base[p] + offset));
        }
        __m512i key = _mm512_set1_epi32(0x7fffffff);
        for (int v = 0; v < kGroups; ++v) {
          __m512i g = norms[v];
          for (int p = 0; p < kPairs; ++p) g = _mm512_dpwssd_epi32(g, b[p], weights[p][v]);
          _mm512_store_si512(g_buf + kTextonLanes * (i0 + j) + kLanes * v, g);
          key = _mm512_min_epi32(key, _mm512_ternarylogic_epi32(g, low, id[v], 0xea));  // (g & low) | id
        }
        keys[slot] = key;
      }
      const __m512i first = _mm512_and_si512(reduce16(keys, Min{}), _mm512_set1_epi32(kTextonLanes - 1));
      _mm512_mask_cvtepi32_storeu_epi16(out + x0 + i0, store, first);
      alignas(64) std::int32_t first_of[kLanes];
      _mm512_store_si512(first_of, first);
      __m512i sums[kLanes];
      for (int slot = 0; slot < kLanes; ++slot) {
        const int j = slot_of(slot) < valid ? slot_of(slot) : valid - 1, x = x0 + i0 + j;
        sums[slot] = dot_lanes<kVectors>(
            ring + x * patch_step, textons + static_cast<std::ptrdiff_t>(first_of[j]) * pv, vectors);
      }
      const __m512i dots = reduce16(sums, Add{});
      const __m512i e = _mm512_add_epi32(dots, _mm512_i32gather_epi32(first, tnorm, 4));
      _mm512_mask_storeu_epi32(best_e + x0 + i0, store, e);
      _mm512_store_si512(h_buf + i0, _mm512_add_epi32(e, _mm512_maskz_loadu_epi32(store, c0 + x0 + i0)));
    }
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      const __m512i h = _mm512_set1_epi32(h_buf[i]);
      const std::int32_t* g = g_buf + kTextonLanes * i;
      Mask pruned = 0;
      for (int v = 0; v < kGroups; ++v) {
        pruned |= static_cast<Mask>(_mm512_cmpgt_epi32_mask(_mm512_load_si512(g + kLanes * v), h))
                  << (kLanes * v);
      }
      const Mask live = ~pruned & ~(Mask{1} << out[x]);
      live_mask[i] = static_cast<std::uint32_t>(live);
      if constexpr (kSets == 2) live_high[i] = static_cast<std::uint32_t>(live >> 32);
    }
    for (int i = n; i < n + kLanes; ++i) live_mask[i] = live_high[i] = 0;
    // The survivors' exact distances, chunk by chunk, while the chunk's patches are in cache
    // (measured 1-3 % faster than one pass over the whole row after its pruning).
    for (int i0 = 0; i0 < n; i0 += kLanes) {
      __m512i m = _mm512_load_si512(live_mask + i0);
      if constexpr (kSets == 2) m = _mm512_or_si512(m, _mm512_load_si512(live_high + i0));
      std::uint32_t any = _mm512_test_epi32_mask(m, m);
      while (any != 0) {
        const int i = i0 + __builtin_ctz(any), x = x0 + i;
        any &= any - 1;
        Mask live = live_mask[i];
        if constexpr (kSets == 2) live |= static_cast<Mask>(live_high[i]) << 32;
        const std::int16_t* patch = ring + x * patch_step;
        const int best = segment_rows::nearest_survivor(
            live, best_e[x], out[x], [](int bit) { return bit; }, [&](int k) {
              return hsum32(dot_lanes<kVectors>(patch, textons + static_cast<std::ptrdiff_t>(k) * pv, vectors)) +
                     tnorm[k];
            });
        out[x] = static_cast<std::uint16_t>(best);
      }
    }
  }
}

struct Row {
  template <int kPairs, int kVectors>
  static void run(const FastTables& t, const RowInputs& in, const RowScratch& scratch,
                  std::uint16_t* out) {
    if (t.lanes > 32) {
      label_row<kPairs, kVectors, 2>(t, in, scratch, out);
    } else {
      label_row<kPairs, kVectors, 1>(t, in, scratch, out);
    }
  }
};

// A new image row into the ring (value j to ring[j * p + slot], simd/segment_driver.h) 32
// values at a time: the 32 values' ring words are p registers; in register v, the words of
// this slot are lanes 32 v + lane = j' p + slot, filled by one vpermw of the 32 values and one
// masked store, instead of one scalar store per value (about 4 % of the stage; measured
// 1-2 % faster overall, A/B on the benchmark frame).
class RingScatter {
 public:
  static constexpr int kMaxPatch = 16;
  explicit RingScatter(int patch) : patch_(patch) {
    if (patch_ > kMaxPatch) return;  // larger patches: scalar stores
    for (int slot = 0; slot < patch_; ++slot) {
      for (int v = 0; v < patch_; ++v) {
        std::uint32_t bits = 0;
        for (int lane = 0; lane < 32; ++lane) {
          const int w = 32 * v + lane - slot;
          const bool mine = w >= 0 && w % patch_ == 0;
          index_[slot][v][lane] = static_cast<std::int16_t>(mine ? w / patch_ : 0);
          bits |= (mine ? 1u : 0u) << lane;
        }
        mask_[slot][v] = bits;
      }
    }
  }
  void operator()(std::int16_t* ring, const std::uint8_t* src, int n, int p, int slot) const {
    int j = 0;
    if (p == patch_ && p <= kMaxPatch) {
      for (; j + 32 <= n; j += 32) {
        const __m512i values = _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + j)));
        std::int16_t* words = ring + static_cast<std::ptrdiff_t>(j) * p;
        for (int v = 0; v < p; ++v) {
          const __m512i picked = _mm512_permutexvar_epi16(_mm512_load_si512(index_[slot][v]), values);
          _mm512_mask_storeu_epi16(words + 32 * v, static_cast<__mmask32>(mask_[slot][v]), picked);
        }
      }
    }
    segment_rows::scatter(ring + static_cast<std::ptrdiff_t>(j) * p + slot, src + j, n - j, p);
  }
 private:
  int patch_;
  // Only [slot < patch][v < patch] is filled and read: left uninitialised beyond, so that the
  // per-frame construction writes no more than it uses.
  alignas(64) std::int16_t index_[kMaxPatch][kMaxPatch][32];
  std::uint32_t mask_[kMaxPatch][kMaxPatch];
};

void label_grid(const segment_driver::GridJob& job) {
  const RingScatter into_ring(job.tables->patch);
  segment_rows::label_grid_by_shape<Row>(job, into_ring);
}

}  // namespace
}  // namespace landsight::avx512

const landsight::segment_driver::SegmentKernels* landsight::avx512::segment_kernels() {
  static constexpr segment_driver::SegmentKernels kKernels = {"avx512", 64, &label_grid,
                                                               &dense_label_grid};
  return &kKernels;
}
