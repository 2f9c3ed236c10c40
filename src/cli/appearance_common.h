// Pieces shared by the appearance commands (train, predict, segment, run, model): the raw input
// options (--pixel-format, --size) and texton histograms over patch positions.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/sequence.h"
#include "landsight/model.h"
#include "landsight/texton.h"

namespace landsight::cli {

struct RawInputOptions {
  std::string pixel_format = "auto";
  std::string size;
};
// --pixel-format auto|uyvy and --size WxH.
void add_raw_input_options(CLI::App& cmd, RawInputOptions& opts);
// The options as io::RawInput (appearance left unset). Throws Error for bad values.
io::RawInput resolve_raw_input(const RawInputOptions& opts);

// The normalised texton histogram of `positions` in `image`, on `backend` (bit-exact on all).
std::vector<float> texton_histogram(const ImageView& image, const TextonDictionary& dictionary,
                                    std::span<const PatchPosition> positions, Backend backend);

// Every position at which a patch fits inside the rectangle (x0, y0, w, h), stride 1, raster
// order. Empty when the patch does not fit.
std::vector<PatchPosition> positions_in(int x0, int y0, int w, int h, int patch_size);

// Shortest text that reads back to the same double ("%.17g" trimmed).
std::string number_text(double value);

}  // namespace landsight::cli
