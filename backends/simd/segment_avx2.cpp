// segment/avx2 — the x86 segment kernel (simd/segment_x86.h) with 256-bit AVX2 registers (four
// vectors of 8 textons). Compiled with -mavx2. This file only instantiates it, in landsight::avx2.
#define LANDSIGHT_X86_TARGET avx2
#include "simd/segment_x86.h"

const landsight::segment_driver::SegmentKernels* landsight::avx2::segment_kernels() {
  static constexpr segment_driver::SegmentKernels kKernels = {"avx2", 64,
                                                              &segment_x86::label_grid<Avx2>};
  return &kKernels;
}
