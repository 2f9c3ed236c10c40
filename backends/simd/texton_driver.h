// Shared CPU driver of the `texton` stage: every CPU backend (scalar, sse41, avx2, neon) is this
// one driver plus one inner kernel that labels a batch of patch positions.
//
// Split of work:
//  - The driver (dictionary validation and fixed-point conversion through the scalar kernel,
//    scalar/texton_kernel.h; input checks; the transposed texton tables; the histogram; no
//    allocation in run()) is generic code, compiled once, in backends/scalar/texton_scalar.cpp.
//  - A backend's kernel labels patches for the "narrow" case of texton_kernel.h (integer
//    dictionary, every |patch - texton| <= 32767 and every distance <= INT32_MAX, proven at
//    configure(): true for any dictionary with values in 0..255, as landsight learns them). It
//    returns the labels the scalar kernel would: the exact integer squared distance, strict <
//    (ties to the lowest index). The other case (16 fraction bits for non-integer dictionaries,
//    or integers far outside 0..255; int64 sums) runs the scalar kernel in every backend: there
//    a lane-parallel int64 square needs 64-bit multiplies x86 lacks before AVX-512, and those
//    dictionaries are imports, not the on-board hot path. The stage's name stays the backend's.
//
// Transposed texton matrix: textons are the lanes. Lanes come in groups of kLaneGroup (32); the
// last group's spare lanes hold copies of texton 0, whose distance they repeat, so with ties to
// the lowest index they can never be chosen. The kernels rank textons by
//     g_k = ||t_k||^2 - 2 p . t_k = ||p - t_k||^2 - ||p||^2,
// exactly the distance less a constant of the patch, so the same texton is nearest, with the
// same ties; per lane that is one multiply-add per value (no difference, no square), starting
// from norms[lane] = ||t_lane||^2. Why int32 cannot overflow (narrow case: patch values p in
// 0..255, texton integers with max(|t|, |255 - t|) <= M, M <= 32767, L * M^2 <= 2^31 - 1 for the
// L values): after any prefix of the values the sum is
//     sum_{i < j} ((p_i - t_i)^2 - p_i^2) + sum_{i >= j} t_i^2,
// each term in [-255^2, M^2] with 255 <= M, so every partial sum lies in [-L M^2, L M^2]; a
// product -2 p t of one value or the sum of two is at most 4 * 255 * 32767 < 2^27 in magnitude.
// Two layouts, built at configure() as the kernel asks:
//  - pairs  (x86, pmaddwd): [group][pair j][lane] one int32 packing texton values 2j (low half)
//           and 2j + 1 (high half) as int16; pmaddwd with a broadcast pair (-2 p_2j, -2 p_2j+1)
//           adds both products into the lane's int32.
//  - values (NEON, vmlal): [group][value i][lane] int16.
// An odd value count is padded with one value 0 in the patch and in every texton (adds 0).
//
// Why plain function pointers and not a driver template instantiated per backend: see
// simd/fast_driver.h (inline functions instantiated in -mavx2 files could be the copies the
// linker keeps for generic callers). This header has only declarations and plain structs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "landsight/config.h"
#include "landsight/texton.h"

namespace landsight::texton_driver {

inline constexpr int kLaneGroup = 32;

enum class Layout { pairs, values };

struct NarrowTables {
  int textons = 0;
  int groups = 0;        // ceil(textons / kLaneGroup)
  int values = 0;        // patch_size^2 * channels
  int pairs = 0;         // ceil(values / 2)
  int patch_size = 0;
  int channels = 0;
  const std::int32_t* pair_table = nullptr;   // Layout::pairs: [groups][pairs][kLaneGroup]
  const std::int16_t* value_table = nullptr;  // Layout::values: [groups][2 * pairs][kLaneGroup]
  const std::int32_t* norms = nullptr;        // [groups][kLaneGroup] ||t_lane||^2
};

// One batch: labels[i] = nearest texton of the patch whose top-left pixel is positions[i]
// (every patch inside the image: the driver has checked).
struct LabelJob {
  const std::uint8_t* image = nullptr;  // pixel (0, 0); rows `stride` bytes apart
  std::ptrdiff_t stride = 0;
  const PatchPosition* positions = nullptr;
  std::size_t count = 0;
  std::uint16_t* labels = nullptr;
  // Scratch for one patch: 2 * pairs int16, (row, column, channel) order; entry `values` (odd
  // value counts) is 0 and the kernel leaves it so.
  std::int16_t* patch = nullptr;
  const NarrowTables* tables = nullptr;
};

using LabelFn = void (*)(const LabelJob& job);

struct TextonKernels {
  const char* name;      // the backend's name: name() of the stage is "texton/<name>"
  Layout layout;         // which table label_narrow reads
  LabelFn label_narrow;  // nullptr: the scalar kernel (the scalar backend)
};

// The scalar backend: the driver with the scalar kernel only.
const TextonKernels* scalar_kernels();

// The driver with `kernels` (static tables: they outlive the stage).
std::unique_ptr<TextonStage> make_cpu_texton_stage(const TextonKernels* kernels);

}  // namespace landsight::texton_driver

namespace landsight {
#if LANDSIGHT_HAVE_SSE41
namespace sse41 {
const texton_driver::TextonKernels* texton_kernels();
}
#endif
#if LANDSIGHT_HAVE_AVX2
namespace avx2 {
const texton_driver::TextonKernels* texton_kernels();
}
#endif
#if LANDSIGHT_HAVE_NEON
namespace neon {
const texton_driver::TextonKernels* texton_kernels();
}
#endif
}  // namespace landsight
