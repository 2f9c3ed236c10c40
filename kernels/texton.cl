// Texton matching on OpenCL: the nearest texton of given patch positions, exactly in integers as
// backends/scalar/texton_kernel.h does, ties to the lowest index. Host side and work-item
// mapping: backends/opencl/texton_opencl.cpp. segment.cl is built behind this file and reuses
// texton_nearest().
//
// Build options (all required):
//   -DTEXTON_COUNT=<K> -DTEXTON_PATCH=<p> -DTEXTON_CHANNELS=<c>
//   -DTEXTON_WIDE=<0|1>          0: int values and int sums, 1: long values and long sums
//   -DTEXTON_FRACTION_BITS=<f>   fixed-point bits of the textons (0 or 16); patch values are
//                                shifted alike
// Why two widths: the host picks int only when it has proven the int sum cannot overflow (the
// scalar kernel's "narrow" condition: integer textons, every |pixel - texton| <= D with
// length * D^2 <= INT_MAX), and long otherwise (fraction_bits 16, or integer textons far outside
// 0..255). long is part of OpenCL C on every device; no floating point is involved, so no device
// needs cl_khr_fp64 and the distances are the same integers as on the CPU.

#if TEXTON_WIDE
typedef long texton_acc;
#define TEXTON_ACC_MAX LONG_MAX
#else
typedef int texton_acc;
#define TEXTON_ACC_MAX INT_MAX
#endif

#define TEXTON_ROW_VALUES (TEXTON_PATCH * TEXTON_CHANNELS)
#define TEXTON_LENGTH (TEXTON_PATCH * TEXTON_ROW_VALUES)

// Index of the nearest texton to the patch whose first value is image[at] (rows `pitch` bytes
// apart); textons are [TEXTON_COUNT][TEXTON_LENGTH] in (row, column, channel) order. Strict <
// in the scan: ties keep the lowest index.
inline int texton_nearest(__global const uchar* image, size_t at, size_t pitch,
                          __global const texton_acc* textons) {
  texton_acc best = TEXTON_ACC_MAX;
  int best_k = 0;
  for (int k = 0; k < TEXTON_COUNT; ++k) {
    __global const texton_acc* t = textons + (size_t)k * TEXTON_LENGTH;
    texton_acc dist = 0;
    for (int r = 0; r < TEXTON_PATCH; ++r) {
      for (int j = 0; j < TEXTON_ROW_VALUES; ++j) {
        const texton_acc d =
            ((texton_acc)image[at + r * pitch + j] << TEXTON_FRACTION_BITS) - t[r * TEXTON_ROW_VALUES + j];
        dist += d * d;
      }
    }
    const int better = dist < best;
    best = better ? dist : best;
    best_k = better ? k : best_k;
  }
  return best_k;
}

// One work-item per patch position (x, y pairs). The position buffer is padded to the global
// size with valid positions (zeros), so surplus work-items label a real patch and their labels
// land in the padding of `labels`: no bounds test.
__kernel void texton_label(__global const uchar* restrict image, int pitch,
                           __global const int* restrict positions,
                           __global const texton_acc* restrict textons,
                           __global ushort* restrict labels) {
  const size_t i = get_global_id(0);
  const size_t at = (size_t)positions[2 * i + 1] * (size_t)pitch +
                    (size_t)positions[2 * i] * TEXTON_CHANNELS;
  labels[i] = (ushort)texton_nearest(image, at, (size_t)pitch, textons);
}
