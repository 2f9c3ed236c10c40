// The sliding-window roughness map on OpenCL (exact mode: label grid, integral image, box sums).
// Built behind texton.cl (texton_nearest(), TEXTON_* options); host side and work-item mapping:
// backends/opencl/segment_opencl.cpp. The label grid is exact (the nearest texton by integer
// distances, ties to the lowest index), so it equals every CPU backend's bit for bit; the box
// sums are long integers, identical to scalar's.
//
// Extra build options for the fast path: -DSEG_BLOCK=<a> (patch / 2, >= 1), -DSEG_LANES=<the
// texton count rounded up to a multiple of 8> and -DSEG_CHUNK=<positions per seg_labels
// work-item>.
//
// The fast path is the block-sum pruning of backends/simd/segment_driver.h: every texton's lower
// bound g_k = ||T_k||^2 - 2 P.T_k from the patch's block sums P_b, the exact distance
// n e = n ||t||^2 - 2 n p.t of the texton with the smallest bound, and exact distances for the
// textons whose bound does not exceed that (g_k <= h, h = n e + n ||p||^2 - ||P||^2); a texton
// that is skipped has d_k >= bound_k > d_best and can neither win nor tie.
// Every intermediate fits int: the host checks the scalar driver's bounds before choosing it.
// The bounds alone are computed in float (products and sums of integers: 4x cheaper than int32
// multiplies on a CPU) and rounded to int; they are only used to skip textons, so rounding is
// allowed as long as no texton that could win or tie is skipped: the threshold is raised by
// SEG_MARGIN (-DSEG_MARGIN=<m>), the host's bound on the rounding error of the 4 * channels + 1
// float operations per bound (2 n u sum |terms|, u = 2^-24, plus 1 for the conversion). The
// labels stay exact: every texton that is not skipped gets its exact integer distance, and the
// texton taken as "first" may be any one (the smallest rounded bound).

#ifndef SEG_BLOCK
#define SEG_BLOCK 1
#endif
#ifndef SEG_CHUNK
#define SEG_CHUNK 32
#endif
#ifndef SEG_LANES
#define SEG_LANES 8
#endif
// Patch values per texton in the short tables, TEXTON_LENGTH rounded up to a multiple of 16.
#define SEG_VALUES ((TEXTON_LENGTH + 15) / 16 * 16)
#define SEG_RING_COLS (SEG_CHUNK + TEXTON_PATCH)
#define SEG_RING_VALUES (SEG_RING_COLS * TEXTON_CHANNELS)
#ifndef SEG_MARGIN
#define SEG_MARGIN 0
#endif
#define SEG_AREA (SEG_BLOCK * SEG_BLOCK)
#define SEG_BLOCKS (4 * TEXTON_CHANNELS)

// Block sums in two separable passes over image values (v = x * channels + c), one work-item
// per value, so neighbouring work-items touch neighbouring values in both:
//   seg_vsums:  vsum[y][v] = sum over r < a of image[y + r][v]
//   seg_hsums:  bsum[y][v] = sum over i < a of vsum[y][v + i * channels]
// bsum[y][x * channels + c] is then the sum of channel c over the a x a square at (x, y).
// Values past the image's width read its zero padding; their sums are never used.
__kernel void seg_vsums(__global const uchar* restrict image, int pitch, __global int* restrict vsum) {
  const size_t v = get_global_id(0);
  const size_t y = get_global_id(1);
  int s = 0;
  for (int r = 0; r < SEG_BLOCK; ++r) s += image[(y + r) * (size_t)pitch + v];
  vsum[y * (size_t)pitch + v] = s;
}

__kernel void seg_hsums(__global const int* restrict vsum, int pitch, __global int* restrict bsum) {
  const size_t v = get_global_id(0);
  const size_t y = get_global_id(1);
  int s = 0;
  for (int i = 0; i < SEG_BLOCK; ++i) s += vsum[y * (size_t)pitch + v + i * TEXTON_CHANNELS];
  bsum[y * (size_t)pitch + v] = s;
}

// One work-item per SEG_CHUNK consecutive label positions of a row (work-groups of one: the
// per-position search has data-dependent branches, so PoCL cannot vectorise across work-items;
// instead each work-item's inner loops run over textons or patch values, which the compiler
// vectorises, as the scalar driver does). Per position:
//  1. g_k for every lane k (textons padded to SEG_LANES; padding lanes have g = 0x3fffffff, so
//     they are never the smallest and never survive), from the 4 * channels block sums;
//  2. first = the lowest index of the smallest g; its exact n e from the patch values;
//  3. h = n e + n ||p||^2 - ||P||^2; every other texton with g_k <= h gets its exact n e too
//     (rare: most positions have none), ties to the lowest index.
// Columns past the last real one (padding of the gpitch grid) are labelled too, on the zero
// padding of the image: their labels are valid indices for seg_columns and never read back.
__kernel void seg_labels(__global const uchar* restrict image, int pitch,
                         __global const int* restrict bsum,
                         __global const float* restrict tb, __global const float* restrict bnorm,
                         __global const short* restrict tv, __global const int* restrict tnorm,
                         int gpitch, __global ushort* restrict labels) {
  const size_t y = get_global_id(1);
  const size_t x0 = get_global_id(0) * SEG_CHUNK;
  int g[SEG_LANES];
  // The patch rows y .. y + p - 1 over this work-item's columns, interleaved per value:
  // value v (counted from column x0) of patch row r at ring[v * p + r]. The patch of position
  // x is then the TEXTON_LENGTH consecutive values from ring + (x - x0) * channels * p, in the
  // (value, row) order the host gives the texton table; the zeros past the end let the last
  // position read SEG_VALUES values (the texton table is zero there).
  short ring[SEG_RING_VALUES * TEXTON_PATCH + 16];
  int colsq[SEG_RING_COLS];  // per column: sum of its squared values over the patch rows
  for (int r = 0; r < TEXTON_PATCH; ++r) {
    const size_t row = (y + r) * (size_t)pitch + x0 * TEXTON_CHANNELS;
    for (int v = 0; v < SEG_RING_VALUES; ++v) ring[v * TEXTON_PATCH + r] = image[row + v];
  }
  for (int i = SEG_RING_VALUES * TEXTON_PATCH; i < SEG_RING_VALUES * TEXTON_PATCH + 16; ++i) ring[i] = 0;
  for (int col = 0; col < SEG_RING_COLS; ++col) {
    int sq = 0;
    for (int i = 0; i < TEXTON_ROW_VALUES; ++i) {
      const int v = ring[col * TEXTON_ROW_VALUES + i];
      sq += v * v;
    }
    colsq[col] = sq;
  }
  // ||p||^2 of the current position, slid along the row one column at a time.
  int pn = 0;
  for (int col = 0; col < TEXTON_PATCH; ++col) pn += colsq[col];
  for (size_t x = x0; x < x0 + SEG_CHUNK; ++x) {
    const int xr = (int)(x - x0);
    const short* pv = ring + xr * TEXTON_ROW_VALUES;
    // Unrolled with constant offsets, so P lives in registers and the texton loops below are
    // the innermost ones (vectorised over textons, no stores of partial sums).
    int P[SEG_BLOCKS];
    int pp = 0;
#pragma unroll
    for (int q = 0; q < 4; ++q) {
#pragma unroll
      for (int c = 0; c < TEXTON_CHANNELS; ++c) {
        const int v = bsum[(y + (q / 2) * SEG_BLOCK) * (size_t)pitch +
                           (x + (q % 2) * SEG_BLOCK) * TEXTON_CHANNELS + c];
        P[q * TEXTON_CHANNELS + c] = v;
        pp += v * v;
      }
    }
    float Pf[SEG_BLOCKS];
#pragma unroll
    for (int b = 0; b < SEG_BLOCKS; ++b) Pf[b] = (float)P[b];
    int gmin = INT_MAX;
    for (int k = 0; k < SEG_LANES; ++k) {
      // Four partial sums: short dependency chains (the sum of 13 terms would otherwise be one
      // chain of multiply-adds, latency-bound).
      float s[4] = {bnorm[k], 0.0f, 0.0f, 0.0f};
#pragma unroll
      for (int b = 0; b < SEG_BLOCKS; ++b) s[b % 4] += Pf[b] * tb[b * SEG_LANES + k];
      const int gi = (int)((s[0] + s[1]) + (s[2] + s[3]));
      g[k] = gi;
      gmin = LS_MIN(gmin, gi);
    }
    int first = SEG_LANES;
    for (int k = 0; k < SEG_LANES; ++k) first = LS_MIN(first, g[k] == gmin ? k : SEG_LANES);

    // int16 x int16 products summed in int over a multiple of 16 values (the textons are
    // zero-padded past TEXTON_LENGTH): the compiler's multiply-add of 16-bit pairs, no
    // remainder loop.
    int pt = 0;
    __global const short* t = tv + (size_t)first * SEG_VALUES;
#pragma clang loop vectorize_width(16)
    for (int i = 0; i < SEG_VALUES; ++i) pt += (int)pv[i] * (int)t[i];
    int best = first;
    int best_ne = tnorm[first] - 2 * SEG_AREA * pt;
    const int c0 = SEG_AREA * pn - pp;
    // The threshold with the bounds' rounding margin: a texton whose exact g_k <= h has a
    // float-computed g within SEG_MARGIN of it, so it still passes (never skipped wrongly).
    int h = best_ne + c0 + SEG_MARGIN;
    // The survivors as bit masks of 64 lanes, visited in index order (lowest set bit first):
    // no branch per texton, only per survivor (most positions have none but `first`).
    for (int base = 0; base < SEG_LANES; base += 64) {
      ulong m = 0;
      for (int k = 0; k < 64; ++k)
        m |= (ulong)(base + k < SEG_LANES && g[LS_MIN(base + k, SEG_LANES - 1)] <= h) << k;
      if (first >= base && first < base + 64) m &= ~((ulong)1 << (first - base));
      while (m != 0) {
        const int k = base + 63 - (int)clz(m & (~m + 1));
        m &= m - 1;
        if (g[k] > h) continue;  // h has tightened since the mask was made
        __global const short* tk = tv + (size_t)k * SEG_VALUES;
        int dot = 0;
#pragma clang loop vectorize_width(16)
        for (int i = 0; i < SEG_VALUES; ++i) dot += (int)pv[i] * (int)tk[i];
        const int ne = tnorm[k] - 2 * SEG_AREA * dot;
        if (ne < best_ne || (ne == best_ne && k < best)) {
          best = k;
          best_ne = ne;
          h = best_ne + c0 + SEG_MARGIN;
        }
      }
    }
    labels[y * (size_t)gpitch + x] = (ushort)best;
    pn += colsq[xr + TEXTON_PATCH] - colsq[xr];
  }
}

// The wide path (any dictionary texton.cl accepts, long sums): every texton at every position.
__kernel void seg_wide(__global const uchar* restrict image, int pitch,
                       __global const texton_acc* restrict textons, int gpitch,
                       __global ushort* restrict labels) {
  const size_t x = get_global_id(0);
  const size_t y = get_global_id(1);
  labels[y * (size_t)gpitch + x] =
      (ushort)texton_nearest(image, y * (size_t)pitch + x * TEXTON_CHANNELS, (size_t)pitch, textons);
}

// Column prefix sums of the per-position fixed-point weights: colsum[y][x] = sum over y' <= y
// of weights[label(x, y')]. One work-item per column (neighbouring work-items read neighbouring
// labels); padding columns hold valid labels, so they need no test.
__kernel void seg_columns(__global const ushort* restrict labels, __global const long* restrict weights,
                          int gpitch, int rows, __global long* restrict colsum) {
  const size_t x = get_global_id(0);
  long s = 0;
  for (int y = 0; y < rows; ++y) {
    const size_t at = (size_t)y * (size_t)gpitch + x;
    s += weights[labels[at]];
    colsum[at] = s;
  }
}

// Row prefix sums of the column sums: the integral image, integral[(y + 1) * ipitch + x + 1] =
// sum over positions (<= x, <= y); row 0 and column 0 are zero (filled at configure). One
// work-item per row; integers, so the order of the sums cannot change the result.
__kernel void seg_rows(__global const long* restrict colsum, int gpitch, int cols, int ipitch,
                       __global long* restrict integral) {
  const size_t y = get_global_id(0);
  long s = 0;
  for (int x = 0; x < cols; ++x) {
    s += colsum[y * (size_t)gpitch + x];
    integral[(y + 1) * (size_t)ipitch + x + 1] = s;
  }
}

// One work-item per row i of windows: the 4-corner box sum of each window's m x m label
// positions, boxes[i * cols + j].
__kernel void seg_boxes(__global const long* restrict integral, int ipitch, int stride, int m,
                        int cols, __global long* restrict boxes) {
  const size_t i = get_global_id(0);
  const size_t top_row = i * (size_t)stride * (size_t)ipitch;
  for (int j = 0; j < cols; ++j) {
    const size_t top = top_row + (size_t)j * (size_t)stride;
    const size_t bottom = top + (size_t)m * (size_t)ipitch;
    boxes[i * (size_t)cols + j] =
        (integral[bottom + m] - integral[bottom]) - (integral[top + m] - integral[top]);
  }
}
