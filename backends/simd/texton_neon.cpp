// texton/neon — the transposed-texton kernel (simd/texton_driver.h, Layout::values) with NEON
// (ARMv7 with NEON and AArch64; only intrinsics both have); the shared driver does the rest.
//
// Lanes: the textons of one 32-lane group are the int32 lanes of eight 4-lane accumulators,
// started at ||t||^2. The patch is gathered as -2 p (int16). Per patch value i: vmlal_n_s16 of
// the group's row i of int16 texton values by that scalar (int16 x int16 -> int32), so each lane
// ends at g = ||t||^2 - 2 p . t = ||p - t||^2 - ||p||^2 exactly, and no partial sum leaves int32
// in the narrow case (texton_driver.h). The 32 values are stored and scanned in lane order with
// strict < (ties to the lowest index), groups in order; only real textons are scanned. No tails:
// the value rows cover the patch exactly.
#include <arm_neon.h>

#include <cstdint>

#include "simd/texton_driver.h"

namespace landsight::neon {
namespace {

using texton_driver::kLaneGroup;
using texton_driver::LabelJob;
using texton_driver::NarrowTables;

void label_narrow(const LabelJob& job) {
  const NarrowTables& t = *job.tables;
  const int row_values = t.patch_size * t.channels;
  const std::ptrdiff_t group_stride = static_cast<std::ptrdiff_t>(2 * t.pairs) * kLaneGroup;
  std::int16_t* patch = job.patch;
  std::int32_t dist[kLaneGroup];

  for (std::size_t n = 0; n < job.count; ++n) {
    const PatchPosition q = job.positions[n];
    std::int16_t* dst = patch;
    for (int r = 0; r < t.patch_size; ++r, dst += row_values) {
      const std::uint8_t* src = job.image + static_cast<std::ptrdiff_t>(q.y + r) * job.stride +
                                static_cast<std::ptrdiff_t>(q.x) * t.channels;
      for (int j = 0; j < row_values; ++j) dst[j] = static_cast<std::int16_t>(-2 * src[j]);
    }

    std::int32_t best = INT32_MAX;
    int best_k = 0;
    for (int g = 0; g < t.groups; ++g) {
      const std::int16_t* table = t.value_table + g * group_stride;
      int32x4_t acc[8];
      for (int v = 0; v < 8; ++v) acc[v] = vld1q_s32(t.norms + g * kLaneGroup + 4 * v);
      for (int i = 0; i < t.values; ++i, table += kLaneGroup) {
        const std::int16_t b = patch[i];
        for (int v = 0; v < 4; ++v) {
          const int16x8_t row = vld1q_s16(table + 8 * v);
          acc[2 * v] = vmlal_n_s16(acc[2 * v], vget_low_s16(row), b);
          acc[2 * v + 1] = vmlal_n_s16(acc[2 * v + 1], vget_high_s16(row), b);
        }
      }
      for (int v = 0; v < 8; ++v) vst1q_s32(dist + 4 * v, acc[v]);
      const int lanes = t.textons - g * kLaneGroup < kLaneGroup ? t.textons - g * kLaneGroup : kLaneGroup;
      for (int l = 0; l < lanes; ++l) {
        if (dist[l] < best) {
          best = dist[l];
          best_k = g * kLaneGroup + l;
        }
      }
    }
    job.labels[n] = static_cast<std::uint16_t>(best_k);
  }
}

constexpr texton_driver::TextonKernels kKernels = {"neon", texton_driver::Layout::values,
                                                   &label_narrow};

}  // namespace

const texton_driver::TextonKernels* texton_kernels() { return &kKernels; }

}  // namespace landsight::neon
