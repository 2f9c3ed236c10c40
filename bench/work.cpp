// The formulas of work.h; bench/WORK.md derives each one step by step.
#include "work.h"

#include <algorithm>

namespace landsight::bench {

std::string_view op_class_name(OpClass c) {
  switch (c) {
    case OpClass::u8: return "u8";
    case OpClass::i16: return "i16";
    case OpClass::f32: return "f32";
    case OpClass::f64: return "f64";
  }
  return "?";
}

Work fast_work(int w, int h, double corners) {
  // Every pixel at least 3 px from the border is tested: its two thresholds (centre + t,
  // centre - t: 2 ops) and the 16 circle pixels compared with each (32 ops).
  const double tested = static_cast<double>(std::max(0, w - 6)) * std::max(0, h - 6);
  Work work;
  work.ops = 34.0 * tested;
  // The image read once (the circle's 7 rows stay in cache), each corner written (x, y, score:
  // three int32).
  work.bytes = static_cast<double>(w) * h + 12.0 * corners;
  return work;
}

Work lk_work(int w, int h, int levels, int window, double points) {
  Work work;
  // Pyramid, both frames: each level halves the one below with the separable 5-tap Gaussian,
  // a horizontal pass at the output's columns over every input row, then a vertical pass at
  // the output's pixels; 5 multiplies + 4 adds = 9 ops per tap row. Each level is written once
  // and read once by the tracking (both frames).
  int wi = w, hi = h, used = 1;  // the base is always tracked on
  for (int l = 1; l <= levels; ++l) {
    const int wo = (wi + 1) / 2, ho = (hi + 1) / 2;
    work.ops += 2.0 * 9.0 * (static_cast<double>(wo) * hi + static_cast<double>(wo) * ho);
    work.bytes += 2.0 * 2.0 * static_cast<double>(wo) * ho;
    // A level too small for the window is skipped by the tracking (lk.h).
    if (wo > window && ho > window) ++used;
    wi = wo;
    hi = ho;
  }
  work.bytes += 2.0 * static_cast<double>(w) * h;  // both base frames read
  // Per point and tracked level, per window pixel: bilinear interpolation of the previous
  // frame (4 multiplies + 3 adds = 7), its Scharr derivatives x and y (5 each), the gradient
  // matrix's three products and sums (6): 28 ops once; per iteration the next frame's bilinear
  // value (7), the difference (1) and the mismatch vector's two products and sums (4): 12 ops.
  const double area = static_cast<double>(window) * window;
  work.ops += points * used * area * (28.0 + 12.0);
  // Each point: its position read (2 floats), the tracked position (2 floats) and status written.
  work.bytes += points * (8.0 + 8.0 + 1.0);
  return work;
}

Work fit_work(double points, int hypotheses, int terms) {
  const double t = terms;
  // Solving a t x t system by elimination: 2t^3/3 for the forward pass, t^2 back substitution.
  const double solve = 2.0 * t * t * t / 3.0 + t * t;
  Work work;
  // Once: the normalised coordinates (2 ops per axis) and, quadratic, x^2, xy, y^2.
  work.ops += points * (terms == 5 ? 7.0 : 4.0);
  // Per component (u and v), per hypothesis: the sample's solve, then every point's residual
  // (t multiplies, t - 1 adds, 1 subtract), its absolute value, the inlier compare and the
  // residual sum: 2t + 3 ops.
  work.ops += 2.0 * hypotheses * (solve + points * (2.0 * t + 3.0));
  // Per component, the refit: the normal equations' upper triangle (t(t+1)/2 multiply-adds per
  // point) and right-hand side (t multiply-adds), the solve, and eps (every residual again).
  work.ops += 2.0 * (points * (t * (t + 1.0) + 2.0 * t) + solve + points * (2.0 * t + 3.0));
  // The flow vectors read (4 floats each), the result written (parameters, eps: about 128 bytes).
  work.bytes = points * 16.0 + 128.0;
  return work;
}

Work texton_work(double patches, int textons, int length) {
  Work work;
  // The ports compute |p - t|^2 as |p|^2 + |t|^2 - 2 p.t (texton_kernel.h): |t|^2 once per
  // dictionary, at configure(). Per patch its norm (a multiply and an add per value: 2L); per
  // patch and texton the dot product (2L), the distance from the three terms (3) and the compare
  // with the best so far (1); per patch the histogram count (1); per texton the normalisation (1).
  work.ops = patches * (2.0 * length + textons * (2.0 * length + 4.0) + 1.0) + textons;
  // The patch pixels (one byte per value), the positions (two int32) and labels (uint16) per
  // patch, the dictionary (16-bit fixed point) and the histogram (float per texton).
  work.bytes = patches * (length + 8.0 + 2.0) + textons * (2.0 * length + 4.0);
  return work;
}

Work segment_exact_work(int w, int h, int channels, int patch_size, int textons, int window, int stride) {
  const int length = patch_size * patch_size * channels;
  const double positions = static_cast<double>(std::max(0, w - patch_size + 1)) * std::max(0, h - patch_size + 1);
  const double windows = static_cast<double>(std::max(0, (w - window) / stride + 1)) *
                         std::max(0, (h - window) / stride + 1);
  Work work;
  // Brute force at every position, as texton_work (norm, then dot product, distance and compare
  // per texton); then the integral image of the labels'
  // weights (a lookup-add along the row and the add of the row above: 2 ops per position) and
  // per window a box sum (3 adds), the mean (1 multiply) and the intercept (1 add).
  work.ops = positions * (2.0 * length + textons * (2.0 * length + 4.0)) + 2.0 * positions + 5.0 * windows;
  // The image read once (neighbouring patches share their pixels), the label grid written
  // (uint16), the integral image written and read (double), the map written (float), the
  // dictionary read.
  work.bytes = static_cast<double>(w) * h * channels + positions * (2.0 + 16.0) + windows * 4.0 +
               textons * 2.0 * length;
  return work;
}

}  // namespace landsight::bench
