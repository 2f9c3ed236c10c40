// A rendered flight: the scene's trajectory sampled at its fps, each frame rendered with its
// ground truth, and the files `landsight flow` / `landsight run` read.
//
// Trajectory: the segments are flown one after the other at constant speed (velocity jumps at
// segment joins), starting at flight.start. Attitude: yaw = flight.yaw + yaw_rate * t;
// roll(t) = wobble * sin(2 pi t / P), pitch(t) = wobble * sin(2 pi t / P + pi / 3) (P =
// wobble_period). The gyro rates written to the log are the body's exact angular velocity at
// the frame's time, about the camera axes of landsight/camera.h (the convention landsight's
// de-rotation expects: a test checks that de-rotating the rendered flow with them leaves the
// translational flow).
// Blur, then noise (per channel, seeded per frame from the scene seed; the sum of 12 uniforms,
// so that every platform gives the same bytes), are applied to the colour frame after
// rendering; the grey frame is the colour frame's luma (OpenCV BGR2GRAY). Decoding a written
// PNG in colour and converting it the same way gives the same pixels (what landsight's
// sequence reader does when it also needs colour); decoding it straight to grey
// (cv::IMREAD_GRAYSCALE, landsight's reader when only grey is needed) uses libpng's own
// rounding and differs by at most 1 grey level in about half the pixels.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/camera.h"
#include "landsight/flow_geometry.h"
#include "landsight/image.h"
#include "synth/render.h"
#include "synth/scene.h"
#include "synth/texture.h"

namespace landsight::synth {

struct FlightState {
  double time = 0.0;                       // s
  Pose pose;
  std::array<double, 3> velocity{};        // m/s, world
  GyroRates gyro;                          // rad/s, camera axes
  int segment = 0;                         // index of the segment being flown
};

// Duration of the flight plan (s) and the state at time t (clamped to [0, duration]). At a
// segment join the later segment's velocity applies; at t = duration the last moving
// segment's (0 after a final hover). Segments of zero length take no time.
double flight_duration(const FlightPlan& plan);
FlightState flight_state(const FlightPlan& plan, double t);

struct SynthFrame {
  int index = 0;
  FlightState state;
  Image bgr;                         // 3 channels, noise and blur applied
  Image grey;                        // 1 channel, luma of bgr
  Image mask;                        // 1 channel: 0 ground, k obstacle k - 1
  std::vector<float> flow;           // ground truth to the next frame, 2 * w * h, NaN unknown;
                                     // all NaN for the last frame
  double obstacle_fraction = 0.0;
  bool obstacle_in_view = false;     // obstacle_fraction >= scene.detect.min_fraction
};

class FlightRenderer {
 public:
  // Renders `frames` frames (0 = as many as the plan's duration gives at the scene's fps, plus
  // one for t = 0). `textures` must outlive the renderer.
  FlightRenderer(const Scene& scene, TextureLibrary& textures, int frames = 0);
  int frame_count() const { return frames_; }
  const Scene& scene() const { return scene_; }
  const Intrinsics& camera() const { return camera_; }  // resolved
  // Frames in order: true and fills `out` with the next frame, false after the last one.
  bool next(SynthFrame& out);

 private:
  Scene scene_;
  Intrinsics camera_;
  Renderer renderer_;
  int frames_ = 0;
  int cursor_ = 0;
  View current_, upcoming_;
  bool have_upcoming_ = false;
};

struct FlightFiles {
  std::filesystem::path frames;  // folder of 00000.png ...
  std::filesystem::path log;     // log.csv
  std::filesystem::path truth;   // truth.csv
};
// Writes a flight to `outdir`:
//   frames/NNNNN.png            colour frames
//   log.csv                     time,gyro_x,gyro_y,gyro_z,height,vx,vy,vz,frame,x,y,z,roll,pitch,yaw
//   truth.csv                   frame,time,obstacle_fraction,obstacle_in_view
//   truth/flow_NNNNN.flo        ground-truth flow to the next frame (Middlebury .flo, unknown
//                               = 1e10, readable with cv::readOpticalFlow), not for the last frame
//   truth/mask_NNNNN.png        obstacle mask (0 ground, k obstacle k - 1)
//   scene.toml                  the scene as given; textures.txt: name -> source
//   log.csv: one row per frame, time = index / fps, height = z, roll/pitch/yaw in rad (ignored
//   by landsight's log reader), numbers with 9 significant digits; textures.txt: one line per
//   texture, "name<TAB>source".
// Each file is written atomically; folders are created as needed (files of an earlier, longer
// flight in the same folder are not removed). `write_truth_flow` false skips the .flo files (large).
// Progress callback (may be empty): called after each frame with (done, total).
// The Middlebury .flo bytes of a flow field (2 * width * height floats, (u, v) interleaved,
// row-major): "PIEH" (202021.25f), int32 width, int32 height, then the floats, little-endian;
// NaN (unknown) is written as 1e10.
std::string encode_flo(Shape shape, const std::vector<float>& flow);

FlightFiles write_flight(const std::filesystem::path& outdir, const Scene& scene,
                         std::string_view scene_text, TextureLibrary& textures, int frames,
                         bool write_truth_flow,
                         const std::function<void(int, int)>& progress = {});

}  // namespace landsight::synth
