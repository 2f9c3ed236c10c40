// Hand-built evaluation records with known answers, shared by the evaluation's unit tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "eval/appearance_eval.h"
#include "eval/scene_record.h"

namespace landsight::eval {

// A record of `frames` frames of grey 6x6 patches: obstacle frames (every third block of 10
// frames) hold `obstacle_share` of their patches from a checkerboard, the rest (and every clear
// frame's patches) are flat grey levels 90-110 with small noise; eps* = 1 on obstacle frames and
// 0.1 on clear ones, all moving with a valid fit.
inline SceneRecord synthetic_record(const std::string& name, int frames, double obstacle_share,
                             std::uint32_t seed) {
  SceneRecord r;
  r.name = name;
  r.environment = "test";
  r.patch_size = 6;
  r.patches_per_frame = 40;
  r.atlas = Image(40 * 6, frames * 6, 1);
  std::uint32_t s = seed;
  const auto rnd = [&s] {
    s = s * 1664525u + 1013904223u;
    return static_cast<int>((s >> 16) % 7);
  };
  for (int f = 0; f < frames; ++f) {
    FrameRecord fr;
    fr.index = f;
    fr.obstacle = (f / 10) % 3 == 1;
    fr.moving = true;
    fr.flow_valid = true;
    fr.eps_star = fr.obstacle ? 1.0 : 0.1;
    fr.threshold = 0.5;
    fr.obstacle_fraction = fr.obstacle ? obstacle_share : 0.0;
    r.frames.push_back(fr);
    const int textured = fr.obstacle ? static_cast<int>(std::lround(obstacle_share * 40)) : 0;
    for (int i = 0; i < 40; ++i) {
      for (int y = 0; y < 6; ++y) {
        for (int x = 0; x < 6; ++x) {
          const int v = i < textured ? (((x + y) & 1) ? 230 : 20) : 90 + 4 * (i % 6) + rnd();
          r.atlas.at(i * 6 + x, f * 6 + y) = static_cast<std::uint8_t>(v);
        }
      }
    }
  }
  return r;
}

inline AppearanceOptions grey_options() {
  AppearanceOptions o;
  o.dictionary.format = PixelFormat::grey;
  o.dictionary.textons = 8;
  o.dictionary.patches_per_image = 40;
  return o;
}

}  // namespace landsight::eval
