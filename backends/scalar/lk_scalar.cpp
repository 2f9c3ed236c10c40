// lk/scalar — the reference pyramidal Lucas-Kanade tracker (Bouguet), built to agree with
// cv::calcOpticalFlowPyrLK (its own pyramid, flags 0) as closely as a separate implementation can.
//
// Algorithm (OpenCV's, step for step, so that the two agree bit for bit where they can):
//  - Pyramids of both images (core/pyramid.h: cv::pyrDown-exact; as many levels as OpenCV keeps).
//  - Per point, coarse to fine. At each level: the window (window x window, top-left corner at
//    the point minus (window-1)/2) is sampled from the previous image with bilinear weights in
//    14-bit fixed point (rounded to nearest, the fourth weight = 2^14 minus the other three, so
//    they always sum to exactly 1), giving intensities x32 (>> 9) and Scharr derivatives
//    ([3 10 3] smoothing x central difference, x32 gain, >> 14) as int16 — the same integers
//    OpenCV computes. The gradient matrix and the mismatch vector are summed in float in the
//    exact order of OpenCV's x86 SIMD path (see gradient_sums / mismatch_sums): exact integer
//    sums were tried first and differ from OpenCV only by float rounding, but in a few badly
//    conditioned windows (2 of 15000 points) that grew into 3 px different tracks. Everything
//    after (eigenvalue, 2x2 solve, update, stopping tests) is float arithmetic in OpenCV's order,
//    so it rounds alike (the core is compiled with -ffp-contract=off).
//  - Derivatives are computed only where a window needs them (a (window+1)^2 block per point and
//    level), not over whole levels: the values are the same as OpenCV's whole-level Scharr image,
//    and 25 points touch far fewer pixels than a 640x480 level.
//  - Borders, as OpenCV: intensities outside a level are reflect-101 (OpenCV pads every level by
//    `window` px with reflect-101), derivatives outside a level are 0 (OpenCV pads the derivative
//    image with zeros); the Scharr filter itself uses reflect-101 at the level's edge.
//  - Lost (status 0), decided at the base level only, as OpenCV: (a) "the window leaves the
//    image" means the window's top-left integer corner floor(p - (window-1)/2) falls outside
//    [-window, size-1] in x or y, i.e. the window no longer overlaps the image by even one pixel
//    (points partly outside are tracked on reflected data, exactly as OpenCV does; a stricter
//    rule would disagree with OpenCV's status for points near the edge); checked for the start
//    point, at every iteration and for the final position; (b) minimum eigenvalue of the gradient
//    matrix / (window^2) < min_eigenvalue, or its determinant < FLT_EPSILON; (c) a non-finite
//    input or result. At coarser levels a failure just keeps the current estimate, which the
//    next level refines. Non-convergence (max_iterations reached) is not a loss, as in OpenCV: the
//    last estimate is returned; an update that undoes the previous one (sum of both < 0.01 px in
//    x and y) means the iteration oscillates between two positions, so it stops half-way
//    between them. For lost points `tracked` holds the last estimate (do not use it).
//  - Differences from OpenCV: max_iterations is not capped at 100; the level-0 image is always
//    treated as isolated (OpenCV reads real pixels around a sub-matrix input that has a window's
//    margin, we reflect); the final-position test (the window of the result must still overlap
//    the image), which OpenCV applies only when its error output is requested, always applies.
//  - Borders at coarse levels: levels 1.. carry a reflect-101 margin (win + 1 px), so patches
//    are read in place; at the base level (the caller's view, not copied) a window that touches
//    the edge is copied into a small reflect-101 patch.
//  Measured agreement with OpenCV 4.6 (x86, tests/test_lk_opencv.cpp: ris-downward frames 1, 2
//  and 5 apart, ~15000 goodFeaturesToTrack + FAST points, window 21 / 3 levels, plus windows 7,
//  9, 15, 31, 0..4 levels, 640x480): identical status on every point and bit-identical
//  positions (max deviation 0). The test asserts status >= 99.5%, median <= 1e-4 px,
//  max < 0.02 px, leaving room for an OpenCV built with another SIMD summation order (NEON).
//
// Structure: this file holds the CPU driver shared by every CPU backend (simd/lk_driver.h: the
// per-point loop above, patches, pyramids) and the scalar kernels (template, gradient sums,
// mismatch sums, pyrDown). The SIMD backends (simd/lk_x86.h for sse41/avx2, lk_neon.cpp)
// replace only the kernels, with bit-identical results.
//
// Allocation: configure() sizes every buffer (pyramids, patches, kernel workspace) from the
// shape, window and levels; run() allocates nothing.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/backend_factories.h"
#include "core/pyramid.h"
#include "landsight/error.h"
#include "simd/lk_driver.h"

namespace landsight {
namespace lk_driver {
namespace {

constexpr int kWeightBits = 14;          // bilinear weights in 1/2^14
constexpr float kSumScale = 1.0f / (1 << 20);  // 2^-20: undoes the x32 x32 of value and gradient

struct Weights {
  int w00, w01, w10, w11;
};

// 14-bit bilinear weights for fractional offsets (a, b) in [0, 1); the float expressions and the
// round-to-nearest-even are those of OpenCV, so both pick the same integers.
Weights bilinear_weights(float a, float b) {
  const float one = static_cast<float>(1 << kWeightBits);
  Weights w{};
  w.w00 = static_cast<int>(std::lrint((1.0f - a) * (1.0f - b) * one));
  w.w01 = static_cast<int>(std::lrint(a * (1.0f - b) * one));
  w.w10 = static_cast<int>(std::lrint((1.0f - a) * b * one));
  w.w11 = (1 << kWeightBits) - w.w00 - w.w01 - w.w10;
  return w;
}

// Bilinear weights as int16 (all <= 2^14), so that every product below is an int16 x int16 ->
// int32 widening multiply, which compilers vectorise well on every SIMD ISA (SSE2 pmullw/pmulhw,
// NEON vmull); the integer results are exactly those of the int arithmetic.
Weights16 narrow(Weights w) {
  return {static_cast<std::int16_t>(w.w00), static_cast<std::int16_t>(w.w01),
          static_cast<std::int16_t>(w.w10), static_cast<std::int16_t>(w.w11)};
}

// A square block of a level: rows `stride` bytes apart.
struct Patch {
  const std::uint8_t* data;
  std::ptrdiff_t stride;
};

// ---------------------------------------------------------------------------------------------
// The scalar kernels.

// One row of the template: bilinear value (x32) and gradients at the window's sub-pixel offset.
// Separate function with restrict-qualified pointers, so that the compiler may vectorise it.
void template_row(const std::uint8_t* __restrict s0, const std::uint8_t* __restrict s1,
                  const std::int16_t* __restrict gx0, const std::int16_t* __restrict gx1,
                  const std::int16_t* __restrict gy0, const std::int16_t* __restrict gy1,
                  std::int16_t* __restrict iv, std::int16_t* __restrict dx,
                  std::int16_t* __restrict dy, int n, Weights16 w) {
  const std::int16_t w00 = w.w00, w01 = w.w01, w10 = w.w10, w11 = w.w11;
  for (int x = 0; x < n; ++x) {
    const std::int16_t a = s0[x], b = s0[x + 1], c = s1[x], d = s1[x + 1];
    iv[x] = static_cast<std::int16_t>((a * w00 + b * w01 + c * w10 + d * w11 +
                                       (1 << (kWeightBits - 6))) >>
                                      (kWeightBits - 5));
  }
  for (int x = 0; x < n; ++x)
    dx[x] = static_cast<std::int16_t>((gx0[x] * w00 + gx0[x + 1] * w01 + gx1[x] * w10 +
                                       gx1[x + 1] * w11 + (1 << (kWeightBits - 1))) >>
                                      kWeightBits);
  for (int x = 0; x < n; ++x)
    dy[x] = static_cast<std::int16_t>((gy0[x] * w00 + gy0[x + 1] * w01 + gy1[x] * w10 +
                                       gy1[x + 1] * w11 + (1 << (kWeightBits - 1))) >>
                                      kWeightBits);
}

// One row of (next image, bilinear, x32) minus the template; |d| <= 255 * 32, so int16.
void diff_row(const std::uint8_t* __restrict s0, const std::uint8_t* __restrict s1,
              const std::int16_t* __restrict iv, std::int16_t* __restrict d, int n, Weights16 w) {
  const std::int16_t w00 = w.w00, w01 = w.w01, w10 = w.w10, w11 = w.w11;
  for (int x = 0; x < n; ++x) {
    const std::int16_t a = s0[x], b = s0[x + 1], c = s1[x], e = s1[x + 1];
    d[x] = static_cast<std::int16_t>(
        ((a * w00 + b * w01 + c * w10 + e * w11 + (1 << (kWeightBits - 6))) >> (kWeightBits - 5)) -
        iv[x]);
  }
}

// Adds the mismatch products of one row to OpenCV-ordered float lanes (see mismatch_sums).
void mismatch_row(const std::int16_t* __restrict d, const std::int16_t* __restrict dx,
                  const std::int16_t* __restrict dy, int n, float* __restrict px,
                  float* __restrict py, float& tx, float& ty) {
  const int n8 = n & ~7;
  for (int x0 = 0; x0 < n8; x0 += 8) {
    std::int32_t qx[4], qy[4];
    for (int k = 0; k < 4; ++k) {
      qx[k] = d[x0 + k] * dx[x0 + k] + d[x0 + k + 4] * dx[x0 + k + 4];
      qy[k] = d[x0 + k] * dy[x0 + k] + d[x0 + k + 4] * dy[x0 + k + 4];
    }
    for (int k = 0; k < 4; ++k) {
      px[k] = px[k] + static_cast<float>(qx[k]);
      py[k] = py[k] + static_cast<float>(qy[k]);
    }
  }
  for (int x = n8; x < n; ++x) {
    tx += static_cast<float>(d[x] * dx[x]);
    ty += static_cast<float>(d[x] * dy[x]);
  }
}

// The scalar workspace: int16 arrays, one after the other.
struct ScalarWorkspace {
  std::int16_t* grad_x;   // (win+1)^2 Scharr derivatives
  std::int16_t* grad_y;
  std::int16_t* v_smooth;  // win+3: one row of the separable Scharr filter
  std::int16_t* v_diff;
  std::int16_t* i_win;    // win^2 template: value x32, gradients
  std::int16_t* ix_win;
  std::int16_t* iy_win;
  std::int16_t* diff;     // win^2 next minus template, x32
};

std::size_t scalar_workspace_values(int win) {
  const std::size_t n1 = static_cast<std::size_t>(win) + 1, n3 = n1 + 2;
  const std::size_t area = static_cast<std::size_t>(win) * win;
  return 2 * n1 * n1 + 2 * n3 + 4 * area;
}

std::size_t scalar_workspace_bytes(int win) {
  return scalar_workspace_values(win) * sizeof(std::int16_t);
}

ScalarWorkspace carve(void* ws, int win) {
  const std::size_t n1 = static_cast<std::size_t>(win) + 1, n3 = n1 + 2;
  const std::size_t area = static_cast<std::size_t>(win) * win;
  std::int16_t* p = static_cast<std::int16_t*>(ws);
  ScalarWorkspace s{};
  s.grad_x = p, p += n1 * n1;
  s.grad_y = p, p += n1 * n1;
  s.v_smooth = p, p += n3;
  s.v_diff = p, p += n3;
  s.i_win = p, p += area;
  s.ix_win = p, p += area;
  s.iy_win = p, p += area;
  s.diff = p;
  return s;
}

// Scharr derivatives at the (win+1)^2 integer positions of the window, zero outside the level.
// `p` is the previous image's (win+3)^2 block from one pixel up and left.
void gradient_block(const Patch& p, int win, GradientBounds valid, const ScalarWorkspace& s) {
  const int n1 = win + 1, n3 = win + 3;
  std::fill(s.grad_x, s.grad_x + n1 * n1, std::int16_t{0});
  std::fill(s.grad_y, s.grad_y + n1 * n1, std::int16_t{0});
  std::int16_t* vs = s.v_smooth;
  std::int16_t* vd = s.v_diff;
  for (int v = valid.v0; v < valid.v1; ++v) {
    // The Scharr kernel is separable: [3 10 3] across x central difference, and transposed.
    const std::uint8_t* r0 = p.data + static_cast<std::ptrdiff_t>(v) * p.stride;
    const std::uint8_t* r1 = r0 + p.stride;
    const std::uint8_t* r2 = r1 + p.stride;
    for (int c = 0; c < n3; ++c) {
      vs[c] = static_cast<std::int16_t>(3 * (r0[c] + r2[c]) + 10 * r1[c]);
      vd[c] = static_cast<std::int16_t>(r2[c] - r0[c]);
    }
    std::int16_t* gx = s.grad_x + static_cast<std::ptrdiff_t>(v) * n1;
    std::int16_t* gy = s.grad_y + static_cast<std::ptrdiff_t>(v) * n1;
    for (int u = valid.u0; u < valid.u1; ++u) {
      gx[u] = static_cast<std::int16_t>(vs[u + 2] - vs[u]);
      gy[u] = static_cast<std::int16_t>(3 * (vd[u] + vd[u + 2]) + 10 * vd[u + 1]);
    }
  }
}

// Why float sums in this odd order: OpenCV accumulates the gradient matrix and the mismatch
// vector in float, with its 128-bit SIMD path (x86) over the first 8*floor(win/8) columns of
// each row and a scalar loop over the rest. The products themselves are exact integers, but
// float additions round, and in badly conditioned windows the rounding differences grow into
// visibly different tracks. Summing in the same order makes the two bit-identical wherever the
// integer inputs agree. The order is fixed here, so the result is the same on every platform.
//
// Gradient matrix: lane k of four float accumulators takes the columns x = k (mod 4) of the
// SIMD part, row after row; the tail columns go to one float per entry, row-major; at the end
// tail + ((l0 + l2) + (l1 + l3)). Every product (|g| <= 4080, so |g*g| < 2^24) is exact in float.
void gradient_sums(const ScalarWorkspace& s, int win, float* sums) {
  const int w8 = win & ~7;
  float l11[4] = {0, 0, 0, 0}, l12[4] = {0, 0, 0, 0}, l22[4] = {0, 0, 0, 0};
  float t11 = 0, t12 = 0, t22 = 0;
  for (int y = 0; y < win; ++y) {
    const std::int16_t* dx = s.ix_win + static_cast<std::size_t>(y) * win;
    const std::int16_t* dy = s.iy_win + static_cast<std::size_t>(y) * win;
    for (int x0 = 0; x0 < w8; x0 += 4)
      for (int k = 0; k < 4; ++k) {
        const float fx = dx[x0 + k], fy = dy[x0 + k];
        l22[k] = l22[k] + fy * fy;
        l12[k] = l12[k] + fx * fy;
        l11[k] = l11[k] + fx * fx;
      }
    for (int x = w8; x < win; ++x) {
      t11 += static_cast<float>(dx[x] * dx[x]);
      t12 += static_cast<float>(dx[x] * dy[x]);
      t22 += static_cast<float>(dy[x] * dy[x]);
    }
  }
  sums[0] = t11 + ((l11[0] + l11[2]) + (l11[1] + l11[3]));
  sums[1] = t12 + ((l12[0] + l12[2]) + (l12[1] + l12[3]));
  sums[2] = t22 + ((l22[0] + l22[2]) + (l22[1] + l22[3]));
}

// Mismatch vector: per 8 columns of the SIMD part, eight float lanes each take an exact int32
// sum of two products (column pair k = columns k and k+4, times the x or the y gradient), row
// after row; tail columns go to one float each, row-major; at the end the x sum is
// tail + ((pair0 + pair2) + (pair1 + pair3)), the same for y. Pair sums (|diff| <= 8160,
// |g| <= 4080) fit int32 easily.
void mismatch_sums(const ScalarWorkspace& s, int win, float* b) {
  float px[4] = {0, 0, 0, 0}, py[4] = {0, 0, 0, 0};  // column pair k = (c, c+4), c = k
  float tx = 0, ty = 0;
  for (int y = 0; y < win; ++y) {
    const std::int16_t* dx = s.ix_win + static_cast<std::size_t>(y) * win;
    const std::int16_t* dy = s.iy_win + static_cast<std::size_t>(y) * win;
    const std::int16_t* d = s.diff + static_cast<std::size_t>(y) * win;
    mismatch_row(d, dx, dy, win, px, py, tx, ty);
  }
  // OpenCV's lanes: qb0 holds pairs 0 and 1, qb1 pairs 2 and 3; it adds qb0 + qb1 first.
  b[0] = tx + ((px[0] + px[2]) + (px[1] + px[3]));
  b[1] = ty + ((py[0] + py[2]) + (py[1] + py[3]));
}

void scalar_prepare(const std::uint8_t* ip, std::ptrdiff_t istride, int win, GradientBounds valid,
                    Weights16 w, void* ws, float* sums) {
  const ScalarWorkspace s = carve(ws, win);
  const std::size_t n1 = static_cast<std::size_t>(win) + 1;
  gradient_block({ip, istride}, win, valid, s);
  for (int y = 0; y < win; ++y) {
    const std::uint8_t* s0 = ip + static_cast<std::ptrdiff_t>(y + 1) * istride + 1;
    const std::uint8_t* s1 = s0 + istride;
    const std::int16_t* gx0 = s.grad_x + static_cast<std::size_t>(y) * n1;
    const std::int16_t* gy0 = s.grad_y + static_cast<std::size_t>(y) * n1;
    const std::int16_t* gx1 = gx0 + n1;
    const std::int16_t* gy1 = gy0 + n1;
    std::int16_t* iv = s.i_win + static_cast<std::size_t>(y) * win;
    std::int16_t* dx = s.ix_win + static_cast<std::size_t>(y) * win;
    std::int16_t* dy = s.iy_win + static_cast<std::size_t>(y) * win;
    template_row(s0, s1, gx0, gx1, gy0, gy1, iv, dx, dy, win, w);
  }
  gradient_sums(s, win, sums);
}

void scalar_mismatch(const std::uint8_t* jp, std::ptrdiff_t jstride, int win, Weights16 w,
                     void* ws, float* b) {
  const ScalarWorkspace s = carve(ws, win);
  for (int y = 0; y < win; ++y) {
    const std::uint8_t* s0 = jp + static_cast<std::ptrdiff_t>(y) * jstride;
    const std::uint8_t* s1 = s0 + jstride;
    diff_row(s0, s1, s.i_win + static_cast<std::size_t>(y) * win,
             s.diff + static_cast<std::size_t>(y) * win, win, w);
  }
  mismatch_sums(s, win, b);
}

constexpr LkKernels kScalarKernels = {"scalar",          0, &scalar_workspace_bytes,
                                      &scalar_prepare,   &scalar_mismatch, &pyr_down_scalar};

// ---------------------------------------------------------------------------------------------
// The driver.

std::string shape_text(Shape s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

class CpuLkStage final : public LkStage {
 public:
  explicit CpuLkStage(const LkKernels* kernels)
      : k_(*kernels), tag_(std::string("lk/") + kernels->name) {}

  std::string name() const override { return tag_; }

  void configure(Shape shape, const LkParams& params) override {
    configured_ = false;
    params.validate();
    require(shape.width >= 1 && shape.height >= 1,
            tag_ + ": image shape " + shape_text(shape) + " is empty");
    require(k_.read_slack >= 0 && k_.read_slack <= kPyramidSlack,
            tag_ + ": kernel read slack " + std::to_string(k_.read_slack) + " exceeds the pyramid's");
    shape_ = shape;
    params_ = params;
    win_ = params.window;
    // Levels 1.. carry a reflect-101 margin as wide as any patch read can reach (window top-left
    // >= -win, plus one pixel for the Scharr filter), so at coarse levels, where nearly every
    // window touches the edge, patches are read in place.
    prev_pyr_.configure(shape, params.levels, win_, win_ + 1, k_.pyr_down);
    next_pyr_.configure(shape, params.levels, win_, win_ + 1, k_.pyr_down);
    levels_ = prev_pyr_.levels();
    const std::size_t n1 = static_cast<std::size_t>(win_) + 1, n3 = static_cast<std::size_t>(win_) + 3;
    const std::size_t slack = static_cast<std::size_t>(k_.read_slack);
    i_patch_.assign(n3 * n3 + slack, 0);
    j_patch_.assign(n1 * n1 + slack, 0);
    col_index_.assign(n3, 0);
    ws_storage_.assign(k_.workspace_bytes(win_) + 64, 0);
    const auto addr = reinterpret_cast<std::uintptr_t>(ws_storage_.data());
    ws_ = ws_storage_.data() + ((64 - addr % 64) % 64);
    configured_ = true;
  }

  void run(const GreyView& prev, const GreyView& next, std::span<const Point2f> points,
           std::span<Point2f> tracked, std::span<std::uint8_t> status) override {
    // Checks throw, but build their messages only on failure: run() allocates nothing.
    if (!configured_) throw Error(tag_ + ": run() before configure()");
    check_image(prev, "prev");
    check_image(next, "next");
    if (points.size() > static_cast<std::size_t>(params_.max_points))
      throw Error(tag_ + ": " + std::to_string(points.size()) + " points exceed max_points = " +
                  std::to_string(params_.max_points));
    if (tracked.size() != points.size())
      throw Error(tag_ + ": tracked has " + std::to_string(tracked.size()) +
                  " elements, expected " + std::to_string(points.size()));
    if (status.size() != points.size())
      throw Error(tag_ + ": status has " + std::to_string(status.size()) +
                  " elements, expected " + std::to_string(points.size()));
    if (points.empty()) return;
    prev_pyr_.build(prev);
    next_pyr_.build(next);
    for (std::size_t i = 0; i < points.size(); ++i) {
      bool ok = true;
      tracked[i] = track(points[i], ok);
      status[i] = ok ? 1 : 0;
    }
  }

 private:
  void check_image(const GreyView& img, const char* which) const {
    if (img.empty() || img.channels != 1 || img.stride < img.width)
      require_grey(img, (tag_ + ": " + which).c_str());  // throws the reason
    if (!(img.shape() == shape_))
      throw Error(tag_ + ": " + which + " image " + shape_text(img.shape()) +
                  " differs from the configured " + shape_text(shape_));
  }

  // A (n x n) block of `img` with top-left (x0, y0): a pointer into the level when it lies
  // inside or the level is padded, else a reflect-101 copy in `scratch` (the border OpenCV pads
  // its levels with). Only the caller's base image is not padded; a block of it is read in
  // place only when the kernels' read slack after its last pixel is still inside the image.
  Patch fetch(const GreyView& img, bool padded, int x0, int y0, int n, std::uint8_t* scratch) {
    if (padded) return {img.row(y0) + x0, img.stride};
    if (x0 >= 0 && y0 >= 0 && x0 + n <= img.width && y0 + n <= img.height &&
        static_cast<std::ptrdiff_t>(y0 + n - 1) * img.stride + (x0 + n - 1) + k_.read_slack <=
            static_cast<std::ptrdiff_t>(img.height - 1) * img.stride + (img.width - 1))
      return {img.row(y0) + x0, img.stride};
    for (int i = 0; i < n; ++i) col_index_[static_cast<std::size_t>(i)] = reflect101(x0 + i, img.width);
    for (int r = 0; r < n; ++r) {
      const std::uint8_t* src = img.row(reflect101(y0 + r, img.height));
      std::uint8_t* dst = scratch + static_cast<std::ptrdiff_t>(r) * n;
      for (int i = 0; i < n; ++i) dst[i] = src[col_index_[static_cast<std::size_t>(i)]];
    }
    return {scratch, n};
  }

  Point2f track(Point2f pt, bool& ok) {
    const int win = win_;
    const float half = static_cast<float>(win - 1) * 0.5f;
    const float min_eig = static_cast<float>(params_.min_eigenvalue);
    const double eps2 = params_.epsilon * params_.epsilon;
    const int n1 = win + 1;
    Point2f out{};
    if (!std::isfinite(pt.x) || !std::isfinite(pt.y)) {
      ok = false;
      return pt;
    }
    for (int level = levels_; level >= 0; --level) {
      const GreyView& I = prev_pyr_.level(level);
      const GreyView& J = next_pyr_.level(level);
      const float scale = static_cast<float>(1.0 / (1 << level));
      const Point2f p{pt.x * scale, pt.y * scale};
      const Point2f guess = level == levels_ ? p : Point2f{out.x * 2.0f, out.y * 2.0f};
      out = guess;

      const Point2f tl{p.x - half, p.y - half};
      const float fx = std::floor(tl.x), fy = std::floor(tl.y);
      // Compared in float first, so that a huge coordinate never reaches an int conversion.
      if (!(fx >= static_cast<float>(-win) && fx < static_cast<float>(I.width) &&
            fy >= static_cast<float>(-win) && fy < static_cast<float>(I.height))) {
        if (level == 0) ok = false;
        continue;
      }
      const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
      Weights w = bilinear_weights(tl.x - fx, tl.y - fy);

      // The template: intensities and gradients of the previous image on the window.
      const Patch ip = fetch(I, level > 0, ix - 1, iy - 1, win + 3, i_patch_.data());
      const GradientBounds valid{std::max(0, -ix), std::min(n1, I.width - ix), std::max(0, -iy),
                                 std::min(n1, I.height - iy)};
      float sums[3];
      k_.prepare(ip.data, ip.stride, win, valid, narrow(w), ws_, sums);
      const float A11 = sums[0] * kSumScale;
      const float A12 = sums[1] * kSumScale;
      const float A22 = sums[2] * kSumScale;
      float det = A11 * A22 - A12 * A12;
      // Smallest eigenvalue of [A11 A12; A12 A22], per window pixel (OpenCV's normalisation).
      const float eig = (A22 + A11 - std::sqrt((A11 - A22) * (A11 - A22) + 4.0f * A12 * A12)) /
                        static_cast<float>(2 * win * win);
      if (eig < min_eig || det < FLT_EPSILON) {
        if (level == 0) ok = false;
        continue;
      }
      det = 1.0f / det;

      Point2f pos{guess.x - half, guess.y - half};  // window top-left in the next image
      Point2f prev_delta{};
      for (int it = 0; it < params_.max_iterations; ++it) {
        const float gx = std::floor(pos.x), gy = std::floor(pos.y);
        if (!(gx >= static_cast<float>(-win) && gx < static_cast<float>(J.width) &&
              gy >= static_cast<float>(-win) && gy < static_cast<float>(J.height))) {
          if (level == 0) ok = false;
          break;
        }
        const int jx = static_cast<int>(gx), jy = static_cast<int>(gy);
        w = bilinear_weights(pos.x - gx, pos.y - gy);
        const Patch jp = fetch(J, level > 0, jx, jy, win + 1, j_patch_.data());
        float m[2];
        k_.mismatch(jp.data, jp.stride, win, narrow(w), ws_, m);
        const float B1 = m[0] * kSumScale;
        const float B2 = m[1] * kSumScale;
        const Point2f delta{(A12 * B2 - A22 * B1) * det, (A12 * B1 - A11 * B2) * det};
        pos.x += delta.x;
        pos.y += delta.y;
        out = {pos.x + half, pos.y + half};
        if (static_cast<double>(delta.x) * delta.x + static_cast<double>(delta.y) * delta.y <= eps2)
          break;
        if (it > 0 && std::abs(delta.x + prev_delta.x) < 0.01 &&
            std::abs(delta.y + prev_delta.y) < 0.01) {
          out.x -= delta.x * 0.5f;
          out.y -= delta.y * 0.5f;
          break;
        }
        prev_delta = delta;
      }
    }
    // The final position must still have its window on the image: OpenCV applies the same test
    // to the result when it computes its error output (as most callers request).
    if (ok) {
      const float fx = std::floor(out.x - half), fy = std::floor(out.y - half);
      if (!(fx >= static_cast<float>(-win) && fx < static_cast<float>(shape_.width) &&
            fy >= static_cast<float>(-win) && fy < static_cast<float>(shape_.height)))
        ok = false;
    }
    return out;
  }

  const LkKernels k_;
  const std::string tag_;  // "lk/<backend>"
  bool configured_ = false;
  Shape shape_{};
  LkParams params_{};
  int win_ = 0;
  int levels_ = 0;  // levels above the base actually used (may be fewer than params_.levels)
  Pyramid prev_pyr_, next_pyr_;
  std::vector<std::uint8_t> i_patch_;   // (win+3)^2 (+ slack): previous image around the window
  std::vector<std::uint8_t> j_patch_;   // (win+1)^2 (+ slack): next image under the window
  std::vector<int> col_index_;          // reflected column indices for a patch
  std::vector<std::uint8_t> ws_storage_;  // the kernels' workspace (+ alignment)
  void* ws_ = nullptr;                    // 64-byte aligned inside ws_storage_
};

}  // namespace

const LkKernels* scalar_kernels() { return &kScalarKernels; }

std::unique_ptr<LkStage> make_cpu_lk_stage(const LkKernels* kernels) {
  return std::make_unique<CpuLkStage>(kernels);
}

}  // namespace lk_driver

namespace scalar {
std::unique_ptr<LkStage> make_lk_stage() {
  return lk_driver::make_cpu_lk_stage(lk_driver::scalar_kernels());
}
}  // namespace scalar

}  // namespace landsight
