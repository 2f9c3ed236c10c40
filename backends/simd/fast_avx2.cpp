// fast/avx2 — the x86 fast kernels (simd/fast_x86.h) with 256-bit AVX2 registers: 32 pixels per
// block. Compiled with -mavx2. This file only instantiates them, in landsight::avx2.
#define LANDSIGHT_X86_TARGET avx2
#include "simd/fast_x86.h"

#include "core/backend_factories.h"

std::unique_ptr<landsight::FastStage> landsight::avx2::make_fast_stage() {
  return fast_driver::make_cpu_fast_stage(fast_x86::kernels<Avx2>("avx2"));
}
