// FAST-9 (16-pixel circle of radius 3) on OpenCL, bit-exact with cv::FAST(TYPE_9_16).
// Host side and work-item mapping: backends/opencl/fast_opencl.cpp.
//
// Build options: -DFAST_CHUNK=<n> pixels per work-item in the chunk kernels (a divisor of the
// padded interior width).

#ifndef FAST_CHUNK
#define FAST_CHUNK 32
#endif

// Kernel 1: one work-item per pixel, rows of work-items. Pixel (x, y) = (gx + 3, gy + 3), so the
// circle's reads (x-3..x+3, y-3..y+3) stay inside the image rows and inside the padded pitch
// even for surplus work-items (gx >= x_count). Writes the FAST score, or 0 when the pixel is not
// a corner or lies beyond the last tested column.
//
// Score and test in one pass, the way OpenCV's cornerScore<16> computes them: with
// d[i] = centre - circle[i], a0 = max(threshold, max over the 16 arcs of 9 contiguous circle
// pixels of min(d)) (darker arcs), then b0 = min(-a0, min over arcs of max(d)) (brighter arcs).
// m = -b0 = max(threshold, best arc) is > threshold exactly when the pixel is a corner, and the
// score is m - 1. The `if`s are OpenCV's shortcuts (an arc whose first three pixels cannot beat
// a0 cannot raise it); they do not change the result. They matter here for another reason: a
// branch-free 16-way min/max reduction gets SLP-vectorized inside one work-item when PoCL builds
// the program, and a work-item body that already holds vector instructions is no longer
// vectorized across work-items (measured 3-4x slower). PoCL if-converts these branches when it
// vectorizes the work-item loop.
#define FAST_D(i) d[(i) & 15]
#define FAST_DARK_ARCS(k)                                                          \
  {                                                                                \
    int a = LS_MIN(LS_MIN(FAST_D(k + 1), FAST_D(k + 2)), FAST_D(k + 3));           \
    if (a > a0) {                                                                  \
      a = LS_MIN(LS_MIN(LS_MIN(a, FAST_D(k + 4)), LS_MIN(FAST_D(k + 5), FAST_D(k + 6))), \
                 LS_MIN(FAST_D(k + 7), FAST_D(k + 8)));                            \
      a0 = LS_MAX(a0, LS_MIN(a, FAST_D(k)));                                       \
      a0 = LS_MAX(a0, LS_MIN(a, FAST_D(k + 9)));                                   \
    }                                                                              \
  }
#define FAST_BRIGHT_ARCS(k)                                                        \
  {                                                                                \
    int b = LS_MAX(LS_MAX(FAST_D(k + 1), FAST_D(k + 2)), FAST_D(k + 3));           \
    if (b < b0) {                                                                  \
      b = LS_MAX(LS_MAX(LS_MAX(b, FAST_D(k + 4)), LS_MAX(FAST_D(k + 5), FAST_D(k + 6))), \
                 LS_MAX(FAST_D(k + 7), FAST_D(k + 8)));                            \
      b0 = LS_MIN(b0, LS_MAX(b, FAST_D(k)));                                       \
      b0 = LS_MIN(b0, LS_MAX(b, FAST_D(k + 9)));                                   \
    }                                                                              \
  }

__kernel void fast_score(__global const uchar* restrict image, __global uchar* restrict score,
                         int pitch, int x_count, int threshold) {
  const size_t gx = get_global_id(0);
  const size_t gy = get_global_id(1);
  // size_t arithmetic: with int indices LLVM cannot prove that neighbouring work-items read
  // neighbouring bytes (the sign extension hides it).
  const size_t at = (gy + 3) * (size_t)pitch + gx + 3;
  const size_t p = (size_t)pitch;
  const int c = image[at];

  // The circle in order around the centre (any circular order gives the same arc extremes).
  int d[16];
  d[0] = c - image[at - 3 * p];
  d[1] = c - image[at - 3 * p + 1];
  d[2] = c - image[at - 2 * p + 2];
  d[3] = c - image[at - p + 3];
  d[4] = c - image[at + 3];
  d[5] = c - image[at + p + 3];
  d[6] = c - image[at + 2 * p + 2];
  d[7] = c - image[at + 3 * p + 1];
  d[8] = c - image[at + 3 * p];
  d[9] = c - image[at + 3 * p - 1];
  d[10] = c - image[at + 2 * p - 2];
  d[11] = c - image[at + p - 3];
  d[12] = c - image[at - 3];
  d[13] = c - image[at - p - 3];
  d[14] = c - image[at - 2 * p - 2];
  d[15] = c - image[at - 3 * p - 1];

  int a0 = threshold;
  FAST_DARK_ARCS(0)
  FAST_DARK_ARCS(2)
  FAST_DARK_ARCS(4)
  FAST_DARK_ARCS(6)
  FAST_DARK_ARCS(8)
  FAST_DARK_ARCS(10)
  FAST_DARK_ARCS(12)
  FAST_DARK_ARCS(14)
  int b0 = -a0;
  FAST_BRIGHT_ARCS(0)
  FAST_BRIGHT_ARCS(2)
  FAST_BRIGHT_ARCS(4)
  FAST_BRIGHT_ARCS(6)
  FAST_BRIGHT_ARCS(8)
  FAST_BRIGHT_ARCS(10)
  FAST_BRIGHT_ARCS(12)
  FAST_BRIGHT_ARCS(14)
  const int m = -b0;
  const int is_corner = (m > threshold) & (gx < (size_t)x_count);
  score[at] = (uchar)(is_corner ? m - 1 : 0);
}

// Kernel 2: one work-item per FAST_CHUNK pixels of one row (x0 = 3 + chunk * FAST_CHUNK).
// Keeps a corner whose score is strictly greater than its 8 neighbours' (0 = not a corner; the
// score buffer is zero outside the tested pixels, so borders need no test), writes the kept
// score, and counts the kept corners of the chunk.
__kernel void fast_nms_count(__global const uchar* score, __global uchar* kept,
                             __global int* counts, int pitch, int nonmax) {
  const int chunk = get_global_id(0);
  const int gy = get_global_id(1);
  const int base = LS_AT(3 + chunk * FAST_CHUNK, gy + 3, pitch);
  int n = 0;
  for (int i = 0; i < FAST_CHUNK; ++i) {
    const int at = base + i;
    const int s = score[at];
    const int up = LS_MAX(LS_MAX(score[at - pitch - 1], score[at - pitch]), score[at - pitch + 1]);
    const int down = LS_MAX(LS_MAX(score[at + pitch - 1], score[at + pitch]), score[at + pitch + 1]);
    const int side = LS_MAX(score[at - 1], score[at + 1]);
    const int keep = (nonmax == 0) | (s > LS_MAX(LS_MAX(up, down), side));
    const int k = keep ? s : 0;
    kept[at] = (uchar)k;
    n += k != 0;
  }
  counts[LS_AT(chunk, gy, (int)get_global_size(0))] = n;
}

// Kernel 3: one work-item. Exclusive prefix sum of the chunk counts in raster order (rows, then
// chunks within a row), so corners land sorted by (y, x) without atomics; the total goes into
// the 3-int header of the output.
__kernel void fast_scan(__global const int* counts, __global int* offsets, __global int* out,
                        int n) {
  int total = 0;
  for (int i = 0; i < n; ++i) {
    offsets[i] = total;
    total += counts[i];
  }
  out[0] = total;
  out[1] = 0;
  out[2] = 0;
}

// Kernel 4: same mapping as kernel 2. A chunk with corners writes them, in x order, as
// (x, y, score) int triples after the header, starting at its prefix-sum offset.
__kernel void fast_compact(__global const uchar* kept, __global const int* counts,
                           __global const int* offsets, __global int* out, int pitch) {
  const int chunk = get_global_id(0);
  const int gy = get_global_id(1);
  const int slot = LS_AT(chunk, gy, (int)get_global_size(0));
  if (counts[slot] != 0) {
    const int x0 = 3 + chunk * FAST_CHUNK;
    const int base = LS_AT(x0, gy + 3, pitch);
    int o = 3 + 3 * offsets[slot];
    for (int i = 0; i < FAST_CHUNK; ++i) {
      const int k = kept[base + i];
      if (k != 0) {
        out[o] = x0 + i;
        out[o + 1] = gy + 3;
        out[o + 2] = k;
        o += 3;
      }
    }
  }
}
