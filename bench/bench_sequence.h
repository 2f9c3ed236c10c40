// The frame sequence the flow pipeline benchmarks run over (bench_pipeline.cpp, and the
// parallel streams of bench_throughput.cpp).
#pragma once

#include <string>
#include <vector>

#include "landsight/image.h"

namespace landsight::bench {

struct Sequence {
  std::vector<Image> frames;
  std::string source;
};

// Frames 700..715 of ris-downward (320x240), or the benchmark pair when they are absent or
// frames were given with --frames.
const Sequence& flow_sequence();

}  // namespace landsight::bench
