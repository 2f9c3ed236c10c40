// The sliding-window roughness map on OpenCL (exact mode: label grid, integral image, box sums).
// Built behind texton.cl (texton_nearest(), TEXTON_* options); host side and work-item mapping:
// backends/opencl/segment_opencl.cpp. The label grid is exact (the nearest texton by integer
// distances, ties to the lowest index), so it equals every CPU backend's bit for bit; the box
// sums are long integers, identical to scalar's.
//
// Extra build options for the fast path: -DSEG_BLOCK=<a> (patch / 2, >= 1) and
// -DSEG_CHUNK=<positions per work-item in seg_refine>.
//
// The fast path is the block-sum pruning of backends/simd/segment_driver.h, split so that the
// common case vectorises across work-items: seg_first computes every texton's lower bound
// g_k = ||T_k||^2 - 2 P.T_k from the patch's block sums P_b, takes the texton with the smallest
// bound, computes its exact n e = n ||t||^2 - 2 n p.t, and flags the position when any other
// texton's bound does not exceed that distance (g_k <= h, h = n e + n ||p||^2 - ||P||^2); a
// texton that is not flagged has d_k >= bound_k > d_first and can neither win nor tie.
// seg_refine then computes exact distances of the surviving textons of flagged positions only.
// Every intermediate fits int: the host checks the scalar driver's bounds before choosing it.

#ifndef SEG_BLOCK
#define SEG_BLOCK 1
#endif
#ifndef SEG_CHUNK
#define SEG_CHUNK 32
#endif
#define SEG_AREA (SEG_BLOCK * SEG_BLOCK)
#define SEG_BLOCKS (4 * TEXTON_CHANNELS)

// Sum of channel c over the a x a square at (x, y), for every (x, y) of a bpitch x bh grid:
// bsum[c * bplane + y * bpitch + x]. Columns past W - a read the image's zero padding.
__kernel void seg_block_sums(__global const uchar* restrict image, int pitch,
                             __global int* restrict bsum, int bpitch, int bplane) {
  const size_t x = get_global_id(0);
  const size_t y = get_global_id(1);
  for (int c = 0; c < TEXTON_CHANNELS; ++c) {
    int s = 0;
    for (int r = 0; r < SEG_BLOCK; ++r)
      for (int i = 0; i < SEG_BLOCK; ++i)
        s += image[(y + r) * (size_t)pitch + (x + i) * TEXTON_CHANNELS + c];
    bsum[c * (size_t)bplane + y * (size_t)bpitch + x] = s;
  }
}

// The patch's block sums: block b = quadrant q * channels + channel c, quadrant q at
// ((q % 2) a, (q / 2) a).
#define SEG_LOAD_BLOCKS(P)                                                                    \
  for (int b = 0; b < SEG_BLOCKS; ++b) {                                                      \
    const int q = b / TEXTON_CHANNELS, c = b % TEXTON_CHANNELS;                               \
    P[b] = bsum[c * (size_t)bplane + (y + (q / 2) * SEG_BLOCK) * (size_t)bpitch + x +          \
                (q % 2) * SEG_BLOCK];                                                         \
  }

// g_k from the block sums; tb holds -2 T_k[b] ([texton][block]), bnorm ||T_k||^2.
inline int seg_bound(const int* P, __global const int* tb, __global const int* bnorm, int k) {
  int g = bnorm[k];
  for (int b = 0; b < SEG_BLOCKS; ++b) g += P[b] * tb[k * SEG_BLOCKS + b];
  return g;
}

// One work-item per label-grid position (x, y) of a gpitch x rows grid (columns past the last
// real one compute on padding; their results are never read back). Writes the texton with the
// smallest bound as the provisional label, its n e, the threshold h, and whether any other
// texton survives the bound.
__kernel void seg_first(__global const uchar* restrict image, int pitch,
                        __global const int* restrict bsum, int bpitch, int bplane,
                        __global const int* restrict tb, __global const int* restrict bnorm,
                        __global const int* restrict tv, __global const int* restrict tnorm,
                        int gpitch, __global ushort* restrict labels, __global int* restrict ne_out,
                        __global int* restrict h_out, __global uchar* restrict flags) {
  const size_t x = get_global_id(0);
  const size_t y = get_global_id(1);
  int P[SEG_BLOCKS];
  SEG_LOAD_BLOCKS(P)
  int gmin = INT_MAX, first = 0;
  for (int k = 0; k < TEXTON_COUNT; ++k) {
    const int g = seg_bound(P, tb, bnorm, k);
    const int better = g < gmin;
    gmin = better ? g : gmin;
    first = better ? k : first;
  }
  // ||p||^2 and p.t_first over the patch.
  const size_t at = y * (size_t)pitch + x * TEXTON_CHANNELS;
  __global const int* t = tv + (size_t)first * TEXTON_LENGTH;
  int pn = 0, pt = 0;
  for (int r = 0; r < TEXTON_PATCH; ++r) {
    for (int j = 0; j < TEXTON_ROW_VALUES; ++j) {
      const int v = image[at + r * (size_t)pitch + j];
      pn += v * v;
      pt += v * t[r * TEXTON_ROW_VALUES + j];
    }
  }
  int pp = 0;
  for (int b = 0; b < SEG_BLOCKS; ++b) pp += P[b] * P[b];
  const int ne = tnorm[first] - 2 * SEG_AREA * pt;
  const int h = ne + SEG_AREA * pn - pp;
  int survivors = 0;
  for (int k = 0; k < TEXTON_COUNT; ++k) {
    const int g = seg_bound(P, tb, bnorm, k);
    survivors += (g <= h) & (k != first);
  }
  const size_t out = y * (size_t)gpitch + x;
  labels[out] = (ushort)first;
  ne_out[out] = ne;
  h_out[out] = h;
  flags[out] = survivors > 0;
}

// One work-item per SEG_CHUNK consecutive positions of a row: the flagged ones (a minority)
// get exact distances for every texton whose bound does not exceed the best distance so far,
// in texton order, ties to the lowest index. Per-work-item loops with data-dependent branches:
// PoCL runs this kernel as plain scalar code, so only the flagged positions cost anything.
__kernel void seg_refine(__global const uchar* restrict image, int pitch,
                         __global const int* restrict bsum, int bpitch, int bplane,
                         __global const int* restrict tb, __global const int* restrict bnorm,
                         __global const int* restrict tv, __global const int* restrict tnorm,
                         int gpitch, int cols, __global ushort* restrict labels,
                         __global const int* restrict ne_in, __global const int* restrict h_in,
                         __global const uchar* restrict flags) {
  const size_t y = get_global_id(1);
  const size_t x0 = get_global_id(0) * SEG_CHUNK;
  for (size_t x = x0; x < x0 + SEG_CHUNK; ++x) {
    const size_t out = y * (size_t)gpitch + x;
    if (flags[out] && x < (size_t)cols) {
      int P[SEG_BLOCKS];
      SEG_LOAD_BLOCKS(P)
      const int first = labels[out];
      int best = first;
      int best_ne = ne_in[out];
      const int c0 = h_in[out] - best_ne;
      int h = h_in[out];
      const size_t at = y * (size_t)pitch + x * TEXTON_CHANNELS;
      for (int k = 0; k < TEXTON_COUNT; ++k) {
        if (k == first || seg_bound(P, tb, bnorm, k) > h) continue;
        __global const int* t = tv + (size_t)k * TEXTON_LENGTH;
        int pt = 0;
        for (int r = 0; r < TEXTON_PATCH; ++r)
          for (int j = 0; j < TEXTON_ROW_VALUES; ++j)
            pt += image[at + r * (size_t)pitch + j] * t[r * TEXTON_ROW_VALUES + j];
        const int ne = tnorm[k] - 2 * SEG_AREA * pt;
        if (ne < best_ne || (ne == best_ne && k < best)) {
          best = k;
          best_ne = ne;
          h = best_ne + c0;
        }
      }
      labels[out] = (ushort)best;
    }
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

// One work-item per window (j, i): the 4-corner box sum of its m x m label positions.
__kernel void seg_boxes(__global const long* restrict integral, int ipitch, int stride, int m,
                        __global long* restrict boxes) {
  const size_t j = get_global_id(0);
  const size_t i = get_global_id(1);
  const size_t top = i * (size_t)stride * (size_t)ipitch + j * (size_t)stride;
  const size_t bottom = top + (size_t)m * (size_t)ipitch;
  boxes[i * get_global_size(0) + j] =
      (integral[bottom + m] - integral[bottom]) - (integral[top + m] - integral[top]);
}
