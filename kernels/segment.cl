// The sliding-window roughness map on OpenCL (exact mode: label grid, window sums). Built behind
// texton.cl (texton_nearest(), TEXTON_* options); host side and work-item mapping:
// backends/opencl/segment_opencl.cpp. The label grid is exact (the nearest texton by integer
// distances, ties to the lowest index), so it equals every CPU backend's bit for bit; the window
// sums are long integers, identical to scalar's box sums.
//
// Extra build options: -DSEG_BLOCK=<a> (patch / 2, >= 1), -DSEG_LANES=<the texton count rounded
// up to a multiple of 32>, -DSEG_MARGIN=<m> (below).
//
// The fast path is the block-sum pruning of backends/simd/segment_driver.h: every texton's lower
// bound g_k = ||T_k||^2 - 2 P.T_k from the patch's block sums P_b, the exact distance
// n e = n ||t||^2 - 2 n p.t of the texton with the smallest bound, and exact distances for the
// textons whose bound does not exceed that (g_k <= h, h = n e + n ||p||^2 - ||P||^2); a texton
// that is skipped has d_k >= bound_k > d_best and can neither win nor tie.
// Every intermediate fits int: the host checks the scalar driver's bounds before choosing it.
// The bounds alone are computed in float (products and sums of integers: 4x cheaper than int32
// multiplies on a CPU) and truncated to int; they are only used to skip textons, so rounding is
// allowed as long as no texton that could win or tie is skipped: the threshold is raised by
// SEG_MARGIN, the host's bound on the rounding error of the 4 * channels + 1 float operations
// per bound (2 m u sum |terms|, u = 2^-24, plus 2 for the conversion). The labels stay exact:
// every texton that is not skipped gets its exact integer distance, and the texton taken as
// "first" may be any one (the one with the smallest rounded bound).

#ifndef SEG_BLOCK
#define SEG_BLOCK 1
#endif
#ifndef SEG_LANES
#define SEG_LANES 32
#endif
#ifndef SEG_MARGIN
#define SEG_MARGIN 0
#endif
#define SEG_AREA (SEG_BLOCK * SEG_BLOCK)
#define SEG_BLOCKS (4 * TEXTON_CHANNELS)
// Patch values per texton in the short tables, TEXTON_LENGTH rounded up to a multiple of 16.
#define SEG_VALUES ((TEXTON_LENGTH + 15) / 16 * 16)

// The per-window sums of one label row: with q = weights[label] (fixed point, long),
// out[j] = sum of q over the m positions j * stride .. j * stride + m - 1 of the row, for the
// wcols windows of a window row. prefix holds cols + 1 longs of scratch.
inline void seg_row_windows(__global const ushort* row_labels, __global const long* weights,
                            int cols, int stride, int m, int wcols, __global long* prefix,
                            __global long* out) {
  long s = 0;
  prefix[0] = 0;
  for (int x = 0; x < cols; ++x) {
    s += weights[row_labels[x]];
    prefix[x + 1] = s;
  }
  for (int j = 0; j < wcols; ++j) out[j] = prefix[j * stride + m] - prefix[j * stride];
}

// Exact labels of one label row y per work-item, then its window sums (work-groups of one).
// The per-position search branches on data, which PoCL cannot vectorise across work-items, so
// the kernel is written for vectors inside a work-item instead: its loops run over textons
// (bounds) and over patch values (16-bit multiply-adds), like the scalar driver's rows.
//
// Per row, in the work-item's scratch (ring_stride shorts of ring_scratch, 6 arrays of
// int_stride ints of int_scratch, cols + 1 longs of long_scratch):
//  - ring: the patch rows y .. y + p - 1 interleaved per value, value v of patch row r at
//    ring[v * p + r], for the gpitch + p columns the row's patches touch. The patch of x is then
//    the TEXTON_LENGTH consecutive values from ring + x * channels * p, in the (value, row)
//    order the host gives the texton table; the 16 zeros past the end let the last position
//    read SEG_VALUES values (the table is zero there).
//  - block sums: band sums over the top a rows (ta) and the next a rows (tb) per value, then
//    their horizontal a-sums (ha, hb): P of quadrant (0,0) channel c is ha[x * channels + c],
//    (a,0) ha[(x + a) * channels + c], (0,a) hb[x * channels + c], (a,a) hb[(x + a) ...].
//  - vsq, colsq: per value and per column, the sum of the squared values over the patch rows,
//    so that ||p||^2 slides along the row.
// Positions up to gpitch - 1 are labelled (padding columns on the image's zero padding: valid
// labels, never read back); the window sums use the real `cols` only.
__kernel void seg_labels(__global const uchar* restrict image, int pitch,
                         __global const float* restrict tb_w, __global const float* restrict bnorm,
                         __global const short* restrict tv, __global const int* restrict tnorm,
                         int gpitch, int cols, __global ushort* restrict labels,
                         __global short* restrict ring_scratch, int ring_stride,
                         __global int* restrict int_scratch, int int_stride,
                         __global const long* restrict weights, int stride,
                         int m, int wcols, __global long* restrict long_scratch,
                         __global long* restrict window_rows) {
  const size_t y = get_global_id(0);
  const int span = (gpitch + TEXTON_PATCH) * TEXTON_CHANNELS;  // values the row's patches touch
  __global short* ring = ring_scratch + y * (size_t)ring_stride;
  __global int* ta = int_scratch + y * (size_t)int_stride * 6;
  __global int* tb = ta + int_stride;
  __global int* ha = tb + int_stride;
  __global int* hb = ha + int_stride;
  __global int* colsq = hb + int_stride;
  __global int* vsq = colsq + int_stride;

  // One pass over the span's values: the ring (stores interleaved by p, which the compiler
  // vectorises as an interleaved store group), the band sums and the squares per value.
  const size_t row0 = y * (size_t)pitch;
  for (int v = 0; v < span; ++v) {
    int top = 0, bottom = 0, sq = 0;
#pragma unroll
    for (int r = 0; r < TEXTON_PATCH; ++r) {
      const int val = image[row0 + (size_t)r * (size_t)pitch + v];
      ring[v * TEXTON_PATCH + r] = (short)val;
      top += r < SEG_BLOCK ? val : 0;
      bottom += (r >= SEG_BLOCK && r < 2 * SEG_BLOCK) ? val : 0;
      sq += val * val;
    }
    ta[v] = top;
    tb[v] = bottom;
    vsq[v] = sq;
  }
  for (int i = span * TEXTON_PATCH; i < span * TEXTON_PATCH + 16; ++i) ring[i] = 0;
  for (int v = 0; v + (SEG_BLOCK - 1) * TEXTON_CHANNELS < span; ++v) {
    int top = 0, bottom = 0;
#pragma unroll
    for (int i = 0; i < SEG_BLOCK; ++i) {
      top += ta[v + i * TEXTON_CHANNELS];
      bottom += tb[v + i * TEXTON_CHANNELS];
    }
    ha[v] = top;
    hb[v] = bottom;
  }
  for (int col = 0; col < gpitch + TEXTON_PATCH; ++col) {
    int sq = 0;
#pragma unroll
    for (int c = 0; c < TEXTON_CHANNELS; ++c) sq += vsq[col * TEXTON_CHANNELS + c];
    colsq[col] = sq;
  }

  int g[SEG_LANES];
  int pn = 0;  // ||p||^2 of the current position
  for (int col = 0; col < TEXTON_PATCH; ++col) pn += colsq[col];
  for (int x = 0; x < gpitch; ++x) {
    __global const short* pv = ring + x * TEXTON_ROW_VALUES;
    // Unrolled with constant offsets, so P lives in registers and the texton loop below is the
    // innermost one (vectorised over textons, no stores of partial sums).
    float Pf[SEG_BLOCKS];
    int pp = 0;
#pragma unroll
    for (int c = 0; c < TEXTON_CHANNELS; ++c) {
      const int v = x * TEXTON_CHANNELS + c, w = v + SEG_BLOCK * TEXTON_CHANNELS;
      const int q0 = ha[v], q1 = ha[w], q2 = hb[v], q3 = hb[w];
      Pf[c] = (float)q0;
      Pf[TEXTON_CHANNELS + c] = (float)q1;
      Pf[2 * TEXTON_CHANNELS + c] = (float)q2;
      Pf[3 * TEXTON_CHANNELS + c] = (float)q3;
      pp += q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3;
    }
    int gmin = INT_MAX;
    for (int k = 0; k < SEG_LANES; ++k) {
      // Four partial sums: short dependency chains (one chain of 13 multiply-adds would be
      // latency-bound).
      float s[4] = {bnorm[k], 0.0f, 0.0f, 0.0f};
#pragma unroll
      for (int b = 0; b < SEG_BLOCKS; ++b) s[b % 4] += Pf[b] * tb_w[b * SEG_LANES + k];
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
    // The survivors as bit masks of 32 lanes (SEG_LANES is a multiple of 32), visited in index
    // order (lowest set bit first): no branch per texton, only per survivor (most positions
    // have none but `first`).
    for (int base = 0; base < SEG_LANES; base += 32) {
      uint mask = 0;
      for (int k = 0; k < 32; ++k) mask |= (uint)(g[base + k] <= h) << k;
      if (first >= base && first < base + 32) mask &= ~(1u << (first - base));
      while (mask != 0) {
        const int k = base + 31 - (int)clz(mask & (~mask + 1u));
        mask &= mask - 1u;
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
    pn += colsq[x + TEXTON_PATCH] - colsq[x];
  }
  seg_row_windows(labels + y * (size_t)gpitch, weights, cols, stride, m, wcols,
                  long_scratch + y * (size_t)(cols + 1), window_rows + y * (size_t)wcols);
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

// The wide path's window sums of one label row per work-item (the fast path does this at the
// end of seg_labels).
__kernel void seg_window_rows(__global const ushort* restrict labels, int gpitch, int cols,
                              __global const long* restrict weights, int stride, int m, int wcols,
                              __global long* restrict long_scratch, __global long* restrict window_rows) {
  const size_t y = get_global_id(0);
  seg_row_windows(labels + y * (size_t)gpitch, weights, cols, stride, m, wcols,
                  long_scratch + y * (size_t)(cols + 1), window_rows + y * (size_t)wcols);
}

// One work-item per window column j: box[i][j] = sum of the window-row sums of label rows
// i * stride .. i * stride + m - 1 (integers: the order of the sums cannot change the result).
__kernel void seg_boxes(__global const long* restrict window_rows, int wcols, int wrows, int stride,
                        int m, __global long* restrict boxes) {
  const size_t j = get_global_id(0);
  for (int i = 0; i < wrows; ++i) {
    long s = 0;
    for (int r = 0; r < m; ++r) s += window_rows[(size_t)(i * stride + r) * wcols + j];
    boxes[(size_t)i * wcols + j] = s;
  }
}

// Sampled mode on the fast path: one work-item per window counts the labels of its `patches`
// positions ([window][patch] (x, y) pairs; padding windows hold (0, 0)) in the label grid:
// counts[window][texton]. Each work-item owns its counts, so the result is deterministic.
__kernel void seg_sampled_counts(__global const ushort* restrict labels, int gpitch,
                                 __global const int* restrict positions, int patches,
                                 __global uint* restrict counts) {
  const size_t w = get_global_id(0);
  __global uint* c = counts + w * TEXTON_COUNT;
  for (int k = 0; k < TEXTON_COUNT; ++k) c[k] = 0;
  for (int i = 0; i < patches; ++i) {
    const size_t at = (w * (size_t)patches + i) * 2;
    c[labels[(size_t)positions[at + 1] * (size_t)gpitch + positions[at]]] += 1;
  }
}
