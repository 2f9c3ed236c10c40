// fast/sse41 — the x86 fast kernels (simd/fast_x86.h) with 128-bit SSE4.1 registers: 16 pixels per
// block. Compiled with -msse4.1. This file only instantiates them, in landsight::sse41.
#define LANDSIGHT_X86_TARGET sse41
#include "simd/fast_x86.h"

#include "core/backend_factories.h"

std::unique_ptr<landsight::FastStage> landsight::sse41::make_fast_stage() {
  return fast_driver::make_cpu_fast_stage(fast_x86::kernels<Sse41>("sse41"));
}
