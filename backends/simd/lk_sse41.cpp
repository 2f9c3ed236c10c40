// lk/sse41 — the x86 lk kernels (simd/lk_x86.h) with 128-bit SSE4.1 registers (one 8-column group
// per register). Compiled with -msse4.1. This file only instantiates them, in landsight::sse41.
#define LANDSIGHT_X86_TARGET sse41
#include "simd/lk_x86.h"

#include "core/backend_factories.h"

const landsight::lk_driver::LkKernels* landsight::sse41::lk_kernels() {
  static constexpr lk_driver::LkKernels kKernels = lk_x86::kernels<Sse41>("sse41");
  return &kKernels;
}
