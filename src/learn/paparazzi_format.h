// The on-board (Paparazzi SSL module) model files, as flown on the AR.Drone 2: import into a
// landsight Model and export back.
//
// Both files are plain text, one number per line, no header:
//   Dictionary_<n>.dat  textons x patch x patch x 2 lines (defaults 30 x 6 x 6 x 2 = 2160), in
//                       the order (texton, row, column, value); the 2 values per pixel are the
//                       raw UYVY byte pair at that pixel: chroma (U or V by column parity) first,
//                       then luma. That is exactly landsight's PixelFormat::uyvy layout, so the
//                       values are kept in file order.
//   LinearMap_<n>.dat   textons + 1 lines: the intercept first, then one weight per texton.
// Because the files carry no sizes, the import is told the texton count and patch size and
// checks the line count against them.
//
// Values: dictionary entries are parsed to the nearest float (what the on-board code holds) and
// kept exactly; being non-integer, the texton stage matches them in 16-bit fixed point (see
// backends/scalar/texton_kernel.h). Linear-map entries are parsed to the nearest double.
// Export writes the shortest decimal text that parses back to the same float / double, so
// export then import is the identity.
//
// The flown code drew 50 random patches per frame and divided the histogram by 50, learned with
// a constant rate 0.5 from 50 patches per frame up to 200 000 patches: the imported params say so.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "landsight/model.h"

namespace landsight {

inline constexpr int kPaparazziTextons = 30;
inline constexpr int kPaparazziPatchSize = 6;
inline constexpr int kPaparazziPatchesPerImage = 50;  // K of the flown code (histogram / 50)

struct PaparazziImportParams {
  int textons = kPaparazziTextons;        // >= 1
  int patch_size = kPaparazziPatchSize;   // px, >= 1
  int patches_per_image = kPaparazziPatchesPerImage;  // recorded in ModelParams, >= 1
};

// Reads the pair into a Model (PixelFormat::uyvy, no Naive Bayes). Throws Error naming the file
// and line for a wrong line count, a line that is not one number, or a NaN / infinite value.
Model import_paparazzi(const std::filesystem::path& dictionary_file,
                       const std::filesystem::path& linear_map_file,
                       const PaparazziImportParams& params = {});

// The same from the files' text (what import_paparazzi does after reading them); the names are
// used in messages, and their file names in the imported params' source.
Model import_paparazzi_text(std::string_view dictionary_text, std::string_view linear_map_text,
                            const PaparazziImportParams& params, const std::string& dictionary_name,
                            const std::string& linear_map_name);

// Writes the model's dictionary and regression in the on-board format, each file atomically.
// Throws Error unless the model is valid and its pixel format is uyvy (the only one the on-board
// code reads). The Naive Bayes part and the params are not part of the on-board format.
void export_paparazzi(const Model& model, const std::filesystem::path& dictionary_file,
                      const std::filesystem::path& linear_map_file);

}  // namespace landsight
