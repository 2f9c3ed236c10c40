// lk/avx2 — the x86 lk kernels (simd/lk_x86.h) with 256-bit AVX2 registers (two 8-column groups per
// register). Compiled with -mavx2. This file only instantiates them, in landsight::avx2.
#define LANDSIGHT_X86_TARGET avx2
#include "simd/lk_x86.h"

#include "core/backend_factories.h"

const landsight::lk_driver::LkKernels* landsight::avx2::lk_kernels() {
  static constexpr lk_driver::LkKernels kKernels = lk_x86::kernels<Avx2>("avx2");
  return &kKernels;
}
