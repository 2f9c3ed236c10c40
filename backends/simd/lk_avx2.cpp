// lk/avx2 — the x86 lk kernels (simd/lk_x86.h) with 256-bit AVX2 registers (two 8-column groups per
// register). Compiled with -mavx2.
#define LANDSIGHT_X86_TARGET avx2
#include "simd/lk_x86.h"

namespace landsight::avx2 {
namespace {

constexpr lk_driver::LkKernels kKernels = lk_x86::kernels<Avx2>("avx2");

}  // namespace

const lk_driver::LkKernels* lk_kernels() { return &kKernels; }

}  // namespace landsight::avx2
