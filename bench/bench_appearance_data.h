// Shared inputs of the appearance benchmarks: a 3-channel (B, G, R) image made from real
// frames (the ris-downward camera is grey, so the channels are three different real frames),
// and a 6x6x3 dictionary learned from it with landsight's default schedule: 30 textons (the
// paper's) unless asked for more (the landsight preset's 50).
#pragma once

#include "landsight/image.h"
#include "landsight/regression.h"
#include "landsight/texton.h"

namespace landsight::bench {

struct AppearanceData {
  Image colour;
  TextonDictionary dictionary;
  LinearRegression regression;  // fixed weights 0.01 * k, intercept 0.1
};

const AppearanceData& appearance_data(int width, int height, int textons = 30);

}  // namespace landsight::bench
