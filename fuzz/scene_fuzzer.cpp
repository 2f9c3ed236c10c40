// Scene files (synth/scene.h): parse_scene on arbitrary TOML text. An accepted scene validates,
// resizes, and its flight plan gives states over its whole duration.
#include <cmath>
#include <cstdint>

#include "fuzz_support.h"
#include "synth/flight.h"
#include "synth/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  synth::Scene scene;
  if (!fuzz::accepts([&] { scene = synth::parse_scene(fuzz::text_of(data, size), "fuzz.toml"); })) {
    return 0;
  }
  fuzz::check(fuzz::accepts([&] { scene.validate(); }), "an accepted scene must validate");
  const double duration = synth::flight_duration(scene.flight);
  fuzz::check(!std::isnan(duration) && duration >= 0, "flight duration is NaN or negative");
  if (std::isfinite(duration)) {
    for (int i = 0; i <= 4; ++i) (void)synth::flight_state(scene.flight, duration * i / 4);
  }
  synth::Scene resized = scene;
  (void)fuzz::accepts([&] { synth::resize_scene(resized, {64, 48}); });
  return 0;
}
