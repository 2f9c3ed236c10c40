// segment/neon — the exact-mode label grid's fast path (simd/segment_driver.h) with NEON
// (ARMv7 with NEON and AArch64; only intrinsics both have); the shared driver does everything
// else (sampled mode, integral image, box sums, the wide path).
//
// Lanes: the (up to 64) textons are the int32 lanes of eight 4-lane vectors per lane group of 32
// (one group up to 32 textons, two up to 64). Per position, the bounds g_k = ||T_k||^2 - 2 P.T_k
// are one vmlal_n_s16 per block sum and vector (12 x 8 at 3 channels and one group: int16
// texton weights times the block sum, widened into int32). The first texton is the lane with
// the smallest key (g & ~(L - 1)) | lane, L the lanes (any texton would be correct; this one is
// the nearest ~95% of the time). Its e = ||t||^2 - 2 p.t is vmlal_s16 over the patch's
// contiguous int16 values in the ring (the padding multiplies texton zeros). Lanes with
// g > n e + c0 are pruned by one compare per vector; the survivors (~0.5 per position) are
// queued and resolved after the row with the same exact e, ties to the lowest index. Tails:
// none; textons <= 64 (more: the driver runs the scalar kernel). Every load stays inside the
// driver's buffers.
#include <arm_neon.h>

#include <cstdint>

#include "simd/segment_driver.h"
#include "simd/segment_rows.h"

namespace landsight::neon {
namespace {

using segment_driver::FastTables;
using segment_driver::RowInputs;
using segment_driver::RowScratch;

inline std::int32_t hsum(int32x4_t v) {
  int32x2_t s = vadd_s32(vget_low_s32(v), vget_high_s32(v));
  s = vpadd_s32(s, s);
  return vget_lane_s32(s, 0);
}

// sum_i a[i] * b[i] over `vectors` x 16 int16.
inline std::int32_t dot(const std::int16_t* a, const std::int16_t* b, int vectors) {
  int32x4_t s0 = vdupq_n_s32(0), s1 = vdupq_n_s32(0);
  for (int i = 0; i < 2 * vectors; ++i) {
    const int16x8_t x = vld1q_s16(a + 8 * i), y = vld1q_s16(b + 8 * i);
    s0 = vmlal_s16(s0, vget_low_s16(x), vget_low_s16(y));
    s1 = vmlal_s16(s1, vget_high_s16(x), vget_high_s16(y));
  }
  return hsum(vaddq_s32(s0, s1));
}

constexpr std::uint8_t kBitWeights[16] = {1, 2, 4, 8, 16, 32, 64, 128, 1, 2, 4, 8, 16, 32, 64, 128};

// Bit i set where byte i of v is non-zero (v holds 0x00 or 0xff per byte).
inline std::uint32_t movemask(uint8x16_t v) {
  const uint8x16_t bits = vandq_u8(v, vld1q_u8(kBitWeights));
  const uint64x2_t sums = vpaddlq_u32(vpaddlq_u16(vpaddlq_u8(bits)));
  return static_cast<std::uint32_t>(vgetq_lane_u64(sums, 0) | (vgetq_lane_u64(sums, 1) << 8));
}

// 16 lanes' "g <= h" as bits.
inline std::uint32_t live16(const int32x4_t* g, int32x4_t h) {
  const uint16x8_t a = vcombine_u16(vmovn_u32(vcleq_s32(g[0], h)), vmovn_u32(vcleq_s32(g[1], h)));
  const uint16x8_t b = vcombine_u16(vmovn_u32(vcleq_s32(g[2], h)), vmovn_u32(vcleq_s32(g[3], h)));
  return movemask(vcombine_u8(vmovn_u16(a), vmovn_u16(b)));
}

// kSets: the textons' lane groups of 32 (1: up to 32 textons, 2: up to 64), 8 vectors each.
template <int kBlocks, int kSets>
void label_row(const FastTables& t, const RowInputs& in, const RowScratch& s, std::uint16_t* out) {
  constexpr int kLanes = 32 * kSets;  // t.lanes
  constexpr int kVecs = 8 * kSets;
  using Mask = segment_rows::MaskOf<kSets>;
  const std::int16_t* bw = t.block_weights;  // [block][kLanes lanes]
  int32x4_t tn[kVecs], id[kVecs];
  for (int v = 0; v < kVecs; ++v) {
    tn[v] = vld1q_s32(t.block_norms + 4 * v);
    const std::int32_t ids[4] = {4 * v, 4 * v + 1, 4 * v + 2, 4 * v + 3};
    id[v] = vld1q_s32(ids);
  }
  const int32x4_t low = vdupq_n_s32(~(kLanes - 1));
  const std::int16_t* base[kBlocks];
  for (int b = 0; b < kBlocks; ++b) base[b] = in.block_base[b];
  const int ch = t.channels;
  const int pv = t.padded_values, vectors = pv / 16;
  const std::ptrdiff_t patch_step = static_cast<std::ptrdiff_t>(ch) * t.patch;
  const std::int16_t* ring = in.ring;
  const std::int16_t* textons = in.textons;
  const std::int32_t* tnorm = t.texton_norms;
  std::int32_t* best_e = s.best;
  std::uint32_t* list = s.list;
  int count = 0;

  for (int x = 0; x < in.cols; ++x) {
    int32x4_t g[kVecs];
    for (int v = 0; v < kVecs; ++v) g[v] = tn[v];
    for (int b = 0; b < kBlocks; ++b) {
      const std::int16_t pb = base[b][x * ch];
      const std::int16_t* w = bw + kLanes * b;
      for (int v = 0; v < kVecs; ++v) g[v] = vmlal_n_s16(g[v], vld1_s16(w + 4 * v), pb);
    }
    int32x4_t m = vminq_s32(vorrq_s32(vandq_s32(g[0], low), id[0]), vorrq_s32(vandq_s32(g[1], low), id[1]));
    for (int v = 2; v < kVecs; ++v) m = vminq_s32(m, vorrq_s32(vandq_s32(g[v], low), id[v]));
    int32x2_t m2 = vpmin_s32(vget_low_s32(m), vget_high_s32(m));
    m2 = vpmin_s32(m2, m2);
    const int first = vget_lane_s32(m2, 0) & (kLanes - 1);

    const std::int16_t* patch = ring + x * patch_step;
    const std::int32_t e = dot(patch, textons + static_cast<std::ptrdiff_t>(first) * pv, vectors) + tnorm[first];
    const int32x4_t h = vdupq_n_s32(e + in.c0[x]);
    Mask live = 0;
    for (int q = 0; q < 2 * kSets; ++q) live |= static_cast<Mask>(live16(g + 4 * q, h)) << (16 * q);
    live &= ~(Mask{1} << first);
    best_e[x] = e;
    out[x] = static_cast<std::uint16_t>(first);
    const std::uint32_t tag = static_cast<std::uint32_t>(x) << 8;
    while (live != 0) {
      const int k = kSets == 1 ? __builtin_ctz(static_cast<std::uint32_t>(live))
                               : __builtin_ctzll(static_cast<std::uint64_t>(live));
      list[count++] = tag | static_cast<std::uint32_t>(k);
      live &= live - 1;
    }
  }

  for (int i = 0; i < count; ++i) {
    const int x = static_cast<int>(list[i] >> 8), k = static_cast<int>(list[i] & 255);
    const std::int32_t e = dot(ring + x * patch_step, textons + static_cast<std::ptrdiff_t>(k) * pv, vectors) + tnorm[k];
    const std::int32_t be = best_e[x];
    if (e < be || (e == be && k < out[x])) {
      best_e[x] = e;
      out[x] = static_cast<std::uint16_t>(k);
    }
  }
}

template <int kBlocks>
void label_grid_blocks(const segment_driver::GridJob& job) {
  const FastTables& t = *job.tables;
  segment_rows::run_rows(job, [&](const RowInputs& in, std::uint16_t* out) {
    if (t.lanes > 32) {
      label_row<kBlocks, 2>(t, in, job.scratch, out);
    } else {
      label_row<kBlocks, 1>(t, in, job.scratch, out);
    }
  });
}

void label_grid(const segment_driver::GridJob& job) {
  switch (job.tables->blocks) {
    case 4: label_grid_blocks<4>(job); break;
    case 8: label_grid_blocks<8>(job); break;
    default: label_grid_blocks<12>(job); break;
  }
}

constexpr segment_driver::SegmentKernels kKernels = {"neon", 64, &label_grid};

}  // namespace

const segment_driver::SegmentKernels* segment_kernels() { return &kKernels; }

}  // namespace landsight::neon
