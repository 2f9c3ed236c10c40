// The built-in sample flight: a procedural ground texture seen by a downward pinhole camera that
// translates laterally and changes height, rendered frame by frame, with a flight log whose
// numbers are exactly the motion that was rendered. The build can make it itself, so the CLI
// and its tests need no downloaded data.
//
// Geometry (camera axes of landsight/camera.h: x right, y down, z towards the ground; world
// x = camera x, world y = -camera y, world z up, ground at z = 0). At time t the camera is at
// (X(t), Y(t), h(t)); pixel (px, py) sees the ground point
//   X_w = X + (px - cx) * h / fx,   Y_w = Y - (py - cy) * h / fy,
// and the texture is sampled there with bilinear interpolation (texel size g = h0 / fx metres,
// so the first frame shows the texture at about one texel per pixel). Between frames the image
// therefore shifts by V * dt * f / h px and zooms by h(t) / h(t + dt).
// Motion: constant lateral velocity (vx, vy); vertical velocity
//   vz(t) = m - vz_amplitude * sin(2 pi t / T),  T = min(frames / fps, 2 s) (one swing per
// flight, or one every 2 s for longer flights), m = max(vz_mean, -0.2 h0 / duration) (the mean
// descent never exceeds 0.2 h0), so the divergence -vz / h changes sign during the flight and
// a test can correlate it; h(t) = h0 + m t - vz_amplitude T / (2 pi) (1 - cos(2 pi t / T)).
// No rotation (gyro 0).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "landsight/camera.h"
#include "landsight/image.h"

namespace landsight::io {

// How write_sample_flight stores the frames: PNG; binary PGM (P5, for readers without an image
// library, e.g. the C example); raw UYVY (*.uyvy, as an AR.Drone 2 camera delivers frames: luma =
// the grey frame, chroma 128, i.e. no colour).
enum class SampleFrameFormat { png, pgm, uyvy };

struct SampleFlightParams {
  int frames = 120;
  int width = 320;
  int height = 240;
  std::uint64_t seed = 1;
  Intrinsics camera;          // fx, fy used; cx, cy negative = centre
  double fps = 60.0;
  double h0 = 2.0;            // m, height at t = 0
  double vx = 0.4;            // m/s, world
  double vy = 0.15;           // m/s, world
  double vz_mean = -0.15;     // m/s: descending slowly on average
  double vz_amplitude = 0.45; // m/s
  SampleFrameFormat frame_format = SampleFrameFormat::png;  // of the written files only
  void validate() const;      // throws Error naming the bad field
};

struct SampleState {
  double time = 0;  // s
  double x = 0, y = 0, z = 0;      // m (z = height)
  double vx = 0, vy = 0, vz = 0;   // m/s
};

// The camera's state at frame i (time i / fps).
SampleState sample_state(const SampleFlightParams& params, int frame);

// The ground texture for a seed: multi-scale value noise plus discs and rectangles (hard edges,
// many corners), 8-bit. Deterministic on every platform (the project's SplitMix64 RNG).
Image sample_texture(int width, int height, std::uint64_t seed);

// Renders every frame (grey, width x height) in memory.
std::vector<Image> render_sample_flight(const SampleFlightParams& params);

// Writes OUTDIR/frames/00000.png (or .pgm, .uyvy: params.frame_format) ... and OUTDIR/log.csv (columns time, gyro_x, gyro_y, gyro_z,
// height, vx, vy, vz, frame, x, y, z), each file atomically. Creates OUTDIR and OUTDIR/frames.
void write_sample_flight(const std::filesystem::path& outdir, const SampleFlightParams& params);

}  // namespace landsight::io
