// The x86 segment kernel: the exact-mode label grid's fast path (simd/segment_driver.h), written
// once over the vector width (x86_vec_flow.h; the file of each target defines
// LANDSIGHT_X86_TARGET and instantiates it, see there for why). The shared driver does
// everything else (sampled mode, integral image, box sums, the wide path).
//
// Lanes: the (up to 64) textons are the int32 lanes of 32 / kI32 vectors per lane group of 32
// (eight at SSE4.1, four at AVX2; one group up to 32 textons, two up to 64). Per position, the
// bounds g_k = ||T_k||^2 - 2 P.T_k are `pairs` pmaddwd of a broadcast pair of int16 block sums
// with the texton table's matching pairs. The first texton is the lane with the smallest key
// (g & ~(L - 1)) | lane, L the lanes (the smallest g to within L - 1: any texton would be
// correct, this one is the nearest ~95% of the time). Its e = ||t||^2 - 2 p.t is pmaddwd over the
// patch's contiguous int16 values in the ring (the padding multiplies texton zeros). Lanes with
// g > n e + c0 are pruned by one compare per vector; the others (the packed sign mask, ~0.5 per
// position) are kept per position and resolved after the row (positions with any found kI32 at
// a time) with the same exact e, ties to the lowest index. The per-position work runs in chunks
// of positions, one pass per step (see label_row). Tails: none; rows of any width, textons <= 64
// (more: the driver runs the scalar kernel). Every load stays inside the driver's buffers (the
// ring carries kValuePad spare values; the survivor list holds the two mask halves with spare
// entries).
#pragma once

#include <cstddef>
#include <cstdint>

#include "simd/segment_driver.h"
#include "simd/segment_rows.h"
#include "simd/x86_vec_flow.h"

namespace landsight::LANDSIGHT_X86_TARGET {
namespace {
namespace segment_x86 {

using segment_driver::FastTables;
using segment_driver::RowInputs;
using segment_driver::RowScratch;
using segment_rows::lowest_bit;
using segment_rows::MaskOf;

// sum_i a[i] * b[i] over kVectors x 16 int16 (kVectors = 0: `vectors`, a run-time count), with
// two accumulators (integer sums: any order gives the same total).
template <class W, int kVectors>
[[gnu::always_inline]] inline std::int32_t dot(const std::int16_t* a, const std::int16_t* b,
                                               int vectors) {
  using V = typename W::V;
  const int n = (kVectors > 0 ? kVectors : vectors) * (16 / W::kI16);
  V s0 = W::madd16(W::load(a), W::load(b));
  V s1 = W::zero();
  int i = 1;
  for (; i + 2 <= n; i += 2) {
    s1 = W::add32(s1, W::madd16(W::load(a + W::kI16 * i), W::load(b + W::kI16 * i)));
    s0 = W::add32(s0, W::madd16(W::load(a + W::kI16 * (i + 1)), W::load(b + W::kI16 * (i + 1))));
  }
  if (i < n) s1 = W::add32(s1, W::madd16(W::load(a + W::kI16 * i), W::load(b + W::kI16 * i)));
  return W::hsum32(W::add32(s0, s1));
}

// The texton of bit b of a pruning mask, and the bit of texton k (the packs' order, see
// pack_masks32 in x86_vec_flow.h: the identity at SSE4.1).
// Each pack covers 32 lanes (textons 32 q .. 32 q + 31 in bits 32 q .. 32 q + 31).
template <class W>
inline int lane_of_bit(int b) {
  if constexpr (W::kPackPermutes) return (b & ~31) | W::kPackedLane[b & 31];
  return b;
}
template <class W>
inline int bit_of_lane(int k) {
  if constexpr (W::kPackPermutes) return (k & ~31) | W::kPackedByte[k & 31];
  return k;
}

// The lane-wise minimum of n vectors, as a balanced tree (written out at compile time: a loop
// here stays a loop, through memory).
template <class W, int kCount>
[[gnu::always_inline]] inline typename W::V min_tree(const typename W::V* v) {
  if constexpr (kCount == 1) {
    return v[0];
  } else {
    return W::min32(min_tree<W, kCount / 2>(v), min_tree<W, kCount / 2>(v + kCount / 2));
  }
}

// One output row. kPairs fixes the channel count (2: 1, 4: 2, 6: 3) and so the byte steps of
// the pair sources (segment_rows.h: channel pairs step 2 * channels, odd-channel pairs 4).
// kSets: the textons' lane groups of 32 (1: up to 32 textons, 2: up to 64).
template <class W, int kPairs, int kVectors, int kSets>
void label_row(const FastTables& t, const RowInputs& in, const RowScratch& s, std::uint16_t* out) {
  using V = typename W::V;
  using Mask = MaskOf<kSets>;
  constexpr int kLanes = W::kI32;
  constexpr int kTextonLanes = 32 * kSets;       // t.lanes
  constexpr int kGroups = kTextonLanes / kLanes;  // vectors of textons
  constexpr int kChannels = kPairs == 6 ? 3 : (kPairs == 4 ? 2 : 1);
  constexpr int kChannelPairs = 4 * (kChannels / 2);
  const std::int32_t* tp = t.pair_weights;  // [pair][32 lanes]
  const std::int32_t* tn = t.block_norms;
  const V low = W::set1_32(~(kTextonLanes - 1));
  V id[kGroups];
  for (int v = 0; v < kGroups; ++v) id[v] = W::add32(W::iota32(), W::set1_32(kLanes * v));
  const std::uint8_t* base[kPairs];
  for (int i = 0; i < kPairs; ++i) base[i] = in.pair_base[i];
  const int pv = t.padded_values, vectors = pv / 16;
  const std::ptrdiff_t patch_step = static_cast<std::ptrdiff_t>(kChannels) * t.patch;
  const std::int16_t* ring = in.ring;
  const std::int16_t* textons = in.textons;
  const std::int32_t* tnorm = t.texton_norms;
  const std::int32_t* c0 = in.c0;
  std::int32_t* best_e = s.best;
  // Per position the lanes still to check (bit b: texton lane_of_bit(b)), the low 32 bits in
  // live_mask and, with two lane groups, the high ones in live_high; kLanes zeros past the row's
  // end of each for the scan below.
  std::uint32_t* live_mask = s.list;
  std::uint32_t* live_high = s.list + in.cols + kLanes;
  for (int i = 0; i < kLanes; ++i) live_mask[in.cols + i] = live_high[in.cols + i] = 0;

  // The row in chunks of kChunk positions, each in three passes (bounds and first texton; its
  // exact e; pruning). One pass per position would chain ~70 cycles of latency (bounds, their
  // minimum, the dependent texton load, the dot product, its sum, the compares): too long for
  // out-of-order execution to overlap more than one position. Split, each pass's chain is short
  // and the positions of a chunk run side by side. The chunk's bounds wait in g_buf (kChunk x 32
  // int32 = 8 KiB on the stack: in L1).
  constexpr int kChunk = 64;
  alignas(32) std::int32_t g_buf[kChunk * kTextonLanes];
  alignas(32) std::int32_t h_buf[kChunk];
  for (int x0 = 0; x0 < in.cols; x0 += kChunk) {
    const int n = in.cols - x0 < kChunk ? in.cols - x0 : kChunk;
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      V b[kPairs];
      for (int j = 0; j < kPairs; ++j) {
        const std::ptrdiff_t offset =
            static_cast<std::ptrdiff_t>(x) * (j < kChannelPairs ? 2 * kChannels : 4);
        b[j] = W::set1_32(segment_rows::load32(base[j] + offset));
      }
      V key[kGroups];
      for (int v = 0; v < kGroups; ++v) {
        V acc0 = W::load(tn + kLanes * v);
        V acc1 = W::madd16(b[0], W::load(tp + kLanes * v));
        for (int j = 1; j + 1 < kPairs; j += 2) {
          acc0 = W::add32(acc0, W::madd16(b[j], W::load(tp + kTextonLanes * j + kLanes * v)));
          acc1 = W::add32(acc1,
                          W::madd16(b[j + 1], W::load(tp + kTextonLanes * (j + 1) + kLanes * v)));
        }
        if (kPairs % 2 == 0)
          acc0 = W::add32(acc0, W::madd16(b[kPairs - 1],
                                          W::load(tp + kTextonLanes * (kPairs - 1) + kLanes * v)));
        const V g = W::add32(acc0, acc1);
        W::store_aligned(g_buf + kTextonLanes * i + kLanes * v, g);
        key[v] = W::or_(W::and_(g, low), id[v]);
      }
      out[x] = static_cast<std::uint16_t>(W::hmin32(min_tree<W, kGroups>(key)) & (kTextonLanes - 1));
    }
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i, first = out[x];
      const std::int32_t e =
          dot<W, kVectors>(ring + x * patch_step, textons + static_cast<std::ptrdiff_t>(first) * pv,
                           vectors) +
          tnorm[first];
      best_e[x] = e;
      h_buf[i] = e + c0[x];
    }
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      const V h = W::set1_32(h_buf[i]);
      const std::int32_t* g = g_buf + kTextonLanes * i;
      Mask pruned = 0;
      for (int q = 0; q < kGroups / 4; ++q) {
        const V packed = W::pack_masks32(
            W::cmpgt32(W::load_aligned(g + kLanes * (4 * q)), h),
            W::cmpgt32(W::load_aligned(g + kLanes * (4 * q + 1)), h),
            W::cmpgt32(W::load_aligned(g + kLanes * (4 * q + 2)), h),
            W::cmpgt32(W::load_aligned(g + kLanes * (4 * q + 3)), h));
        pruned |= static_cast<Mask>(static_cast<std::uint32_t>(W::movemask8(packed))) << (W::kBytes * q);
      }
      const Mask live = ~pruned & ~(Mask{1} << bit_of_lane<W>(out[x]));
      live_mask[x] = static_cast<std::uint32_t>(live);
      if constexpr (kSets == 2) live_high[x] = static_cast<std::uint32_t>(live >> 32);
    }
  }

  // The survivors, found kLanes positions at a time (most positions have none).
  for (int x0 = 0; x0 < in.cols; x0 += kLanes) {
    V m = W::load(live_mask + x0);
    if constexpr (kSets == 2) m = W::or_(m, W::load(live_high + x0));
    std::uint32_t any = ~W::movemask32(W::cmpeq32(m, W::zero())) & ((1u << kLanes) - 1);
    while (any != 0) {
      const int x = x0 + __builtin_ctz(any);
      any &= any - 1;
      const std::int16_t* patch = ring + x * patch_step;
      Mask live = live_mask[x];
      if constexpr (kSets == 2) live |= static_cast<Mask>(live_high[x]) << 32;
      const int best = segment_rows::nearest_survivor(
          live, best_e[x], out[x], [](int bit) { return lane_of_bit<W>(bit); },
          [&](int k) { return dot<W, kVectors>(patch, textons + static_cast<std::ptrdiff_t>(k) * pv, vectors) + tnorm[k]; });
      out[x] = static_cast<std::uint16_t>(best);
    }
  }
}

template <class W>
struct Row {
  template <int kPairs, int kVectors>
  static void run(const FastTables& t, const RowInputs& in, const RowScratch& scratch,
                  std::uint16_t* out) {
    if (t.lanes > 32) {
      label_row<W, kPairs, kVectors, 2>(t, in, scratch, out);
    } else {
      label_row<W, kPairs, kVectors, 1>(t, in, scratch, out);
    }
  }
};

template <class W>
void label_grid(const segment_driver::GridJob& job) {
  segment_rows::label_grid_by_shape<Row<W>>(job);
}

}  // namespace segment_x86
}  // namespace
}  // namespace landsight::LANDSIGHT_X86_TARGET
