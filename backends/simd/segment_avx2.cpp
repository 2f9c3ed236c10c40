// segment/avx2 — the x86 segment kernel (simd/segment_x86.h) with 256-bit AVX2 registers (four vectors
// of 8 textons). Compiled with -mavx2.
#define LANDSIGHT_X86_TARGET avx2
#include "simd/segment_x86.h"

namespace landsight::avx2 {
namespace {

constexpr segment_driver::SegmentKernels kKernels = {"avx2", 32, &segment_x86::label_grid<Avx2>};

}  // namespace

const segment_driver::SegmentKernels* segment_kernels() { return &kKernels; }

}  // namespace landsight::avx2
