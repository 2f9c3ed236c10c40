#include "core/ransac_samples.h"

#include <cstddef>
#include <string>

#include "core/rng.h"
#include "landsight/error.h"

namespace landsight {

void draw_ransac_samples(std::uint64_t seed, int points, int sample_size, int hypotheses,
                         std::span<std::int32_t> samples) {
  // Checked because a sample larger than the point set would make the redraw loop endless.
  // Plain ifs rather than require(): the messages must not be built (allocated) on the fast
  // path, since fit stages call this from run().
  if (sample_size < 1 || sample_size > points) {
    throw Error("ransac samples: sample size " + std::to_string(sample_size) +
                " must be in 1..points (" + std::to_string(points) + ")");
  }
  if (hypotheses < 0) {
    throw Error("ransac samples: hypotheses = " + std::to_string(hypotheses) + " must be >= 0");
  }
  const std::size_t needed = static_cast<std::size_t>(hypotheses) * sample_size;
  if (samples.size() < needed) {
    throw Error("ransac samples: buffer of " + std::to_string(samples.size()) +
                " indices, need " + std::to_string(needed));
  }
  Rng rng(seed);
  const auto bound = static_cast<std::uint32_t>(points);
  for (int h = 0; h < hypotheses; ++h) {
    std::int32_t* sample = samples.data() + static_cast<std::size_t>(h) * sample_size;
    for (int j = 0; j < sample_size; ++j) {
      std::int32_t index = 0;
      bool repeated = true;
      // Rejection keeps every sample uniform over the distinct subsets and needs no scratch
      // buffer of size `points` (a partial shuffle would).
      while (repeated) {
        index = static_cast<std::int32_t>(rng.below(bound));
        repeated = false;
        for (int k = 0; k < j; ++k) repeated = repeated || sample[k] == index;
      }
      sample[j] = index;
    }
  }
}

}  // namespace landsight
