// Ray casting: every pixel's rays are intersected analytically with the ground plane, oriented
// boxes (slab test in the box's own frame) and vertical cylinders (quadratic for the side, a
// disc for the top); the nearest hit in front of the camera wins.
//
// Speed: per frame each obstacle's bounding prism is projected into the image; a pixel tests
// only the obstacles whose projected rectangle (grown by a margin for the sub-pixel rays)
// contains it, so the cost is nearly that of the ground alone. When a bounding corner is not in
// front of the camera, the obstacle is tested everywhere. Buffers live in the View and in two
// per-frame arrays; nothing is allocated per pixel.
#include "synth/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "landsight/error.h"

namespace landsight::synth {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinT = 1e-9;  // hits closer than this along the ray are ignored

using Mat3 = std::array<double, 9>;

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

}  // namespace

std::array<double, 9> world_from_camera(const Pose& pose) {
  const double cz = std::cos(pose.yaw), sz = std::sin(pose.yaw);
  const double cy = std::cos(pose.pitch), sy = std::sin(pose.pitch);
  const double cx = std::cos(pose.roll), sx = std::sin(pose.roll);
  const Mat3 rz{cz, -sz, 0, sz, cz, 0, 0, 0, 1};
  const Mat3 ry{cy, 0, sy, 0, 1, 0, -sy, 0, cy};
  const Mat3 rx{1, 0, 0, 0, cx, -sx, 0, sx, cx};
  const Mat3 r0{1, 0, 0, 0, -1, 0, 0, 0, -1};
  return multiply(multiply(multiply(rz, ry), rx), r0);
}

// solid = -1: the ground; face: 0 top (or ground), 1 box side x = +-half_x, 2 box side
// y = +-half_y, 3 cylinder side.
struct Renderer::RawHit {
  double t = kInf;
  int solid = -1;
  int face = 0;
};

// A projected obstacle's pixel rectangle (inclusive).
struct Renderer::Bounds {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
};

Renderer::Renderer(const Scene& scene, TextureLibrary& textures, Shape shape,
                   const Intrinsics& camera)
    : shape_(shape), camera_(camera), supersample_(scene.render.supersample) {
  require(shape.width > 0 && shape.height > 0, "renderer: empty image size");
  require(camera.cx >= 0 && camera.cy >= 0 && camera.fx > 0 && camera.fy > 0,
          "renderer: the camera must be resolved (cx, cy >= 0) with fx, fy > 0");
  require(supersample_ >= 1 && supersample_ <= 4,
          "renderer: render.supersample = " + std::to_string(supersample_) + " must be in [1, 4]");
  require(scene.obstacles.size() <= 255, "renderer: at most 255 obstacles");
  require(scene.ground_texel > 0, "renderer: ground.texel must be > 0");
  ground_ = &textures.get(scene.ground_texture);
  ground_inv_texel_ = 1.0 / scene.ground_texel;
  for (const Obstacle& o : scene.obstacles) {
    require(o.texel > 0 && o.height > 0, "renderer: obstacle '" + o.name +
                                             "' needs texel > 0 and height > 0");
    Solid s;
    s.shape = o.shape;
    s.x = o.x;
    s.y = o.y;
    s.cos_yaw = std::cos(o.yaw);
    s.sin_yaw = std::sin(o.yaw);
    s.half_x = o.size_x / 2;
    s.half_y = o.size_y / 2;
    s.radius = o.radius;
    s.height = o.height;
    s.inv_texel = 1.0 / o.texel;
    solids_.push_back(s);
    tops_.push_back(&textures.get(o.top_texture));
    sides_.push_back(&textures.get(o.side_texture));
  }
}

Renderer::RawHit Renderer::nearest(const double o[3], const double d[3], const int* candidates,
                                   int count) const {
  RawHit best;
  if (d[2] < 0) best.t = -o[2] / d[2];  // the ground, z = 0
  for (int c = 0; c < count; ++c) {
    const int k = candidates[c];
    const Solid& s = solids_[static_cast<std::size_t>(k)];
    const double px = o[0] - s.x, py = o[1] - s.y;
    if (s.shape == ObstacleShape::box) {
      // Into the box frame (rotation by -yaw): the box is [-hx, hx] x [-hy, hy] x [0, h].
      const double lo[3] = {s.cos_yaw * px + s.sin_yaw * py, -s.sin_yaw * px + s.cos_yaw * py,
                            o[2]};
      const double ld[3] = {s.cos_yaw * d[0] + s.sin_yaw * d[1],
                            -s.sin_yaw * d[0] + s.cos_yaw * d[1], d[2]};
      const double lower[3] = {-s.half_x, -s.half_y, 0.0};
      const double upper[3] = {s.half_x, s.half_y, s.height};
      double t_near = -kInf, t_far = kInf;
      int axis_near = -1;
      bool miss = false;
      for (int a = 0; a < 3; ++a) {
        if (ld[a] == 0.0) {
          if (lo[a] < lower[a] || lo[a] > upper[a]) {
            miss = true;
            break;
          }
          continue;
        }
        const double inv = 1.0 / ld[a];
        double t1 = (lower[a] - lo[a]) * inv, t2 = (upper[a] - lo[a]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_near) {
          t_near = t1;
          axis_near = a;
        }
        t_far = std::min(t_far, t2);
      }
      // t_near <= 0: the camera is inside the box (not a valid scene): the box is not seen.
      if (!miss && t_near <= t_far && t_near > kMinT && t_near < best.t) {
        best.t = t_near;
        best.solid = k;
        best.face = axis_near == 2 ? 0 : axis_near + 1;
      }
    } else {
      const double r2 = s.radius * s.radius;
      // Top disc, seen from above.
      if (d[2] < 0 && o[2] > s.height) {
        const double t = (s.height - o[2]) / d[2];
        const double hx = px + t * d[0], hy = py + t * d[1];
        if (hx * hx + hy * hy <= r2 && t < best.t) {
          best.t = t;
          best.solid = k;
          best.face = 0;
        }
      }
      // Side: the entering root of |(p + t d)_xy|^2 = r^2, if its height is on the side.
      const double a = d[0] * d[0] + d[1] * d[1];
      if (a > 0) {
        const double b = px * d[0] + py * d[1];
        const double c = px * px + py * py - r2;
        const double disc = b * b - a * c;
        if (disc >= 0 && c > 0) {
          const double t = (-b - std::sqrt(disc)) / a;
          const double z = o[2] + t * d[2];
          if (t > kMinT && z >= 0 && z <= s.height && t < best.t) {
            best.t = t;
            best.solid = k;
            best.face = 3;
          }
        }
      }
    }
  }
  return best;
}

void Renderer::shade(const RawHit& hit, const double o[3], const double d[3],
                     double footprint_scale, float bgr[3]) const {
  if (!(hit.t < kInf)) {
    bgr[0] = bgr[1] = bgr[2] = 0.0f;
    return;
  }
  const double hx = o[0] + hit.t * d[0], hy = o[1] + hit.t * d[1], hz = o[2] + hit.t * d[2];
  const double dn = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const Texture* texture = ground_;
  double inv_texel = ground_inv_texel_;
  double u = hx, v = hy, cos_incidence = std::abs(d[2]) / dn;
  if (hit.solid >= 0) {
    const auto k = static_cast<std::size_t>(hit.solid);
    const Solid& s = solids_[k];
    inv_texel = s.inv_texel;
    texture = hit.face == 0 ? tops_[k] : sides_[k];
    const double px = hx - s.x, py = hy - s.y;
    if (hit.face == 1 || hit.face == 2) {
      const double lx = s.cos_yaw * px + s.sin_yaw * py, ly = -s.sin_yaw * px + s.cos_yaw * py;
      const double ldx = s.cos_yaw * d[0] + s.sin_yaw * d[1];
      const double ldy = -s.sin_yaw * d[0] + s.cos_yaw * d[1];
      if (hit.face == 1) {
        u = ly + s.half_y;
        cos_incidence = std::abs(ldx) / dn;
      } else {
        u = lx + s.half_x;
        cos_incidence = std::abs(ldy) / dn;
      }
      v = hz;
    } else if (hit.face == 3) {
      u = s.radius * std::atan2(py, px);
      v = hz;
      cos_incidence = std::abs(px * d[0] + py * d[1]) / (s.radius * dn);
    }
  }
  // Texels covered by this ray's share of the pixel: t / f on a surface facing the camera's
  // image plane, stretched by 1 / (|d| cos incidence) on a tilted one.
  const double stretch = std::max(1.0, 1.0 / std::max(dn * cos_incidence, 1e-3));
  const double footprint = hit.t * footprint_scale * stretch * inv_texel;
  texture->sample(u * inv_texel, v * inv_texel, footprint, bgr);
}

Renderer::Hit Renderer::intersect(const std::array<double, 3>& origin,
                                  const std::array<double, 3>& dir) const {
  thread_local std::vector<int> all;
  all.resize(solids_.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const RawHit raw = nearest(origin.data(), dir.data(), all.data(), static_cast<int>(all.size()));
  Hit hit;
  hit.t = raw.t;
  hit.surface = raw.solid + 1;
  if (!(raw.t < kInf)) return hit;
  const double* o = origin.data();
  const double* d = dir.data();
  const double hx = o[0] + raw.t * d[0], hy = o[1] + raw.t * d[1], hz = o[2] + raw.t * d[2];
  const double dn = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  hit.u = hx;
  hit.v = hy;
  hit.cos_incidence = std::abs(d[2]) / dn;
  if (raw.solid >= 0) {
    const Solid& s = solids_[static_cast<std::size_t>(raw.solid)];
    const double px = hx - s.x, py = hy - s.y;
    const double lx = s.cos_yaw * px + s.sin_yaw * py, ly = -s.sin_yaw * px + s.cos_yaw * py;
    const double ldx = s.cos_yaw * d[0] + s.sin_yaw * d[1];
    const double ldy = -s.sin_yaw * d[0] + s.cos_yaw * d[1];
    if (raw.face == 1) {
      hit.u = ly + s.half_y;
      hit.v = hz;
      hit.cos_incidence = std::abs(ldx) / dn;
    } else if (raw.face == 2) {
      hit.u = lx + s.half_x;
      hit.v = hz;
      hit.cos_incidence = std::abs(ldy) / dn;
    } else if (raw.face == 3) {
      hit.u = s.radius * std::atan2(py, px);
      hit.v = hz;
      hit.cos_incidence = std::abs(px * d[0] + py * d[1]) / (s.radius * dn);
    }
  }
  return hit;
}

void Renderer::render(const Pose& pose, View& out) const {
  const int w = shape_.width, h = shape_.height;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (out.bgr.width() != w || out.bgr.height() != h || out.bgr.channels() != 3) {
    out.bgr = Image(w, h, 3);
  }
  out.depth.resize(n);
  out.surface.resize(n);
  out.point.resize(n);

  const Mat3 r = world_from_camera(pose);
  const double o[3] = {pose.x, pose.y, pose.z};
  const double fx = camera_.fx, fy = camera_.fy, cx = camera_.cx, cy = camera_.cy;
  const int ss = supersample_;
  const double footprint_scale = 1.0 / (std::sqrt(fx * fy) * ss);

  // Per frame: each obstacle's pixel rectangle, from the 8 corners of its bounding prism.
  const std::size_t count = solids_.size();
  std::vector<Bounds> bounds(count);
  constexpr int kMargin = 2;  // px: sub-pixel rays reach 0.5 px beyond a pixel centre
  for (std::size_t k = 0; k < count; ++k) {
    const Solid& s = solids_[k];
    double ex, ey;  // half extents of the axis-aligned footprint
    if (s.shape == ObstacleShape::box) {
      ex = std::abs(s.cos_yaw) * s.half_x + std::abs(s.sin_yaw) * s.half_y;
      ey = std::abs(s.sin_yaw) * s.half_x + std::abs(s.cos_yaw) * s.half_y;
    } else {
      ex = ey = s.radius;
    }
    double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
    bool in_front = true;
    for (int corner = 0; corner < 8; ++corner) {
      const double p[3] = {s.x + ((corner & 1) ? ex : -ex) - o[0],
                           s.y + ((corner & 2) ? ey : -ey) - o[1],
                           ((corner & 4) ? s.height : 0.0) - o[2]};
      // Camera coordinates: R^T p.
      const double qx = r[0] * p[0] + r[3] * p[1] + r[6] * p[2];
      const double qy = r[1] * p[0] + r[4] * p[1] + r[7] * p[2];
      const double qz = r[2] * p[0] + r[5] * p[1] + r[8] * p[2];
      if (qz < 1e-6) {
        in_front = false;
        break;
      }
      const double px = fx * qx / qz + cx, py = fy * qy / qz + cy;
      x0 = std::min(x0, px);
      x1 = std::max(x1, px);
      y0 = std::min(y0, py);
      y1 = std::max(y1, py);
    }
    Bounds& b = bounds[k];
    if (!in_front) {
      b = Bounds{0, w - 1, 0, h - 1};
      continue;
    }
    // Clamp in double before converting: a far-off obstacle can project anywhere.
    auto clamp_to = [](double v, int hi) {
      return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(hi) + 1.0));
    };
    b.x0 = std::max(0, clamp_to(std::floor(x0), w) - kMargin);
    b.x1 = std::min(w - 1, clamp_to(std::ceil(x1), w) + kMargin);
    b.y0 = std::max(0, clamp_to(std::floor(y0), h) - kMargin);
    b.y1 = std::min(h - 1, clamp_to(std::ceil(y1), h) + kMargin);
  }
  std::vector<int> row_candidates(count), candidates(count);

  std::size_t obstacle_pixels = 0;
  const double inv_ss = 1.0 / ss;
  for (int py = 0; py < h; ++py) {
    int row_count = 0;
    for (std::size_t k = 0; k < count; ++k) {
      if (py >= bounds[k].y0 && py <= bounds[k].y1) row_candidates[row_count++] = static_cast<int>(k);
    }
    std::uint8_t* pixel = out.bgr.row(py);
    for (int px = 0; px < w; ++px) {
      int n_candidates = 0;
      for (int c = 0; c < row_count; ++c) {
        const Bounds& b = bounds[static_cast<std::size_t>(row_candidates[c])];
        if (px >= b.x0 && px <= b.x1) candidates[n_candidates++] = row_candidates[c];
      }
      const std::size_t i = static_cast<std::size_t>(py) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(px);
      // The centre ray: geometry. Camera direction (x, y, 1): t is the camera depth.
      const double xn = (px - cx) / fx, yn = (py - cy) / fy;
      const double d[3] = {r[0] * xn + r[1] * yn + r[2], r[3] * xn + r[4] * yn + r[5],
                           r[6] * xn + r[7] * yn + r[8]};
      const RawHit centre = nearest(o, d, candidates.data(), n_candidates);
      if (centre.t < kInf) {
        out.depth[i] = static_cast<float>(centre.t);
        out.point[i] = {static_cast<float>(o[0] + centre.t * d[0]),
                        static_cast<float>(o[1] + centre.t * d[1]),
                        static_cast<float>(o[2] + centre.t * d[2])};
      } else {
        out.depth[i] = std::numeric_limits<float>::infinity();
        const float nan = std::numeric_limits<float>::quiet_NaN();
        out.point[i] = {nan, nan, nan};
      }
      out.surface[i] = static_cast<std::uint8_t>(centre.solid + 1);
      if (centre.solid >= 0) ++obstacle_pixels;

      // Colour: ss x ss sub-rays on a regular grid, box filter.
      float sum[3] = {0, 0, 0};
      if (ss == 1) {
        shade(centre, o, d, footprint_scale, sum);
      } else {
        for (int sy = 0; sy < ss; ++sy) {
          const double yy = (py + (sy + 0.5) * inv_ss - 0.5 - cy) / fy;
          for (int sx = 0; sx < ss; ++sx) {
            const double xx = (px + (sx + 0.5) * inv_ss - 0.5 - cx) / fx;
            const double ds[3] = {r[0] * xx + r[1] * yy + r[2], r[3] * xx + r[4] * yy + r[5],
                                  r[6] * xx + r[7] * yy + r[8]};
            const RawHit sub = nearest(o, ds, candidates.data(), n_candidates);
            float c[3];
            shade(sub, o, ds, footprint_scale, c);
            sum[0] += c[0];
            sum[1] += c[1];
            sum[2] += c[2];
          }
        }
        const float scale = 1.0f / static_cast<float>(ss * ss);
        sum[0] *= scale;
        sum[1] *= scale;
        sum[2] *= scale;
      }
      for (int ch = 0; ch < 3; ++ch) {
        pixel[3 * px + ch] = static_cast<std::uint8_t>(std::clamp(sum[ch] + 0.5f, 0.0f, 255.0f));
      }
    }
  }
  out.obstacle_fraction = static_cast<double>(obstacle_pixels) / static_cast<double>(n);
}

void ground_truth_flow(const View& a, const View& b, const Pose& pb, const Intrinsics& camera,
                       double occlusion_tolerance, std::vector<float>& flow) {
  const int w = a.bgr.width(), h = a.bgr.height();
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  require(b.bgr.width() == w && b.bgr.height() == h && a.point.size() == n &&
              b.depth.size() == n,
          "ground_truth_flow: the two views must be rendered at the same size");
  require(camera.cx >= 0 && camera.cy >= 0, "ground_truth_flow: the camera must be resolved");
  require(occlusion_tolerance >= 0, "ground_truth_flow: occlusion_tolerance must be >= 0");
  flow.resize(2 * n);
  const Mat3 r = world_from_camera(pb);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int py = 0; py < h; ++py) {
    for (int px = 0; px < w; ++px) {
      const std::size_t i = static_cast<std::size_t>(py) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(px);
      float& fu = flow[2 * i];
      float& fv = flow[2 * i + 1];
      fu = fv = nan;
      const auto& p = a.point[i];
      if (!std::isfinite(p[0])) continue;
      const double dx = p[0] - pb.x, dy = p[1] - pb.y, dz = p[2] - pb.z;
      const double qx = r[0] * dx + r[3] * dy + r[6] * dz;
      const double qy = r[1] * dx + r[4] * dy + r[7] * dz;
      const double qz = r[2] * dx + r[5] * dy + r[8] * dz;
      if (!(qz > 0)) continue;
      const double bx = camera.fx * qx / qz + camera.cx, by = camera.fy * qy / qz + camera.cy;
      if (!(bx >= -0.5 && bx < w - 0.5 && by >= -0.5 && by < h - 0.5)) continue;
      const auto jx = static_cast<std::size_t>(std::floor(bx + 0.5));
      const auto jy = static_cast<std::size_t>(std::floor(by + 0.5));
      const double seen = b.depth[jy * static_cast<std::size_t>(w) + jx];
      if (qz > seen * (1.0 + occlusion_tolerance)) continue;  // hidden in b
      fu = static_cast<float>(bx - px);
      fv = static_cast<float>(by - py);
    }
  }
}

}  // namespace landsight::synth
