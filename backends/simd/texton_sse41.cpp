// texton/sse41 — the transposed-texton kernel of simd/texton_x86.h on 128-bit vectors (8 int32
// accumulators per 32-texton group); the shared driver (simd/texton_driver.h) does the rest.
#include "simd/texton_driver.h"
#include "simd/texton_x86.h"
#include "simd/x86_vec.h"

namespace landsight::sse41 {
namespace {

void label_narrow(const texton_driver::LabelJob& job) {
  texton_x86::label_narrow<simd_x86::Sse41>(job);
}

constexpr texton_driver::TextonKernels kKernels = {"sse41", texton_driver::Layout::pairs,
                                                   &label_narrow};

}  // namespace

const texton_driver::TextonKernels* texton_kernels() { return &kKernels; }

}  // namespace landsight::sse41
