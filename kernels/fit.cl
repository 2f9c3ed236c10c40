// RANSAC scoring of the flow-field fit in float: one work-item per (component, hypothesis).
// Host side, the decision rule and why it reproduces the double-precision scalar reference
// exactly: backends/opencl/fit_opencl.cpp.
//
// Build options: -DFIT_K=<terms per component> (5 quadratic, 3 linear).

#pragma OPENCL FP_CONTRACT OFF

#ifndef FIT_K
#define FIT_K 5
#endif

// The bound on |float residual - double residual| is FIT_BOUND * (|t| + |p0| + sum |p_k c_k|
// + threshold) + FIT_TINY. The float rounding of the inputs and of the prediction's K + 2
// operations stays below (K + 3) * 2^-24 of that magnitude; 64 * 2^-24 leaves a factor of 8 on
// top for the rounding of the bound itself and of the comparisons. FIT_TINY covers devices
// that flush subnormals to zero.
#define FIT_BOUND (64.0f / 16777216.0f)
#define FIT_TINY 1e-30f

// points: 2 * FIT_K rows of `n` floats; row c * FIT_K is component c's target (u, then v), rows
// c * FIT_K + k (k >= 1) its term k at every point. params: FIT_K floats per work-item
// g = c * hypotheses + h. out: 4 words per work-item: inliers surely below the threshold,
// points too close to the threshold to decide in float, the float sum of the sure inliers'
// |residual|, and the float sum of their bounds. Surplus work-items (g >= 2 * hypotheses) score
// the last hypothesis again and store nothing.
__kernel void fit_score(__global const float* restrict points, __global const float* restrict params,
                        __global uint* restrict out, int n, int hypotheses, float threshold) {
  const int g = get_global_id(0);
  const int gg = LS_MIN(g, 2 * hypotheses - 1);
  const int c = gg / hypotheses;
  float p[FIT_K];
  for (int k = 0; k < FIT_K; ++k) p[k] = params[gg * FIT_K + k];
  __global const float* rows = points + (size_t)(c * FIT_K) * (size_t)n;
  int sure = 0, border = 0;
  float sum = 0.0f, err = 0.0f;
  for (int i = 0; i < n; ++i) {
    const float t = rows[i];
    // The prediction in the scalar reference's order: p0 + p1 c1 + ... (fit_common::predict).
    float pred = p[0];
    float mag = fabs(t) + fabs(p[0]) + threshold;
    for (int k = 1; k < FIT_K; ++k) {
      const float term = p[k] * rows[(size_t)k * (size_t)n + i];
      pred = pred + term;
      mag = mag + fabs(term);
    }
    const float r = fabs(t - pred);
    const float b = FIT_BOUND * mag + FIT_TINY;
    // NaN-safe: a NaN residual or bound is neither surely in nor surely out, so the host
    // rescores that hypothesis in double.
    const int in = (r + b) < threshold;
    const int out_ = (r - b) >= threshold;
    sure += in;
    border += (in | out_) == 0;
    sum += in ? r : 0.0f;
    err += in ? b : 0.0f;
  }
  if (g < 2 * hypotheses) {
    out[4 * g] = (uint)sure;
    out[4 * g + 1] = (uint)border;
    out[4 * g + 2] = as_uint(sum);
    out[4 * g + 3] = as_uint(err);
  }
}
