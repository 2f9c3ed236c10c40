// lk/sse41 — the x86 lk kernels (simd/lk_x86.h) with 128-bit SSE4.1 registers (one 8-column group
// per register). Compiled with -msse4.1.
#define LANDSIGHT_X86_TARGET sse41
#include "simd/lk_x86.h"

namespace landsight::sse41 {
namespace {

constexpr lk_driver::LkKernels kKernels = lk_x86::kernels<Sse41>("sse41");

}  // namespace

const lk_driver::LkKernels* lk_kernels() { return &kKernels; }

}  // namespace landsight::sse41
