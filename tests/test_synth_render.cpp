// The renderer's geometry against known answers: ray hits, the camera convention, ground-truth
// flow of pure translation and descent (analytic), warp consistency of the ground truth over
// obstacles (with occlusions), and obstacle masks of known size.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "synth/render.h"
#include "synth/scene.h"
#include "synth/texture.h"

namespace landsight::synth {
namespace {

TextureLibrary& procedural_textures() {
  static TextureLibrary library = [] {
    TextureSearch search;
    search.folders = {};
    search.procedural_only = true;
    return TextureLibrary(search);
  }();
  return library;
}

Scene test_scene(Shape image = {320, 240}) {
  Scene s;
  s.name = "test";
  s.environment = "outdoor";
  s.image = image;
  s.camera = Intrinsics{};
  s.camera.fx *= image.width / 320.0;
  s.camera.fy *= image.width / 320.0;
  s.ground_texture = "gravel";
  s.ground_texel = 0.03;
  s.flight.segments = {FlightSegment{SegmentKind::hover, 0, 0, 0, 1.0, 1.0}};
  s.render.supersample = 1;
  return s;
}

Obstacle box(double x, double y, double sx, double sy, double h, double yaw = 0) {
  Obstacle o;
  o.shape = ObstacleShape::box;
  o.x = x;
  o.y = y;
  o.size_x = sx;
  o.size_y = sy;
  o.height = h;
  o.yaw = yaw;
  o.top_texture = "wood";
  o.side_texture = "brick";
  o.texel = 0.02;
  return o;
}

Obstacle cylinder(double x, double y, double r, double h) {
  Obstacle o;
  o.shape = ObstacleShape::cylinder;
  o.x = x;
  o.y = y;
  o.radius = r;
  o.height = h;
  o.top_texture = "leaves";
  o.side_texture = "bark";
  o.texel = 0.02;
  return o;
}

Intrinsics resolved(const Scene& s) { return s.camera.resolved(s.image.width, s.image.height); }

Pose level(double x, double y, double z, double yaw = 0) {
  Pose p;
  p.x = x;
  p.y = y;
  p.z = z;
  p.yaw = yaw;
  return p;
}

cv::Mat grey_of(const View& v) {
  const cv::Mat bgr(v.bgr.height(), v.bgr.width(), CV_8UC3, const_cast<std::uint8_t*>(v.bgr.data()));
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

double bilinear(const cv::Mat& grey, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0, ay = y - y0;
  auto at = [&](int xx, int yy) {
    xx = std::clamp(xx, 0, grey.cols - 1);
    yy = std::clamp(yy, 0, grey.rows - 1);
    return static_cast<double>(grey.at<std::uint8_t>(yy, xx));
  };
  return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
         ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1));
}

TEST(SynthRender, CameraConvention) {
  // Level: camera x = world east, camera y = world south, optical axis = down.
  const auto r = world_from_camera(level(0, 0, 5));
  const std::array<double, 9> expected{1, 0, 0, 0, -1, 0, 0, 0, -1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r[static_cast<std::size_t>(i)], expected[static_cast<std::size_t>(i)], 1e-15) << i;
  // Heading 90 deg: camera x = world north, camera y = world east.
  const auto q = world_from_camera(level(0, 0, 5, std::numbers::pi / 2));
  EXPECT_NEAR(q[0], 0, 1e-15);  // column 0 = camera x in world
  EXPECT_NEAR(q[3], 1, 1e-15);
  EXPECT_NEAR(q[1], 1, 1e-15);  // column 1 = camera y in world
  EXPECT_NEAR(q[4], 0, 1e-15);
  // Roll rotates the body about world x: the optical axis R (0, 0, 1) = (0, sin roll, -cos roll).
  Pose p = level(0, 0, 5);
  p.roll = 0.1;
  const auto t = world_from_camera(p);
  EXPECT_NEAR(t[2], 0, 1e-15);
  EXPECT_NEAR(t[5], std::sin(0.1), 1e-15);
  EXPECT_NEAR(t[8], -std::cos(0.1), 1e-15);
}

TEST(SynthRender, RayHitsAreAnalytic) {
  Scene s = test_scene();
  s.obstacles = {box(0, 0, 2.0, 1.2, 1.5), cylinder(10, 0, 1.0, 3.0)};
  Renderer r(s, procedural_textures(), s.image, resolved(s));
  // Straight down onto the box top from 10 m: t = 8.5 with a unit direction.
  Renderer::Hit h = r.intersect({0.2, 0.1, 10}, {0, 0, -1});
  EXPECT_NEAR(h.t, 8.5, 1e-12);
  EXPECT_EQ(h.surface, 1);
  EXPECT_NEAR(h.u, 0.2, 1e-12);  // top: world x, y (m)
  EXPECT_NEAR(h.v, 0.1, 1e-12);
  EXPECT_NEAR(h.cos_incidence, 1.0, 1e-12);
  // Horizontally onto the box's west face (x = -1) at height 1: t = 4 for |dir| = 1, 2 for 2.
  h = r.intersect({-5, 0.3, 1.0}, {2, 0, 0});
  EXPECT_NEAR(h.t, 2.0, 1e-12);
  EXPECT_EQ(h.surface, 1);
  EXPECT_NEAR(h.u, 0.3 + 0.6, 1e-12);  // along the side from its end
  EXPECT_NEAR(h.v, 1.0, 1e-12);        // height
  EXPECT_NEAR(h.cos_incidence, 1.0, 1e-12);
  // Onto the cylinder's side from the west along y = 0: enters at x = 9.
  h = r.intersect({5, 0, 2.0}, {1, 0, 0});
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_EQ(h.surface, 2);
  EXPECT_NEAR(h.v, 2.0, 1e-12);
  EXPECT_NEAR(std::abs(h.u), std::numbers::pi * 1.0, 1e-9);  // arc length at angle pi
  // A 45-degree ray onto the ground: t = height / sin, cos incidence = 1 / sqrt 2.
  h = r.intersect({-20, 0, 4}, {1, 0, -1});
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_EQ(h.surface, 0);
  EXPECT_NEAR(h.u, -16.0, 1e-12);
  EXPECT_NEAR(h.cos_incidence, std::sqrt(0.5), 1e-12);
  // Above the cylinder, inside its radius: the top disc at z = 3.
  h = r.intersect({10.5, 0.2, 7}, {0.01, 0, -1});
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_EQ(h.surface, 2);
  // Grazing the box's top corner region but passing beside it: ground.
  h = r.intersect({3, 3, 5}, {0, 0, -1});
  EXPECT_NEAR(h.t, 5.0, 1e-12);
  EXPECT_EQ(h.surface, 0);
  // Upwards: nothing.
  h = r.intersect({3, 3, 5}, {0, 0, 1});
  EXPECT_TRUE(std::isinf(h.t));
  EXPECT_EQ(h.surface, 0);
}

TEST(SynthRender, PureTranslationGivesAConstantField) {
  const Scene s = test_scene();
  const Intrinsics cam = resolved(s);
  Renderer r(s, procedural_textures(), s.image, cam);
  const double h = 5.0, dt = 1.0 / 30, vx = 2.0, vy = -1.0;  // m/s east, south
  struct Case {
    double yaw;
    double u, v;  // expected flow, px
  };
  // Level at heading 0: u = -vx dt fx / h (camera x = east), v = +vy dt fy / h (camera y =
  // south: moving north, the ground moves down the image).
  // Heading 90 deg: camera x = north, camera y = east: u = -vy dt fx / h, v = -vx dt fy / h.
  const Case cases[] = {{0.0, -vx * dt * cam.fx / h, vy * dt * cam.fy / h},
                        {std::numbers::pi / 2, -vy * dt * cam.fx / h, -vx * dt * cam.fy / h}};
  View a, b;
  std::vector<float> flow;
  for (const Case& c : cases) {
    const Pose pa = level(1.0, -0.5, h, c.yaw), pb = level(1.0 + vx * dt, -0.5 + vy * dt, h, c.yaw);
    r.render(pa, a);
    r.render(pb, b);
    ground_truth_flow(a, b, pb, cam, 0.01, flow);
    double worst = 0;
    int known = 0, unknown_inside = 0, known_outside = 0;
    for (int py = 0; py < s.image.height; ++py) {
      for (int px = 0; px < s.image.width; ++px) {
        const std::size_t i = static_cast<std::size_t>(py * s.image.width + px);
        const double tx = px + c.u, ty = py + c.v;
        const bool inside = tx >= -0.5 && tx < s.image.width - 0.5 && ty >= -0.5 &&
                            ty < s.image.height - 0.5;
        if (std::isnan(flow[2 * i])) {
          unknown_inside += inside;
          continue;
        }
        known_outside += !inside;
        ++known;
        worst = std::max({worst, std::abs(flow[2 * i] - c.u), std::abs(flow[2 * i + 1] - c.v)});
      }
    }
    std::printf("[ synth ] translation at yaw %.0f deg: flow (%.4f, %.4f) px, %d known, worst "
                "deviation %.2e px\n",
                c.yaw * 180 / std::numbers::pi, c.u, c.v, known, worst);
    EXPECT_LT(worst, 1e-4);
    EXPECT_EQ(unknown_inside, 0);  // flat ground: nothing is occluded
    EXPECT_EQ(known_outside, 0);   // what leaves the image is unknown
    EXPECT_GT(known, s.image.width * s.image.height * 9 / 10);
  }
}

TEST(SynthRender, PureDescentIsRadialWithTheAnalyticDivergence) {
  const Scene s = test_scene();
  const Intrinsics cam = resolved(s);
  Renderer r(s, procedural_textures(), s.image, cam);
  const double h0 = 5.0, vz = -1.0, dt = 1.0 / 30;  // descending at 1 m/s
  const double h1 = h0 + vz * dt;
  View a, b;
  std::vector<float> flow;
  r.render(level(0.3, 0.2, h0), a);
  r.render(level(0.3, 0.2, h1), b);
  ground_truth_flow(a, b, level(0.3, 0.2, h1), cam, 0.01, flow);
  // A ground point at normalised x is seen at x h0 / h1: flow = (px - cx) k, k = h0 / h1 - 1
  // = -vz dt / h1, the divergence per frame (to first order -vz dt / h0).
  const double k = -vz * dt / h1;
  double worst = 0, num = 0, den = 0, cross = 0;
  for (int py = 0; py < s.image.height; ++py) {
    for (int px = 0; px < s.image.width; ++px) {
      const std::size_t i = static_cast<std::size_t>(py * s.image.width + px);
      const double dx = px - cam.cx, dy = py - cam.cy;
      const double u = flow[2 * i], v = flow[2 * i + 1];
      if (std::isnan(u)) {
        // Only where the zoomed position leaves the image.
        EXPECT_TRUE(std::abs(dx * (1 + k)) > cam.cx + 0.5 - 1e-6 ||
                    std::abs(dy * (1 + k)) > cam.cy + 0.5 - 1e-6)
            << px << "," << py;
        continue;
      }
      worst = std::max({worst, std::abs(u - dx * k), std::abs(v - dy * k)});
      num += u * dx + v * dy;
      den += dx * dx + dy * dy;
      cross = std::max(cross, std::abs(u * dy - v * dx) / std::max(1.0, std::hypot(dx, dy)));
    }
  }
  const double divergence = num / den;  // least-squares fit of flow = k (p - c)
  std::printf("[ synth ] descent: divergence %.8f per frame (analytic %.8f, first order %.8f), "
              "worst deviation %.2e px\n",
              divergence, k, -vz * dt / h0, worst);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(cross, 1e-4);  // radial: no component across the ray from the centre
  EXPECT_NEAR(divergence, k, 1e-7);
  EXPECT_NEAR(divergence, -vz * dt / h0, 0.01 * k);  // first order within 1 %
}

Scene obstacle_scene() {
  Scene s = test_scene();
  s.obstacles = {box(0.0, 0.0, 1.6, 1.0, 2.0), box(-2.5, 1.2, 1.0, 0.8, 0.8, 0.5),
                 cylinder(2.3, -0.9, 0.5, 1.5), box(1.0, 2.0, 0.6, 0.6, 1.0, -0.3)};
  return s;
}

TEST(SynthRender, GroundTruthFlowWarpsOneFrameOntoTheNext) {
  // Supersample 1, no noise. Textures are magnified (a texel covers ~3 px) so that bilinear
  // resampling of the rendered frame t+1 is itself accurate: what remains of the difference is
  // that resampling error (it grows to ~2.7 grey levels mean on gravel at ~1.7 px per texel),
  // not an error of the flow, which the offset check below shows to be at the minimum.
  Scene s = obstacle_scene();
  s.ground_texel = 0.06;
  for (Obstacle& o : s.obstacles) o.texel = 0.04;
  const Intrinsics cam = resolved(s);
  Renderer r(s, procedural_textures(), s.image, cam);
  // 3 m/s east and 0.6 m/s north at 30 fps, 6 m up, slightly tilted, turning: ~6 px of flow
  // on the ground, more on the tops.
  Pose pa = level(-0.4, 0.1, 6.0, 0.2), pb = level(-0.3, 0.12, 6.0, 0.21);
  pa.roll = 0.02;
  pb.roll = 0.025;
  pa.pitch = -0.01;
  pb.pitch = -0.012;
  View a, b;
  std::vector<float> flow;
  r.render(pa, a);
  r.render(pb, b);
  ground_truth_flow(a, b, pb, cam, 0.01, flow);
  const cv::Mat ga = grey_of(a), gb = grey_of(b);
  const int w = s.image.width, h = s.image.height;

  std::vector<double> ground_diff, obstacle_diff;
  int occluded = 0, occluded_near_obstacle = 0;
  for (int py = 0; py < h; ++py) {
    for (int px = 0; px < w; ++px) {
      const std::size_t i = static_cast<std::size_t>(py * w + px);
      const float u = flow[2 * i], v = flow[2 * i + 1];
      if (std::isnan(u)) {
        // Unknown: left the image, or hidden. Count the hidden ones: the unoccluded projection
        // stays well inside the image (flow here is < 12 px).
        if (px < 16 || px >= w - 16 || py < 16 || py >= h - 16) continue;
        ++occluded;
        bool near = false;
        for (int dy = -8; dy <= 8 && !near; ++dy)
          for (int dx = -8; dx <= 8 && !near; ++dx) {
            const int x = std::clamp(px + dx, 0, w - 1), y = std::clamp(py + dy, 0, h - 1);
            near = a.surface[static_cast<std::size_t>(y * w + x)] != 0;
          }
        occluded_near_obstacle += near;
        continue;
      }
      EXPECT_LT(std::hypot(u, v), 16.0f);
      // Skip pixels next to a surface boundary in either frame: there the pixel mixes (box
      // filter, mip levels) or the nearest-pixel occlusion test cannot decide.
      bool edge = false;
      const std::uint8_t id = a.surface[i];
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int x = std::clamp(px + dx, 0, w - 1), y = std::clamp(py + dy, 0, h - 1);
          edge = a.surface[static_cast<std::size_t>(y * w + x)] != id;
          const int bx = std::clamp(static_cast<int>(std::lround(px + u)) + dx, 0, w - 1);
          const int by = std::clamp(static_cast<int>(std::lround(py + v)) + dy, 0, h - 1);
          edge = edge || b.surface[static_cast<std::size_t>(by * w + bx)] != id;
        }
      if (edge) continue;
      const double d = std::abs(bilinear(gb, px + u, py + v) - ga.at<std::uint8_t>(py, px));
      (id == 0 ? ground_diff : obstacle_diff).push_back(d);
    }
  }
  auto mean = [](const std::vector<double>& x) {
    double s = 0;
    for (double v : x) s += v;
    return x.empty() ? 0.0 : s / static_cast<double>(x.size());
  };
  auto quantile = [](std::vector<double> x, double q) {
    if (x.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(q * static_cast<double>(x.size() - 1));
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k), x.end());
    return x[k];
  };
  std::printf("[ synth ] warp: ground %zu px, mean |diff| %.3f, p95 %.3f; obstacles %zu px, "
              "mean %.3f, p95 %.3f grey levels; %d hidden px, %d of them near an obstacle\n",
              ground_diff.size(), mean(ground_diff), quantile(ground_diff, 0.95),
              obstacle_diff.size(), mean(obstacle_diff), quantile(obstacle_diff, 0.95), occluded,
              occluded_near_obstacle);
  EXPECT_GT(ground_diff.size(), static_cast<std::size_t>(w * h / 2));
  EXPECT_GT(obstacle_diff.size(), 2000u);
  EXPECT_LT(mean(ground_diff), 1.5);
  EXPECT_LT(mean(obstacle_diff), 1.5);
  EXPECT_LT(quantile(ground_diff, 0.95), 5.0);
  EXPECT_LT(quantile(obstacle_diff, 0.95), 5.0);
  // Moving sideways past 2 m tall boxes hides ground beside them: those pixels are unknown,
  // and only there.
  EXPECT_GT(occluded, 50);
  EXPECT_EQ(occluded_near_obstacle, occluded);

  // The ground truth is at the minimum of the warp error: moving it by 0.1 px in any direction
  // makes the difference larger, and 0.5 px off makes it much larger.
  auto warp_error = [&](double ox, double oy) {
    std::vector<double> d;
    for (int py = 20; py < h - 20; ++py)
      for (int px = 20; px < w - 20; ++px) {
        const std::size_t i = static_cast<std::size_t>(py * w + px);
        if (std::isnan(flow[2 * i])) continue;
        d.push_back(std::abs(bilinear(gb, px + flow[2 * i] + ox, py + flow[2 * i + 1] + oy) -
                             ga.at<std::uint8_t>(py, px)));
      }
    return mean(d);
  };
  const double at_truth = warp_error(0, 0);
  for (const auto& [ox, oy] : {std::pair{0.1, 0.0}, std::pair{-0.1, 0.0}, std::pair{0.0, 0.1},
                               std::pair{0.0, -0.1}}) {
    const double off = warp_error(ox, oy);
    std::printf("[ synth ] warp with the flow off by (%.1f, %.1f) px: mean |diff| %.3f (%.3f at "
                "the ground truth)\n", ox, oy, off, at_truth);
    EXPECT_GT(off, at_truth * 1.05);
  }
  EXPECT_GT(warp_error(0.5, 0), 2.0 * at_truth);
}

TEST(SynthRender, BoxTopCoversTheAnalyticRectangle) {
  // Camera straight above (inside) the box's footprint: the sides are hidden, the mask is the
  // top face: x from cx + fx (x0 - X) / d to cx + fx (x1 - X) / d, d = H - h_box, and image
  // y = cy - fy (world y - Y) / d (camera y = south).
  for (const double yaw : {0.0, std::numbers::pi / 2}) {
    Scene s = test_scene();
    const double sx = 2.0, sy = 1.2, hb = 1.5, bx = 1.0, by = -0.5;
    s.obstacles = {box(bx, by, sx, sy, hb, yaw)};
    const Intrinsics cam = resolved(s);
    Renderer r(s, procedural_textures(), s.image, cam);
    const double H = 8.0, X = bx + 0.3, Y = by - 0.2, d = H - hb;
    View v;
    r.render(level(X, Y, H), v);
    const double ex = yaw == 0 ? sx / 2 : sy / 2, ey = yaw == 0 ? sy / 2 : sx / 2;  // world half extents
    const double x0 = cam.cx + cam.fx * (bx - ex - X) / d, x1 = cam.cx + cam.fx * (bx + ex - X) / d;
    const double y0 = cam.cy - cam.fy * (by + ey - Y) / d, y1 = cam.cy - cam.fy * (by - ey - Y) / d;
    int mismatches = 0, boundary = 0, inside = 0;
    std::size_t covered = 0;
    for (int py = 0; py < s.image.height; ++py) {
      for (int px = 0; px < s.image.width; ++px) {
        const bool in = px > x0 + 1 && px < x1 - 1 && py > y0 + 1 && py < y1 - 1;
        const bool out = px < x0 - 1 || px > x1 + 1 || py < y0 - 1 || py > y1 + 1;
        const std::uint8_t m = v.surface[static_cast<std::size_t>(py * s.image.width + px)];
        covered += m != 0;
        if (in) {
          ++inside;
          mismatches += m != 1;
        } else if (out) {
          mismatches += m != 0;
        } else {
          ++boundary;
        }
      }
    }
    EXPECT_EQ(mismatches, 0) << "yaw " << yaw;
    EXPECT_GT(inside, 3000);
    // The fraction is the mask's mean, and the rectangle's area up to the boundary band.
    const double n = static_cast<double>(s.image.width * s.image.height);
    EXPECT_DOUBLE_EQ(v.obstacle_fraction, static_cast<double>(covered) / n);
    EXPECT_NEAR(v.obstacle_fraction, (x1 - x0) * (y1 - y0) / n, boundary / n);
    // The depth (camera z) of the top is d.
    const std::size_t centre = static_cast<std::size_t>(std::lround(cam.cy) * s.image.width +
                                                        std::lround(cam.cx));
    ASSERT_EQ(v.surface[centre], 1);
    EXPECT_NEAR(v.depth[centre], d, 1e-5);
    EXPECT_NEAR(v.point[centre][2], hb, 1e-5);
  }
}

TEST(SynthRender, CylinderTopIsADiscOfTheAnalyticRadius) {
  Scene s = test_scene();
  const double radius = 1.0, hc = 3.0;
  s.obstacles = {cylinder(-1.0, 2.0, radius, hc)};
  const Intrinsics cam = resolved(s);
  Renderer r(s, procedural_textures(), s.image, cam);
  const double H = 8.0, X = -1.0 + 0.2, Y = 2.0 + 0.1, d = H - hc;
  View v;
  r.render(level(X, Y, H), v);
  // Centre of the disc in the image and its semi-axes fx r / d, fy r / d.
  const double ux = cam.cx + cam.fx * (-1.0 - X) / d, uy = cam.cy - cam.fy * (2.0 - Y) / d;
  const double ax = cam.fx * radius / d, ay = cam.fy * radius / d;
  int mismatches = 0, inside = 0;
  for (int py = 0; py < s.image.height; ++py)
    for (int px = 0; px < s.image.width; ++px) {
      // Distance from the ellipse's boundary, in pixels (approximately).
      const double q = std::hypot((px - ux) / ax, (py - uy) / ay);
      const double margin = (q - 1.0) * std::min(ax, ay);
      const std::uint8_t m = v.surface[static_cast<std::size_t>(py * s.image.width + px)];
      if (margin < -1) {
        ++inside;
        mismatches += m != 1;
      } else if (margin > 1) {
        mismatches += m != 0;
      }
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(inside, 10000);
  const double n = static_cast<double>(s.image.width * s.image.height);
  EXPECT_NEAR(v.obstacle_fraction, std::numbers::pi * ax * ay / n, 2 * std::numbers::pi * ax / n * 1.5);
}

TEST(SynthRender, RenderTime) {
  // Timings are reported, not asserted (a loaded machine must not fail the suite).
  for (const Shape shape : {Shape{320, 240}, Shape{640, 480}}) {
    Scene s = test_scene(shape);
    s.render.supersample = 2;
    s.obstacles.clear();
    for (int k = 0; k < 10; ++k) {
      const double x = -6 + 1.3 * k, y = (k % 3 - 1) * 2.0;
      s.obstacles.push_back(k % 2 == 0 ? box(x, y, 1.2, 0.8, 0.5 + 0.2 * k, 0.3 * k)
                                       : cylinder(x, y, 0.4, 1.0 + 0.3 * k));
    }
    const Intrinsics cam = resolved(s);
    Renderer r(s, procedural_textures(), s.image, cam);
    View v;
    r.render(level(0, 0, 8), v);  // warm-up: buffers
    const int runs = shape.width == 320 ? 10 : 4;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < runs; ++i) r.render(level(0.1 * i, 0, 8), v);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / runs;
    std::printf("[ synth ] render %dx%d, supersample 2, 10 obstacles (%.1f%% of the view): %.1f "
                "ms per frame\n",
                shape.width, shape.height, 100 * v.obstacle_fraction, ms);
    EXPECT_GT(v.obstacle_fraction, 0.02);
  }
}

}  // namespace
}  // namespace landsight::synth
