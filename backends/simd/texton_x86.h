// The x86 texton kernel (simd/texton_driver.h, Layout::pairs), written once over the vector
// traits of simd/x86_vec.h and instantiated by texton_sse41.cpp and texton_avx2.cpp.
//
// Lanes: the textons of one 32-lane group are the int32 lanes of 32 / kLanes32 accumulators
// (8 for SSE4.1, 4 for AVX2), started at ||t||^2. The patch is gathered as -2 p (int16). Per
// value pair j: broadcast the pair (two int16 in one int32), pmaddwd it with the group's row j of
// packed texton pairs (-2 p0 t0 - 2 p1 t1 per lane) and add. After the last pair every lane holds
// g = ||t||^2 - 2 p . t = ||p - t||^2 - ||p||^2 exactly (texton_driver.h, which also shows that
// no partial sum leaves int32 in the narrow case, the only one the driver gives this kernel); the
// group's smallest g is found by a min tree, and its lowest lane by compare + movemask. Groups
// are scanned in order with strict <, so ties go to the lowest index, as in the scalar kernel.
// Tails: none (pairs are padded with a 0 value, lanes to whole groups, see texton_driver.h).
// Cost: values x lanes / 8 pmaddwd per patch (128-bit), as many as the scalar texton-major
// kernel's pmaddwd of differences; the gain is in what is left out (the differences, the
// per-texton horizontal sums). Measured here (AMD EPYC, 25 patches 6x6x3, 30 textons, CPU time
// medians): scalar 9.8 us, sse41 6.5 us, avx2 6.1 us; AVX2 gains little over SSE4.1 on this
// CPU, which the multiplies bound.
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
      for (int j = 0; j < row_values; ++j) dst[j] = static_cast<std::int16_t>(-2 * src[j]);
    }

    std::int32_t best = INT32_MAX;  // g >= -||p||^2 > INT32_MIN; strict < as in scalar
    int best_k = 0;
    for (int g = 0; g < t.groups; ++g) {
      const std::int32_t* table = t.pair_table + g * group_stride;
      I acc[kVectors];
      for (int v = 0; v < kVectors; ++v) acc[v] = V::load(t.norms + g * kLaneGroup + v * kLanes);
      for (int j = 0; j < t.pairs; ++j, table += kLaneGroup) {
        std::int32_t pair;
        std::memcpy(&pair, patch + 2 * j, sizeof pair);
        const I b = V::set1_32(pair);
        for (int v = 0; v < kVectors; ++v) acc[v] = V::add32(acc[v], V::madd16(b, V::load(table + v * kLanes)));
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
