// Pyramidal Lucas-Kanade (Bouguet) on OpenCL: the pyramids and the per-point iterations.
// Host side, buffers and launch order: backends/opencl/lk_opencl.cpp. The arithmetic is that of
// the scalar reference (backends/scalar/lk_scalar.cpp) operation for operation: the same
// integers (14-bit bilinear weights, intensities x32, Scharr derivatives), the same float sums
// in the same order, the same float expressions for the eigenvalue, the solve and the update.
//
// Build options: -DLK_WIN=<window side> (odd, 3..101); -DLK_INTERLEAVE=1 to interleave the
// work-items' scratch values (for GPUs; see lk_track).
//
// Images live in padded buffers: every level (the base included) carries a reflect-101 margin
// of `border` = LK_WIN + 1 px on every side, so every read of a window or of its Scharr
// neighbourhood (top-left >= -LK_WIN, one more pixel for the filter) is an unchecked read at a
// constant offset, and the reflected values are those the scalar code reads from its padded
// levels and reflected base-level patches.

// No fused multiply-adds: the scalar reference is compiled with -ffp-contract=off.
#pragma OPENCL FP_CONTRACT OFF

#ifndef LK_WIN
#define LK_WIN 21
#endif
#define LK_W8 (LK_WIN & ~7)      // columns summed in SIMD-order lanes; the rest is the tail
#define LK_AREA (LK_WIN * LK_WIN)
#define LK_N1 (LK_WIN + 1)
#define LK_SCRATCH (3 * LK_AREA + 2 * LK_N1 * LK_N1)  // int16 values per work-item
#ifndef LK_INTERLEAVE
#define LK_INTERLEAVE 0
#endif
#define LK_BITS 14               // bilinear weights in 1/2^14
#define LK_SUM_SCALE (1.0f / (float)(1 << 20))  // undoes the x32 x32 of value and gradient

// Reflect-101 index, repeated for indices more than one length outside (core/pyramid.h).
// `single` (uniform: the margin is at most n - 1 px) says one mirror suffices: then the index
// is two selects, which PoCL vectorises across work-items; the loop is for tiny levels.
inline int lk_reflect101(int p, int n, int single) {
  if (single) {
    p = p < 0 ? -p : p;
    return p >= n ? 2 * n - 2 - p : p;
  }
  if (n == 1) return 0;
  while (p < 0 || p >= n) p = p < 0 ? -p : 2 * n - 2 - p;
  return p;
}

// Kernel 1: the reflect-101 margin of one padded level whose interior (w x h at (border,
// border) of rows `pitch` bytes apart, from `offset`) is already written, as a 2-D range of
// `cols` x `rows` work-items (rows of work-items) at padded position (x0 + i, y0 + j) with
// x stepping over the columns given by `xs` (0: consecutive from x0; else the left margin and
// then the right one) and likewise y: one launch covers the rows above and below (full padded
// width), another the columns left and right of the interior rows. Each work-item copies the
// interior pixel it mirrors, so no launch depends on another. PoCL costs a few ns per
// work-item on these small kernels, so the interior, most of a level, is never touched (the
// base level is uploaded straight into it; levels above are written by kernel 2).
__kernel void lk_margin(__global uchar* restrict level, int offset, int pitch, int w, int h,
                        int border, int single, int cols, int rows, int split_x, int split_y) {
  const int i = LS_MIN((int)get_global_id(0), cols - 1), j = get_global_id(1);
  // split: the first `border` indices are the low margin, the rest the high one.
  const int px = split_x ? (i < border ? i : w + i) : i;
  const int py = split_y ? (j < border ? j : h + j) : border + j;
  const int sx = lk_reflect101(px - border, w, single) + border;
  const int sy = lk_reflect101(py - border, h, single) + border;
  __global uchar* base = level + offset;
  const uchar v = base[(size_t)sy * (size_t)pitch + (size_t)sx];
  if ((int)get_global_id(0) < cols) base[(size_t)py * (size_t)pitch + (size_t)px] = v;
}

// Kernel 2: the interior of one cv::pyrDown level (dw x dh), one work-item per pixel, rows of
// work-items, read from the padded level below: its reads (2x-2..2x+2, 2y-2..2y+2) that fall
// outside that level land in its reflect-101 margin, which holds exactly the values
// cv::pyrDown's reflected rows and columns give. Integer sums: bit-exact. Surplus work-items
// compute on valid pixels and store nothing.
__kernel void lk_pyr_down(__global const uchar* restrict src_base, int src_offset, int src_pitch,
                          __global uchar* restrict dst_base, int dst_offset, int dst_pitch,
                          int dw, int dh, int border) {
  const int px = get_global_id(0), py = get_global_id(1);
  const int x = LS_MIN(px, dw - 1), y = LS_MIN(py, dh - 1);
  const size_t sp = (size_t)src_pitch;
  __global const uchar* s =
      src_base + src_offset + (size_t)(2 * y + border) * sp + (size_t)(2 * x + border);
  int t[5];
  for (int d = -2; d <= 2; ++d) {
    __global const uchar* c = s + d;
    t[d + 2] = c[-2 * (ptrdiff_t)sp] + c[2 * sp] + 4 * (c[-(ptrdiff_t)sp] + c[sp]) + 6 * c[0];
  }
  const int sum = t[0] + t[4] + 4 * (t[1] + t[3]) + 6 * t[2];
  if (px < dw && py < dh)
    dst_base[dst_offset + (size_t)(py + border) * (size_t)dst_pitch + (size_t)(px + border)] =
        (uchar)((sum + 128) >> 8);
}

// 14-bit bilinear weights of the fractional offsets (a, b), as lk_scalar.cpp's
// bilinear_weights(): the same float expressions, rounded to nearest even.
#define LK_WEIGHTS(a, b, w00, w01, w10, w11)                                            \
  {                                                                                     \
    const float one_ = (float)(1 << LK_BITS);                                           \
    w00 = convert_int_rte((1.0f - (a)) * (1.0f - (b)) * one_);                          \
    w01 = convert_int_rte((a) * (1.0f - (b)) * one_);                                   \
    w10 = convert_int_rte((1.0f - (a)) * (b) * one_);                                   \
    w11 = (1 << LK_BITS) - w00 - w01 - w10;                                             \
  }

// Kernel 3: one work-item per point, all levels, coarse to fine (lk_scalar.cpp's track()).
// The template of the current level (intensities x32 and derivatives, int16) and the Scharr
// derivatives of its (LK_WIN+1)^2 block live in `scratch`, LK_SCRATCH values per work-item:
// with LK_INTERLEAVE (GPUs) element e of work-item g is at e * global_size + g, so neighbouring
// work-items touch neighbouring values (coalesced); otherwise (CPUs) each work-item's values
// are contiguous, so the loops of one work-item read and write consecutive addresses, which is
// what a CPU's caches and the compiler's vectoriser want (PoCL does not vectorise across
// work-items that run loops of their own). `info` holds (offset, pitch, width, height) per
// level, the same for both pyramids. Surplus work-items track the last point again and store
// nothing.
__kernel void lk_track(__global const uchar* restrict prev, __global const uchar* restrict next,
                       __constant int* info, int levels, int border,
                       __global const float* restrict points, __global float* restrict tracked,
                       __global uchar* restrict status, __global short* restrict scratch, int n,
                       float min_eig, float eps2, int max_iterations) {
  const int gid = get_global_id(0);
  const int pi = LS_MIN(gid, n - 1);
#if LK_INTERLEAVE
  const size_t gs = get_global_size(0);
  __global short* t_iv = scratch + gid;
#define LK_E(e) ((size_t)(e) * gs)
#else
  __global short* t_iv = scratch + (size_t)gid * LK_SCRATCH;
#define LK_E(e) ((size_t)(e))
#endif
  __global short* t_dx = t_iv + LK_E(LK_AREA);
  __global short* t_dy = t_dx + LK_E(LK_AREA);
  __global short* b_gx = t_dy + LK_E(LK_AREA);
  __global short* b_gy = b_gx + LK_E(LK_N1 * LK_N1);

  const float half_win = (float)(LK_WIN - 1) * 0.5f;
  const float ptx = points[2 * pi], pty = points[2 * pi + 1];
  int ok = 1;
  float out_x = ptx, out_y = pty;
  const int finite = isfinite(ptx) && isfinite(pty);
  if (!finite) ok = 0;
  for (int level = finite ? levels : -1; level >= 0; --level) {
    const int offset = info[4 * level], pitch_i = info[4 * level + 1];
    const int lw = info[4 * level + 2], lh = info[4 * level + 3];
    const size_t pitch = (size_t)pitch_i;
    const float scale = 1.0f / (float)(1 << level);  // a power of two: exact
    const float p_x = ptx * scale, p_y = pty * scale;
    if (level != levels) {
      out_x = out_x * 2.0f;
      out_y = out_y * 2.0f;
    } else {
      out_x = p_x;
      out_y = p_y;
    }
    const float guess_x = out_x, guess_y = out_y;

    const float tl_x = p_x - half_win, tl_y = p_y - half_win;
    const float fx = floor(tl_x), fy = floor(tl_y);
    if (!(fx >= (float)(-LK_WIN) && fx < (float)lw && fy >= (float)(-LK_WIN) && fy < (float)lh)) {
      if (level == 0) ok = 0;
      continue;
    }
    const int ix = (int)fx, iy = (int)fy;
    int w00, w01, w10, w11;
    LK_WEIGHTS(tl_x - fx, tl_y - fy, w00, w01, w10, w11);
    const int u0 = LS_MAX(0, -ix), u1 = LS_MIN(LK_WIN + 1, lw - ix);
    const int v0 = LS_MAX(0, -iy), v1 = LS_MIN(LK_WIN + 1, lh - iy);

    // Scharr derivatives of the (LK_WIN+1)^2 block whose (0, 0) is level pixel (ix, iy): zero
    // outside the level (OpenCV pads its derivative image with zeros); inside, [3 10 3]
    // smoothing times the central difference, as lk_scalar.cpp's gradient_block().
    __global const uchar* ip = prev + offset + (size_t)(iy + border) * pitch + (size_t)(ix + border);
    for (int v = 0; v < LK_N1; ++v) {
      __global const uchar* rm = ip + (size_t)v * pitch - pitch;
      __global const uchar* r = rm + pitch;
      __global const uchar* rp = r + pitch;
      const int in_v = v >= v0 && v < v1;
      for (int u = 0; u < LK_N1; ++u) {
        const int sm = 3 * (rm[u - 1] + rp[u - 1]) + 10 * r[u - 1];
        const int sp = 3 * (rm[u + 1] + rp[u + 1]) + 10 * r[u + 1];
        const int gy = 3 * ((rp[u - 1] - rm[u - 1]) + (rp[u + 1] - rm[u + 1])) + 10 * (rp[u] - rm[u]);
        const int inside = in_v && u >= u0 && u < u1;
        b_gx[LK_E(v * LK_N1 + u)] = (short)(inside ? sp - sm : 0);
        b_gy[LK_E(v * LK_N1 + u)] = (short)(inside ? gy : 0);
      }
    }

    // The template and the gradient matrix. Sums in lk_scalar.cpp's gradient_sums() order:
    // lane k takes the columns x = k (mod 4) below LK_W8, row after row; the tail columns go
    // to one float each; every product is exact in float.
    float l11[4] = {0.f, 0.f, 0.f, 0.f}, l12[4] = {0.f, 0.f, 0.f, 0.f}, l22[4] = {0.f, 0.f, 0.f, 0.f};
    float s11 = 0.f, s12 = 0.f, s22 = 0.f;
#define LK_TEMPLATE_PIXEL(x, y, dx, dy)                                                        \
  {                                                                                           \
    __global const uchar* r0 = ip + (size_t)(y) * pitch;                                      \
    __global const uchar* r1 = r0 + pitch;                                                    \
    const int g0 = (y) * LK_N1 + (x), g1 = g0 + LK_N1;                                        \
    const int iv = (r0[x] * w00 + r0[(x) + 1] * w01 + r1[x] * w10 + r1[(x) + 1] * w11 +       \
                    (1 << (LK_BITS - 6))) >> (LK_BITS - 5);                                   \
    dx = (b_gx[LK_E(g0)] * w00 + b_gx[LK_E(g0 + 1)] * w01 + b_gx[LK_E(g1)] * w10 +            \
          b_gx[LK_E(g1 + 1)] * w11 + (1 << (LK_BITS - 1))) >> LK_BITS;                        \
    dy = (b_gy[LK_E(g0)] * w00 + b_gy[LK_E(g0 + 1)] * w01 + b_gy[LK_E(g1)] * w10 +            \
          b_gy[LK_E(g1 + 1)] * w11 + (1 << (LK_BITS - 1))) >> LK_BITS;                        \
    const int e_ = (y) * LK_WIN + (x);                                                        \
    t_iv[LK_E(e_)] = (short)iv;                                                               \
    t_dx[LK_E(e_)] = (short)dx;                                                               \
    t_dy[LK_E(e_)] = (short)dy;                                                               \
  }
    for (int y = 0; y < LK_WIN; ++y) {
      for (int x0 = 0; x0 < LK_W8; x0 += 4) {
#pragma unroll
        for (int k = 0; k < 4; ++k) {
          int dx, dy;
          LK_TEMPLATE_PIXEL(x0 + k, y, dx, dy);
          const float fdx = (float)dx, fdy = (float)dy;
          l22[k] = l22[k] + fdy * fdy;
          l12[k] = l12[k] + fdx * fdy;
          l11[k] = l11[k] + fdx * fdx;
        }
      }
      for (int x = LK_W8; x < LK_WIN; ++x) {
        int dx, dy;
        LK_TEMPLATE_PIXEL(x, y, dx, dy);
        s11 += (float)(dx * dx);
        s12 += (float)(dx * dy);
        s22 += (float)(dy * dy);
      }
    }
    const float A11 = (s11 + ((l11[0] + l11[2]) + (l11[1] + l11[3]))) * LK_SUM_SCALE;
    const float A12 = (s12 + ((l12[0] + l12[2]) + (l12[1] + l12[3]))) * LK_SUM_SCALE;
    const float A22 = (s22 + ((l22[0] + l22[2]) + (l22[1] + l22[3]))) * LK_SUM_SCALE;
    float det = A11 * A22 - A12 * A12;
    // Smallest eigenvalue per window pixel (OpenCV's normalisation).
    const float eig = (A22 + A11 - sqrt((A11 - A22) * (A11 - A22) + 4.0f * A12 * A12)) /
                      (float)(2 * LK_WIN * LK_WIN);
    if (eig < min_eig || det < FLT_EPSILON) {
      if (level == 0) ok = 0;
      continue;
    }
    det = 1.0f / det;

    float pos_x = guess_x - half_win, pos_y = guess_y - half_win;  // window top-left in the next image
    float prev_dx = 0.f, prev_dy = 0.f;
    for (int it = 0; it < max_iterations; ++it) {
      const float gx = floor(pos_x), gy = floor(pos_y);
      if (!(gx >= (float)(-LK_WIN) && gx < (float)lw && gy >= (float)(-LK_WIN) && gy < (float)lh)) {
        if (level == 0) ok = 0;
        break;
      }
      const int jx = (int)gx, jy = (int)gy;
      int m00, m01, m10, m11;
      LK_WEIGHTS(pos_x - gx, pos_y - gy, m00, m01, m10, m11);
      __global const uchar* jp = next + offset + (size_t)(jy + border) * pitch + (size_t)(jx + border);
      // Mismatch sums in lk_scalar.cpp's mismatch_sums() order: per 8 columns below LK_W8,
      // lane k takes the exact int sum of columns k and k + 4; the tail one float each.
      float bx[4] = {0.f, 0.f, 0.f, 0.f}, by[4] = {0.f, 0.f, 0.f, 0.f};
      float tx = 0.f, ty = 0.f;
      for (int y = 0; y < LK_WIN; ++y) {
        __global const uchar* r0 = jp + (size_t)y * pitch;
        __global const uchar* r1 = r0 + pitch;
        for (int x0 = 0; x0 < LK_W8; x0 += 8) {
#pragma unroll
          for (int k = 0; k < 4; ++k) {
            const int xa = x0 + k, xb = x0 + k + 4;
            const size_t ea = LK_E(y * LK_WIN + xa), eb = LK_E(y * LK_WIN + xb);
            const int da = ((r0[xa] * m00 + r0[xa + 1] * m01 + r1[xa] * m10 + r1[xa + 1] * m11 +
                             (1 << (LK_BITS - 6))) >> (LK_BITS - 5)) - t_iv[ea];
            const int db = ((r0[xb] * m00 + r0[xb + 1] * m01 + r1[xb] * m10 + r1[xb + 1] * m11 +
                             (1 << (LK_BITS - 6))) >> (LK_BITS - 5)) - t_iv[eb];
            bx[k] = bx[k] + (float)(da * t_dx[ea] + db * t_dx[eb]);
            by[k] = by[k] + (float)(da * t_dy[ea] + db * t_dy[eb]);
          }
        }
        for (int x = LK_W8; x < LK_WIN; ++x) {
          const size_t e = LK_E(y * LK_WIN + x);
          const int d = ((r0[x] * m00 + r0[x + 1] * m01 + r1[x] * m10 + r1[x + 1] * m11 +
                          (1 << (LK_BITS - 6))) >> (LK_BITS - 5)) - t_iv[e];
          tx += (float)(d * t_dx[e]);
          ty += (float)(d * t_dy[e]);
        }
      }
      const float B1 = (tx + ((bx[0] + bx[2]) + (bx[1] + bx[3]))) * LK_SUM_SCALE;
      const float B2 = (ty + ((by[0] + by[2]) + (by[1] + by[3]))) * LK_SUM_SCALE;
      const float dx = (A12 * B2 - A22 * B1) * det;
      const float dy = (A12 * B1 - A11 * B2) * det;
      pos_x += dx;
      pos_y += dy;
      out_x = pos_x + half_win;
      out_y = pos_y + half_win;
      // The scalar reference compares dx^2 + dy^2 in double (exact squares); float differs only
      // when the sum lies within a few float ulps of eps^2.
      if (dx * dx + dy * dy <= eps2) break;
      // |s| < 0.01 (double) is |s| <= 0.01f for a float s: 0.01f is the largest float below 0.01.
      if (it > 0 && fabs(dx + prev_dx) <= 0.01f && fabs(dy + prev_dy) <= 0.01f) {
        out_x -= dx * 0.5f;
        out_y -= dy * 0.5f;
        break;
      }
      prev_dx = dx;
      prev_dy = dy;
    }
  }
  // The final position must still have its window on the base image.
  if (ok) {
    const float fx = floor(out_x - half_win), fy = floor(out_y - half_win);
    if (!(fx >= (float)(-LK_WIN) && fx < (float)info[2] && fy >= (float)(-LK_WIN) &&
          fy < (float)info[3]))
      ok = 0;
  }
  if (gid < n) {
    tracked[2 * gid] = out_x;
    tracked[2 * gid + 1] = out_y;
    status[gid] = (uchar)ok;
  }
}
