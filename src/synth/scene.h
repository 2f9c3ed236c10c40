// Scene definitions for the flight renderer: a textured ground plane, 3-D obstacles, a camera
// and a trajectory, read from TOML files (scenes/outdoor/*.toml, scenes/indoor/*.toml).
//
// World frame: x east, y north, z up, metres; the ground is the plane z = 0. Angles in files
// are degrees, in memory radians. File format (every key optional unless marked):
//
//   name = "meadow-cars"              # required
//   environment = "outdoor"           # required: "outdoor" | "indoor"
//   description = "..."
//   fps = 30.0
//   width = 320                       # image size (px)
//   height = 240
//   seed = 1                          # noise and procedural textures
//   [camera]                          # pinhole; default: the ardrone2 preset's intrinsics
//   fx = 343.1211                     # for 320x240; scaled with the image width when
//   fy = 348.5053                     # reference_width differs from width
//   cx = -1.0                         # principal point (px), negative = image centre;
//   cy = -1.0                         # scaled as (c + 0.5) * width / reference_width - 0.5
//   reference_width = 320             # the width fx, fy, cx, cy are given for (default 320,
//                                     # also when only some of them are given)
//   [ground]
//   texture = "grass"                 # required: a catalogue name (texture.h)
//   texel = 0.02                      # m per texel
//   [[obstacle]]                      # any number
//   shape = "box"                     # required: "box" | "cylinder"
//   name = "car"
//   x = 3.0                           # required: centre of the footprint
//   y = -1.0                          # required
//   size = [4.2, 1.8]                 # box: footprint along its own x and y (m), required
//   radius = 1.5                      # cylinder: required
//   height = 1.5                      # required, > 0
//   yaw = 30.0                        # box: rotation about z (deg)
//   top = "metal"                     # texture of the top face (default: "metal")
//   side = "metal"                    # texture of the side faces (default: top)
//   texel = 0.01                      # m per texel of both
//   [flight]
//   start = [-20.0, 0.0, 12.0]        # required: x, y, z (height above ground)
//   yaw = 0.0                         # heading (deg): camera x axis at yaw 0 = world east
//   yaw_rate = 0.0                    # deg/s
//   wobble = 1.0                      # roll and pitch amplitude (deg) of a smooth oscillation
//   wobble_period = 2.5               # s
//   [[flight.segment]]                # at least one, flown in order
//   kind = "pass"                     # "pass": to [x, y] at the current height
//   to = [20.0, 0.0]                  # required for pass, vertical and move
//   speed = 2.0                       # m/s, > 0 (default 1); hover takes duration only
//   [[flight.segment]]
//   kind = "hover"                    # stays in place
//   duration = 3.0                    # s, > 0
//   [[flight.segment]]
//   kind = "vertical"                 # climb or descend to a height
//   to = 8.0
//   speed = 0.5
//   [[flight.segment]]
//   kind = "move"                     # to [x, y, z] in a straight line
//   to = [0.0, 5.0, 10.0]
//   speed = 1.5
//   [render]
//   supersample = 2                   # samples per pixel per axis (1..4), box filter
//   noise = 1.0                       # sigma of Gaussian pixel noise (grey levels), >= 0
//   blur = 0.0                        # sigma of a Gaussian blur (px), >= 0
//   [detect]
//   dh = 0.5                          # m: the smallest obstacle height to detect (eq. 8)
//   min_fraction = 0.05               # a frame shows an obstacle when at least this fraction
//                                     # of its pixels see one (ground truth label)
//   min_threshold = 0.05              # px/frame: the least eps* threshold (flat-ground
//                                     # roughness of rendered frames), as [ssl] min_threshold
//
// Unknown keys are errors (a typo must not silently change a scene), and so are keys of another
// shape or kind (radius on a box, speed on a hover). Every error names the file and the key as
// written, [[...]] entries indexed from 0: "scene 'x.toml': obstacle[2].height = -1 must be > 0
// m". Texture names must be in the catalogue (texture.h). At most 255 obstacles.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/camera.h"
#include "landsight/image.h"

namespace landsight::synth {

enum class ObstacleShape { box, cylinder };

struct Obstacle {
  std::string name;
  ObstacleShape shape = ObstacleShape::box;
  double x = 0.0, y = 0.0;           // m, centre of the footprint
  double size_x = 1.0, size_y = 1.0; // m, box footprint along its own axes
  double radius = 0.5;               // m, cylinder
  double height = 1.0;               // m, top face at z = height
  double yaw = 0.0;                  // rad, box
  std::string top_texture = "metal";
  std::string side_texture = "metal";
  double texel = 0.01;               // m per texel
};

enum class SegmentKind { pass, hover, vertical, move };

struct FlightSegment {
  SegmentKind kind = SegmentKind::pass;
  double to_x = 0.0, to_y = 0.0, to_z = 0.0;  // pass: x, y; vertical: z; move: all
  double speed = 1.0;     // m/s (pass, vertical, move)
  double duration = 1.0;  // s (hover)
};

struct FlightPlan {
  double start_x = 0.0, start_y = 0.0, start_z = 10.0;
  double yaw = 0.0;            // rad
  double yaw_rate = 0.0;       // rad/s
  double wobble = 0.0;         // rad, roll/pitch amplitude
  double wobble_period = 2.5;  // s
  std::vector<FlightSegment> segments;
};

struct RenderOptions {
  int supersample = 2;
  double noise = 0.0;  // grey levels
  double blur = 0.0;   // px
};

struct DetectOptions {
  double dh = 0.5;             // m
  double min_fraction = 0.05;  // of the image's pixels
  // px/frame: the least eps* threshold (as SslParams::min_threshold for a real camera): the
  // roughness a rendered flight shows over flat ground (tracking noise of the rendered images).
  double min_threshold = 0.05;
};

struct Scene {
  std::string name;
  std::string environment;  // "outdoor" | "indoor"
  std::string description;
  double fps = 30.0;
  Shape image{320, 240};
  Intrinsics camera;        // for `image` (already scaled); cx, cy negative = centre
  std::uint64_t seed = 1;
  std::string ground_texture = "grass";
  double ground_texel = 0.02;
  std::vector<Obstacle> obstacles;
  FlightPlan flight;
  RenderOptions render;
  DetectOptions detect;
  void validate() const;  // throws Error naming the scene and the bad field
};

// Parses TOML text; `origin` names it in messages. Throws Error.
Scene parse_scene(std::string_view text, std::string_view origin);
// Reads a file; throws Error for a missing or unreadable file and for any content error.
Scene load_scene(const std::filesystem::path& path);
// The scene files of a folder (recursively, *.toml, sorted by path).
std::vector<std::filesystem::path> scene_files(const std::filesystem::path& folder);
// Changes the image size, scaling the intrinsics with the width ratio (the same field of view).
void resize_scene(Scene& scene, Shape image);

}  // namespace landsight::synth
