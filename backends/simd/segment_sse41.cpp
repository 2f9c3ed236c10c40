// segment/sse41 — the x86 segment kernel (simd/segment_x86.h) with 128-bit SSE4.1 registers (eight
// vectors of 4 textons). Compiled with -msse4.1. This file only instantiates it, in
// landsight::sse41.
#define LANDSIGHT_X86_TARGET sse41
#include "simd/segment_x86.h"

const landsight::segment_driver::SegmentKernels* landsight::sse41::segment_kernels() {
  static constexpr segment_driver::SegmentKernels kKernels = {"sse41", 64,
                                                              &segment_x86::label_grid<Sse41>};
  return &kKernels;
}
