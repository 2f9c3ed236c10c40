// The x86 texton kernel (simd/texton_driver.h, Layout::pairs), written once over the vector
// traits of simd/x86_vec.h and instantiated by texton_sse41.cpp and texton_avx2.cpp.
//
// Lanes: the textons of one 32-lane group are the int32 lanes of 32 / kLanes32 accumulators
// (8 for SSE4.1, 4 for AVX2). Per value pair j of the patch: broadcast the pair (two int16 in
// one int32), subtract the group's row j of packed texton pairs (psubw: two differences per
// lane), pmaddwd the difference with itself (d0^2 + d1^2 per lane) and add. After the last pair
// every lane holds the exact squared distance of its texton; the group's smallest is found by a
// min tree, and its lowest lane by compare + movemask. Groups are scanned in order with strict <,
// so ties go to the lowest index, as in the scalar kernel. Tails: none (pairs are padded with a
// 0 value, lanes to whole groups, see texton_driver.h).
//
// Why int32 lanes cannot overflow here (the driver only calls this kernel for the narrow case,
// scalar/texton_kernel.h): with patch values p in 0..255 and every texton value t an integer
// with max(|t|, |255 - t|) <= M, configure() has proven M <= 32767 and L * M^2 <= 2^31 - 1 for
// the L values of a patch. Then each difference p - t lies in [-M, M], so psubw is exact in
// int16; one pmaddwd gives d0^2 + d1^2 <= 2 * 32767^2 = 2147352578 < 2^31; and a lane's running
// sum is a sum of non-negative terms bounded by its final value, the full distance,
// <= L * M^2 <= 2^31 - 1. Spare lanes repeat texton 0, so the same bound holds for them.
//
// Linkage: everything here is in an unnamed namespace, so each per-target file compiles and
// keeps its own copy with its own flags, and nothing from the standard library is instantiated
// (see simd/x86_vec.h).
#pragma once

#include <cstdint>
#include <cstring>

#include "simd/texton_driver.h"
#include "simd/x86_vec.h"

namespace landsight::texton_x86 {
namespace {

using texton_driver::kLaneGroup;
using texton_driver::LabelJob;
using texton_driver::NarrowTables;

template <class V>
void label_narrow(const LabelJob& job) {
  using I = typename V::I;
  constexpr int kLanes = V::kLanes32;
  constexpr int kVectors = kLaneGroup / kLanes;
  const NarrowTables& t = *job.tables;
  const int row_values = t.patch_size * t.channels;
  const std::ptrdiff_t group_stride = static_cast<std::ptrdiff_t>(t.pairs) * kLaneGroup;
  std::int16_t* patch = job.patch;

  for (std::size_t n = 0; n < job.count; ++n) {
    const PatchPosition q = job.positions[n];
    std::int16_t* dst = patch;
    for (int r = 0; r < t.patch_size; ++r, dst += row_values) {
      const std::uint8_t* src = job.image + static_cast<std::ptrdiff_t>(q.y + r) * job.stride +
                                static_cast<std::ptrdiff_t>(q.x) * t.channels;
      for (int j = 0; j < row_values; ++j) dst[j] = src[j];
    }

    std::int32_t best = INT32_MAX;
    int best_k = 0;
    for (int g = 0; g < t.groups; ++g) {
      const std::int32_t* table = t.pair_table + g * group_stride;
      I acc[kVectors];
      for (int v = 0; v < kVectors; ++v) acc[v] = V::zero();
      for (int j = 0; j < t.pairs; ++j, table += kLaneGroup) {
        std::int32_t pair;
        std::memcpy(&pair, patch + 2 * j, sizeof pair);
        const I b = V::set1_32(pair);
        for (int v = 0; v < kVectors; ++v) {
          const I d = V::sub16(b, V::load(table + v * kLanes));
          acc[v] = V::add32(acc[v], V::madd16(d, d));
        }
      }
      I m = acc[0];
      for (int v = 1; v < kVectors; ++v) m = V::min32(m, acc[v]);
      const std::int32_t group_best = V::hmin32(m);
      if (group_best < best) {
        const I target = V::set1_32(group_best);
        for (int v = 0; v < kVectors; ++v) {
          const int mask = V::movemask32(V::cmpeq32(acc[v], target));
          if (mask != 0) {
            best_k = g * kLaneGroup + v * kLanes + __builtin_ctz(static_cast<unsigned>(mask));
            break;
          }
        }
        best = group_best;
      }
    }
    job.labels[n] = static_cast<std::uint16_t>(best_k);
  }
}

}  // namespace
}  // namespace landsight::texton_x86
