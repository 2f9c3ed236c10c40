// Ray casting of a scene for one camera pose, with exact per-pixel geometry.
//
// Camera frame: the axes of landsight/camera.h (x right, y down, z along the optical axis).
// At roll = pitch = yaw = 0 the camera looks straight down with its x axis along world east and
// its y axis along world south: R0 maps camera (x, y, z) to world (x, -y, -z). The attitude
// rotates the body: R_world_camera = Rz(yaw) * Ry(pitch) * Rx(roll) * R0.
// Pixel (px, py) has its centre at integer coordinates (as OpenCV's corner and LK positions);
// its ray has camera direction ((px - cx) / fx, (py - cy) / fy, 1).
// Surfaces: the ground (z = 0), boxes (4 sides + top), vertical cylinders (side + top). The
// nearest hit in front of the camera wins. Texture coordinates: ground and tops use world
// (x, y) / texel; box sides use (distance along the side, z) / texel; cylinder sides use
// (arc length, z) / texel. Colours are sampled trilinearly (Texture::sample) with the pixel's
// footprint on the surface.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "landsight/camera.h"
#include "landsight/image.h"
#include "synth/scene.h"
#include "synth/texture.h"

namespace landsight::synth {

struct Pose {
  double x = 0.0, y = 0.0, z = 10.0;         // camera centre, world, m
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  // rad
};

// R_world_camera (row-major 3x3) for a pose, as described above.
std::array<double, 9> world_from_camera(const Pose& pose);

// One rendered view. Per-pixel arrays are row-major, width * height.
struct View {
  Image bgr;                     // 3 channels (noise and blur not applied: see FlightRenderer)
  std::vector<float> depth;      // camera z of the surface seen at the pixel centre, m
  std::vector<std::uint8_t> surface;  // 0 = ground, k = obstacle k - 1 (k <= 255)
  std::vector<std::array<float, 3>> point;  // world point seen at the pixel centre
  double obstacle_fraction = 0.0;           // fraction of pixel centres that see an obstacle
};

class Renderer {
 public:
  // `camera` must be resolved for `shape`. Textures are fetched from `textures` once.
  Renderer(const Scene& scene, TextureLibrary& textures, Shape shape, const Intrinsics& camera);
  // Colour: scene.render.supersample^2 sub-rays per pixel on a regular grid, box-filtered, each
  // sampled with its share of the pixel's footprint; depth, surface and point: the centre ray
  // (a pixel that sees nothing, possible only when tilted above the horizon: black, depth +inf,
  // point NaN). Reuses out's buffers; allocates only two small per-frame arrays.
  void render(const Pose& pose, View& out) const;
  // The nearest surface along a ray from `origin` in world direction `dir` (need not be unit):
  // ray parameter t (point = origin + t * dir) and the surface id; t = +inf and id 0 when the
  // ray misses everything (never for a downward ray: the ground is infinite).
  struct Hit {
    double t = 0.0;
    int surface = 0;
    double u = 0.0, v = 0.0;     // texture coordinates, m
    double cos_incidence = 1.0;  // |cos| between the ray and the surface normal
  };
  Hit intersect(const std::array<double, 3>& origin, const std::array<double, 3>& dir) const;

 private:
  // The obstacles in the form the intersection tests use (the renderer keeps no reference to
  // the Scene, so a FlightRenderer holding both can be copied or moved).
  struct Solid {
    ObstacleShape shape = ObstacleShape::box;
    double x = 0.0, y = 0.0;             // footprint centre, world
    double cos_yaw = 1.0, sin_yaw = 0.0;  // box: world -> box frame is Rz(-yaw)
    double half_x = 0.5, half_y = 0.5;   // box
    double radius = 0.5;                 // cylinder
    double height = 1.0;
    double inv_texel = 100.0;
  };
  struct RawHit;
  struct Bounds;
  RawHit nearest(const double o[3], const double d[3], const int* candidates, int count) const;
  void shade(const RawHit& hit, const double o[3], const double d[3], double footprint_scale,
             float bgr[3]) const;

  Shape shape_;
  Intrinsics camera_;
  int supersample_ = 1;
  double ground_inv_texel_ = 50.0;
  std::vector<Solid> solids_;
  const Texture* ground_ = nullptr;
  std::vector<const Texture*> tops_;
  std::vector<const Texture*> sides_;
};

// Ground-truth flow from view `a` (pose pa) to the next view `b` (pose pb): for each pixel of a,
// the world point it sees, projected into b, minus the pixel's position: (u, v) interleaved,
// 2 * width * height floats. NaN where the point leaves b's image or is hidden in b (its depth
// in b exceeds b's depth at the projected position, read with nearest-pixel lookup, by more than
// `occlusion_tolerance` (relative, e.g. 0.01 = 1 %)).
void ground_truth_flow(const View& a, const View& b, const Pose& pb, const Intrinsics& camera,
                       double occlusion_tolerance, std::vector<float>& flow);

}  // namespace landsight::synth
