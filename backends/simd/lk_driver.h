// Shared CPU driver of the `lk` stage: every CPU backend (scalar, sse41, avx2, neon) is this one
// driver plus a small set of kernels that do the per-window arithmetic.
//
// Split of work:
//  - The driver (pyramids, the coarse-to-fine loop per point, patch fetching with reflect-101
//    copies at the base level, bilinear weights, eigenvalue, 2x2 solve, update and stopping
//    tests, status) is generic code, compiled once, in backends/scalar/lk_scalar.cpp. Its float
//    arithmetic is OpenCV's, in OpenCV's order, so every backend rounds alike.
//  - The kernels (LkKernels) compute, from a patch and the 14-bit bilinear weights, the integer
//    template (intensities x32, Scharr derivatives) and the float sums of the gradient matrix
//    and of the mismatch vector. Their contract is bit-exact: the sums they return are exactly
//    those of the scalar kernels (OpenCV's summation order, see lk_scalar.cpp), whatever the
//    order they compute in. Each backend keeps its template in its own layout in a workspace
//    the driver allocates at configure() (workspace_bytes).
//  - pyr_down: one cv::pyrDown level (core/pyramid.h), bit-exact.
//
// Why plain function pointers and not a driver template instantiated per backend: the SIMD files
// are compiled with -msse4.1 / -mavx2, and inline functions instantiated there (std::vector,
// std::unique_ptr, ...) could be the copies the linker keeps for generic callers: AVX2
// instructions in code that must run on any x86-64 (see simd/fast_driver.h). So this header has
// only declarations and plain structs, and the SIMD files export one function returning a
// pointer to their constant kernel table; the registry passes it to make_cpu_lk_stage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "landsight/lk.h"

namespace landsight::lk_driver {

// 14-bit bilinear weights of one sub-pixel position (w00 + w01 + w10 + w11 = 2^14): w00 for the
// pixel at (x, y), w01 for (x+1, y), w10 for (x, y+1), w11 for (x+1, y+1).
struct Weights16 {
  std::int16_t w00, w01, w10, w11;
};

// The part of the (win+1)^2 derivative block that lies inside the level: columns [u0, u1) and
// rows [v0, v1); outside it the derivatives are 0 (OpenCV pads its derivative image with zeros).
struct GradientBounds {
  int u0, u1, v0, v1;
};

struct LkKernels {
  const char* name;  // the backend's name: name() of the stage is "lk/<name>"
  // Bytes the kernels may read past the last byte they use of a patch (prepare: column win+2 of
  // row win+2; mismatch: column win of row win). The driver guarantees them: level 0 patches are
  // read in place only when that many bytes follow inside the image, copies and pyramid
  // storage carry that many spare bytes. Those bytes may hold anything.
  int read_slack;
  // Bytes of workspace (aligned to 64) the kernels need for window side `win`.
  std::size_t (*workspace_bytes)(int win);
  // The template of one window. `ip` points at the previous image's (win+3)^2 block whose
  // top-left is one pixel up and left of the window's top-left integer pixel (rows `istride`
  // bytes apart); `w` are the weights of the window's sub-pixel offset. Keeps the template in
  // `ws` for mismatch() and writes the unscaled gradient-matrix sums {G11, G12, G22} to sums.
  void (*prepare)(const std::uint8_t* ip, std::ptrdiff_t istride, int win, GradientBounds valid,
                  Weights16 w, void* ws, float* sums);
  // The mismatch vector of one iteration. `jp` points at the next image's (win+1)^2 block
  // whose top-left is the window's top-left integer pixel. Writes the unscaled sums {b1, b2}.
  void (*mismatch)(const std::uint8_t* jp, std::ptrdiff_t jstride, int win, Weights16 w,
                   void* ws, float* b);
  // One cv::pyrDown (core/pyramid.h: PyrDownFn).
  void (*pyr_down)(const std::uint8_t* src, std::ptrdiff_t src_stride, int width, int height,
                   std::uint8_t* dst, std::ptrdiff_t dst_stride, std::uint16_t* tmp);
};

// The scalar kernels (the reference; also what the SIMD kernels are tested against).
const LkKernels* scalar_kernels();

// The driver with `kernels` (which must outlive the stage: the SIMD tables are static).
std::unique_ptr<LkStage> make_cpu_lk_stage(const LkKernels* kernels);

}  // namespace landsight::lk_driver
