// Scene files: a full example parses to the values written in it (angles converted to radians,
// intrinsics scaled), and every kind of mistake is an error naming the file and the key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "landsight/error.h"
#include "synth/scene.h"
#include "test_support.h"

namespace landsight::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* const kFull = R"(
name = "meadow-cars"
environment = "outdoor"
description = "two cars and a tree"
fps = 25
width = 640
height = 480
seed = 7

[camera]
fx = 343.1211
fy = 348.5053
reference_width = 320

[ground]
texture = "grass"
texel = 0.03

[[obstacle]]
shape = "box"
name = "car"
x = 3.0
y = -1.0
size = [4.2, 1.8]
height = 1.5
yaw = 30.0
top = "metal"
side = "wood"
texel = 0.01

[[obstacle]]
shape = "cylinder"
x = -2
y = 4
radius = 1.5
height = 6
top = "leaves"

[flight]
start = [-20.0, 0.0, 12.0]
yaw = 90.0
yaw_rate = 5.0
wobble = 1.0
wobble_period = 2.0

[[flight.segment]]
kind = "pass"
to = [20.0, 0.0]
speed = 2.0

[[flight.segment]]
kind = "hover"
duration = 3.0

[[flight.segment]]
kind = "vertical"
to = 8.0
speed = 0.5

[[flight.segment]]
kind = "move"
to = [0.0, 5.0, 10.0]
speed = 1.5

[render]
supersample = 3
noise = 1.5
blur = 0.7

[detect]
dh = 0.4
min_fraction = 0.1
)";

TEST(SynthScene, FullExampleParsesToItsValues) {
  const Scene s = parse_scene(kFull, "full.toml");
  EXPECT_EQ(s.name, "meadow-cars");
  EXPECT_EQ(s.environment, "outdoor");
  EXPECT_EQ(s.description, "two cars and a tree");
  EXPECT_EQ(s.fps, 25.0);
  EXPECT_EQ(s.image, (Shape{640, 480}));
  EXPECT_EQ(s.seed, 7u);
  // Given for 320 px, the image is 640 px wide: twice the focal length, same field of view.
  EXPECT_DOUBLE_EQ(s.camera.fx, 2 * 343.1211);
  EXPECT_DOUBLE_EQ(s.camera.fy, 2 * 348.5053);
  EXPECT_LT(s.camera.cx, 0);  // centre
  EXPECT_LT(s.camera.cy, 0);
  EXPECT_EQ(s.ground_texture, "grass");
  EXPECT_DOUBLE_EQ(s.ground_texel, 0.03);

  ASSERT_EQ(s.obstacles.size(), 2u);
  const Obstacle& car = s.obstacles[0];
  EXPECT_EQ(car.name, "car");
  EXPECT_EQ(car.shape, ObstacleShape::box);
  EXPECT_DOUBLE_EQ(car.x, 3.0);
  EXPECT_DOUBLE_EQ(car.y, -1.0);
  EXPECT_DOUBLE_EQ(car.size_x, 4.2);
  EXPECT_DOUBLE_EQ(car.size_y, 1.8);
  EXPECT_DOUBLE_EQ(car.height, 1.5);
  EXPECT_NEAR(car.yaw, std::numbers::pi / 6, 1e-15);  // 30 deg
  EXPECT_EQ(car.top_texture, "metal");
  EXPECT_EQ(car.side_texture, "wood");
  EXPECT_DOUBLE_EQ(car.texel, 0.01);
  const Obstacle& tree = s.obstacles[1];
  EXPECT_EQ(tree.shape, ObstacleShape::cylinder);
  EXPECT_DOUBLE_EQ(tree.x, -2.0);  // integers are accepted for numbers
  EXPECT_DOUBLE_EQ(tree.y, 4.0);
  EXPECT_DOUBLE_EQ(tree.radius, 1.5);
  EXPECT_DOUBLE_EQ(tree.height, 6.0);
  EXPECT_EQ(tree.top_texture, "leaves");
  EXPECT_EQ(tree.side_texture, "leaves");  // side defaults to top
  EXPECT_FALSE(tree.name.empty());

  const FlightPlan& f = s.flight;
  EXPECT_DOUBLE_EQ(f.start_x, -20.0);
  EXPECT_DOUBLE_EQ(f.start_y, 0.0);
  EXPECT_DOUBLE_EQ(f.start_z, 12.0);
  EXPECT_NEAR(f.yaw, std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(f.yaw_rate, 5.0 * kDeg, 1e-15);
  EXPECT_NEAR(f.wobble, 1.0 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(f.wobble_period, 2.0);
  ASSERT_EQ(f.segments.size(), 4u);
  EXPECT_EQ(f.segments[0].kind, SegmentKind::pass);
  EXPECT_DOUBLE_EQ(f.segments[0].to_x, 20.0);
  EXPECT_DOUBLE_EQ(f.segments[0].to_y, 0.0);
  EXPECT_DOUBLE_EQ(f.segments[0].speed, 2.0);
  EXPECT_EQ(f.segments[1].kind, SegmentKind::hover);
  EXPECT_DOUBLE_EQ(f.segments[1].duration, 3.0);
  EXPECT_EQ(f.segments[2].kind, SegmentKind::vertical);
  EXPECT_DOUBLE_EQ(f.segments[2].to_z, 8.0);
  EXPECT_DOUBLE_EQ(f.segments[2].speed, 0.5);
  EXPECT_EQ(f.segments[3].kind, SegmentKind::move);
  EXPECT_DOUBLE_EQ(f.segments[3].to_x, 0.0);
  EXPECT_DOUBLE_EQ(f.segments[3].to_y, 5.0);
  EXPECT_DOUBLE_EQ(f.segments[3].to_z, 10.0);
  EXPECT_DOUBLE_EQ(f.segments[3].speed, 1.5);

  EXPECT_EQ(s.render.supersample, 3);
  EXPECT_DOUBLE_EQ(s.render.noise, 1.5);
  EXPECT_DOUBLE_EQ(s.render.blur, 0.7);
  EXPECT_DOUBLE_EQ(s.detect.dh, 0.4);
  EXPECT_DOUBLE_EQ(s.detect.min_fraction, 0.1);
  EXPECT_NO_THROW(s.validate());
}

const char* const kMinimal = R"(
name = "flat"
environment = "indoor"
[ground]
texture = "carpet"
[flight]
start = [0, 0, 3]
[[flight.segment]]
kind = "hover"
)";

TEST(SynthScene, MinimalSceneTakesTheDefaults) {
  const Scene s = parse_scene(kMinimal, "minimal.toml");
  EXPECT_EQ(s.image, (Shape{320, 240}));
  EXPECT_DOUBLE_EQ(s.camera.fx, 343.1211);  // the ardrone2 intrinsics at 320 px
  EXPECT_DOUBLE_EQ(s.camera.fy, 348.5053);
  EXPECT_DOUBLE_EQ(s.fps, 30.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_EQ(s.flight.yaw, 0.0);
  EXPECT_EQ(s.flight.wobble, 0.0);
  ASSERT_EQ(s.flight.segments.size(), 1u);
  EXPECT_DOUBLE_EQ(s.flight.segments[0].duration, 1.0);
  EXPECT_EQ(s.render.supersample, 2);
  EXPECT_EQ(s.render.noise, 0.0);
  EXPECT_DOUBLE_EQ(s.detect.min_fraction, 0.05);
}

TEST(SynthScene, DefaultCameraScalesWithTheWidth) {
  const Scene s = parse_scene(std::string("width = 640\nheight = 480\n") + kMinimal, "m.toml");
  EXPECT_DOUBLE_EQ(s.camera.fx, 2 * 343.1211);
  EXPECT_DOUBLE_EQ(s.camera.fy, 2 * 348.5053);
  // A camera given for the scene's own width is used as it is; a principal point is scaled
  // with the pixel-centre convention ((c + 0.5) * s - 0.5).
  const Scene t = parse_scene(std::string("width = 640\nheight = 480\n") + kMinimal +
                                  "[camera]\nfx = 700\nfy = 710\nreference_width = 640\n",
                              "m.toml");
  EXPECT_DOUBLE_EQ(t.camera.fx, 700.0);
  EXPECT_DOUBLE_EQ(t.camera.fy, 710.0);
  const Scene u = parse_scene(std::string("width = 640\nheight = 480\n") + kMinimal +
                                  "[camera]\ncx = 159.5\ncy = 119.5\n",
                              "m.toml");
  EXPECT_DOUBLE_EQ(u.camera.cx, 319.5);
  EXPECT_DOUBLE_EQ(u.camera.cy, 239.5);
}

TEST(SynthScene, ResizeKeepsTheFieldOfView) {
  Scene s = parse_scene(kFull, "full.toml");
  resize_scene(s, {320, 240});
  EXPECT_EQ(s.image, (Shape{320, 240}));
  EXPECT_DOUBLE_EQ(s.camera.fx, 343.1211);
  EXPECT_DOUBLE_EQ(s.camera.fy, 348.5053);
  s.camera.cx = 159.5;
  resize_scene(s, {640, 480});
  EXPECT_DOUBLE_EQ(s.camera.cx, 319.5);
  EXPECT_LT(s.camera.cy, 0);  // centre stays centre
  EXPECT_THROW(resize_scene(s, {0, 480}), Error);
}

// The message of the Error that parsing `text` gives; fails the test when there is none.
std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "bad.toml");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

void expect_error(const std::string& text, const std::string& key) {
  const std::string message = error_of(text);
  EXPECT_NE(message.find("bad.toml"), std::string::npos) << message;
  EXPECT_NE(message.find(key), std::string::npos) << "key '" << key << "' not in: " << message;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(SynthScene, UnknownKeysAreErrors) {
  expect_error(std::string("colour = 3\n") + kFull, "colour");
  expect_error(replaced(kFull, "height = 1.5", "hieght = 1.5"), "obstacle[0].hieght");
  expect_error(replaced(kFull, "texel = 0.03", "texel = 0.03\nscale = 2"), "ground.scale");
  expect_error(replaced(kFull, "noise = 1.5", "nois = 1.5"), "render.nois");
  expect_error(replaced(kFull, "[detect]", "[detection]"), "detection");
  expect_error(replaced(kFull, "duration = 3.0", "duration = 3.0\nspeed = 1"),
               "flight.segment[1].speed");
  // A key of the other shape is not silently ignored either.
  expect_error(replaced(kFull, "radius = 1.5", "radius = 1.5\nsize = [1, 1]"), "obstacle[1].size");
  expect_error(replaced(kFull, "reference_width = 320", "reference_width = 320\nk1 = 0.1"),
               "camera.k1");
}

TEST(SynthScene, MissingRequiredKeysAreErrors) {
  expect_error(replaced(kFull, "name = \"meadow-cars\"", ""), "name");
  expect_error(replaced(kFull, "environment = \"outdoor\"", ""), "environment");
  expect_error(replaced(kFull, "texture = \"grass\"", ""), "ground.texture");
  expect_error(replaced(kFull, "size = [4.2, 1.8]", ""), "obstacle[0].size");
  expect_error(replaced(kFull, "radius = 1.5", ""), "obstacle[1].radius");
  expect_error(replaced(kFull, "x = 3.0", ""), "obstacle[0].x");
  expect_error(replaced(kFull, "height = 6", ""), "obstacle[1].height");
  expect_error(replaced(kFull, "shape = \"box\"", ""), "obstacle[0].shape");
  expect_error(replaced(kFull, "start = [-20.0, 0.0, 12.0]", ""), "flight.start");
  expect_error(replaced(kFull, "to = 8.0", ""), "flight.segment[2].to");
  expect_error(replaced(kFull, "kind = \"hover\"", ""), "flight.segment[1].kind");
}

TEST(SynthScene, BadValuesAreErrors) {
  expect_error(replaced(kFull, "shape = \"box\"", "shape = \"sphere\""), "obstacle[0].shape");
  expect_error(replaced(kFull, "kind = \"pass\"", "kind = \"loop\""), "flight.segment[0].kind");
  expect_error(replaced(kFull, "height = 1.5", "height = -1.5"), "obstacle[0].height");
  expect_error(replaced(kFull, "height = 6", "height = 0"), "obstacle[1].height");
  expect_error(replaced(kFull, "radius = 1.5", "radius = -1"), "obstacle[1].radius");
  expect_error(replaced(kFull, "size = [4.2, 1.8]", "size = [4.2]"), "obstacle[0].size");
  expect_error(replaced(kFull, "size = [4.2, 1.8]", "size = [4.2, -1.8]"), "obstacle[0].size[1]");
  expect_error(replaced(kFull, "size = [4.2, 1.8]", "size = [4.2, \"wide\"]"),
               "obstacle[0].size[1]");
  expect_error(replaced(kFull, "x = 3.0", "x = \"east\""), "obstacle[0].x");
  expect_error(replaced(kFull, "environment = \"outdoor\"", "environment = \"space\""),
               "environment");
  expect_error(replaced(kFull, "texture = \"grass\"", "texture = \"no-such-texture\""),
               "ground.texture");
  expect_error(replaced(kFull, "side = \"wood\"", "side = \"plastic-bag\""), "obstacle[0].side");
  expect_error(replaced(kFull, "speed = 2.0", "speed = 0"), "flight.segment[0].speed");
  expect_error(replaced(kFull, "duration = 3.0", "duration = -3.0"), "flight.segment[1].duration");
  expect_error(replaced(kFull, "to = 8.0", "to = -1.0"), "flight.segment[2].to");
  expect_error(replaced(kFull, "start = [-20.0, 0.0, 12.0]", "start = [-20.0, 0.0, 0.0]"),
               "flight.start[2]");
  expect_error(replaced(kFull, "wobble = 1.0", "wobble = -1.0"), "flight.wobble");
  expect_error(replaced(kFull, "supersample = 3", "supersample = 5"), "render.supersample");
  expect_error(replaced(kFull, "supersample = 3", "supersample = 2.5"), "render.supersample");
  expect_error(replaced(kFull, "noise = 1.5", "noise = -1"), "render.noise");
  expect_error(replaced(kFull, "blur = 0.7", "blur = -0.1"), "render.blur");
  expect_error(replaced(kFull, "min_fraction = 0.1", "min_fraction = 1.5"), "detect.min_fraction");
  expect_error(replaced(kFull, "dh = 0.4", "dh = 0"), "detect.dh");
  expect_error(replaced(kFull, "fps = 25", "fps = 0"), "fps");
  expect_error(replaced(kFull, "width = 640", "width = 4"), "width");
  expect_error(replaced(kFull, "seed = 7", "seed = -7"), "seed");
  expect_error(replaced(kFull, "fx = 343.1211", "fx = -343.1211"), "camera.fx");
  expect_error("ground = \"grass\"\n" +
                   replaced(kFull, "[ground]\ntexture = \"grass\"\ntexel = 0.03", ""),
               "'ground' must be a table");
  // A TOML syntax error names the file and the line.
  const std::string syntax = error_of("name = \"x\"\nenvironment = \n");
  EXPECT_NE(syntax.find("bad.toml"), std::string::npos) << syntax;
  EXPECT_NE(syntax.find("line 2"), std::string::npos) << syntax;
}

TEST(SynthScene, FlightNeedsASegment) {
  expect_error(replaced(kMinimal, "[[flight.segment]]\nkind = \"hover\"\n", ""), "segment");
}

TEST(SynthScene, ValidateNamesTheSceneAndTheField) {
  Scene s = parse_scene(kFull, "full.toml");
  s.obstacles[1].height = -2;
  try {
    s.validate();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("meadow-cars"), std::string::npos) << m;
    EXPECT_NE(m.find("obstacle[1].height"), std::string::npos) << m;
  }
}

TEST(SynthScene, LoadsFilesAndListsAFolder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "outdoor");
  std::filesystem::create_directories(dir.path() / "indoor" / "deep");
  test::write_text(dir.path() / "outdoor" / "b.toml", kFull);
  test::write_text(dir.path() / "indoor" / "deep" / "a.toml", kMinimal);
  test::write_text(dir.path() / "outdoor" / "notes.txt", "not a scene");
  const auto files = scene_files(dir.path());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], dir.path() / "indoor" / "deep" / "a.toml");  // sorted by path
  EXPECT_EQ(files[1], dir.path() / "outdoor" / "b.toml");
  EXPECT_EQ(load_scene(files[1]).name, "meadow-cars");
  EXPECT_EQ(load_scene(files[0]).name, "flat");

  try {
    load_scene(dir.path() / "missing.toml");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.toml"), std::string::npos) << e.what();
  }
  // A content error in a file names the file.
  test::write_text(dir.path() / "typo.toml", replaced(kMinimal, "[ground]", "[ground]\ntexels = 1"));
  try {
    load_scene(dir.path() / "typo.toml");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("typo.toml"), std::string::npos) << m;
    EXPECT_NE(m.find("ground.texels"), std::string::npos) << m;
  }
  EXPECT_THROW(scene_files(dir.path() / "nope"), Error);
}

}  // namespace
}  // namespace landsight::synth
