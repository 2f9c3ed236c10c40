#include "learn/paparazzi_format.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/atomic_write.h"
#include "landsight/error.h"

namespace landsight {
namespace {

// A whole file's text, or Error naming it.
std::string read_text(const std::filesystem::path& path, const char* what) {
  const std::string shown = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw Error(std::string(what) + " '" + shown + "': no such file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(std::string(what) + " '" + shown + "': cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(std::string(what) + " '" + shown + "': read error");
  return text;
}

// One value per line; blank lines are errors too (a line count is the only structure the files
// have, so any deviation from it must be loud). Surrounding spaces, tabs and a '\r' (files edited
// on Windows) are allowed. Lines end at '\n'; a final line needs none (as std::getline reads).
template <class T>
std::vector<T> parse_numbers(std::string_view text, const std::string& shown, const char* what) {
  std::vector<T> values;
  long number = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t nl = text.find('\n', start);
    const std::string_view line =
        text.substr(start, nl == std::string_view::npos ? std::string_view::npos : nl - start);
    start = nl == std::string_view::npos ? text.size() : nl + 1;
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    const auto last = line.find_last_not_of(" \t\r");
    const std::string where = std::string(what) + " '" + shown + "', line " + std::to_string(number);
    if (first == std::string_view::npos) throw Error(where + ": empty line (expected one number)");
    const std::string shown_value(line.substr(first, last + 1 - first));
    const char* b = line.data() + first;
    const char* e = line.data() + last + 1;
    if (*b == '+') ++b;  // from_chars does not take a leading '+'; printf-style writers may
    T value{};
    const auto [end, err] = std::from_chars(b, e, value, std::chars_format::general);
    if (err == std::errc::result_out_of_range) {
      throw Error(where + ": '" + shown_value + "' is out of range");
    }
    if (err != std::errc() || end != e) {
      throw Error(where + ": '" + shown_value + "' is not a number");
    }
    if (!std::isfinite(value)) {
      throw Error(where + ": '" + shown_value + "' is not finite (NaN or infinity)");
    }
    values.push_back(value);
  }
  return values;
}

template <class T>
void append_shortest(std::string& out, T value) {
  char text[64];
  const auto [end, err] = std::to_chars(text, text + sizeof text, value);
  if (err != std::errc()) throw Error("paparazzi export: cannot format a number");
  out.append(text, end);
  out.push_back('\n');
}

}  // namespace

Model import_paparazzi_text(std::string_view dictionary_text, std::string_view linear_map_text,
                            const PaparazziImportParams& params,
                            const std::string& dictionary_name,
                            const std::string& linear_map_name) {
  require(params.textons >= 1 && params.textons <= 65535,
          "paparazzi import: textons " + std::to_string(params.textons) + " (must be 1..65535)");
  require(params.patch_size >= 1 && params.patch_size <= 1024,
          "paparazzi import: patch_size " + std::to_string(params.patch_size) +
              " (must be 1..1024)");
  require(params.patches_per_image >= 1, "paparazzi import: patches_per_image " +
                                             std::to_string(params.patches_per_image) +
                                             " (must be >= 1)");
  constexpr int kChannels = 2;  // UYVY byte pair
  const std::size_t expected_dictionary =
      std::size_t(params.textons) * params.patch_size * params.patch_size * kChannels;
  const std::size_t expected_map = std::size_t(params.textons) + 1;

  std::vector<float> dictionary =
      parse_numbers<float>(dictionary_text, dictionary_name, "paparazzi dictionary");
  if (dictionary.size() != expected_dictionary) {
    throw Error("paparazzi dictionary '" + dictionary_name + "': " +
                std::to_string(dictionary.size()) + " lines, expected " +
                std::to_string(expected_dictionary) + " (" + std::to_string(params.textons) +
                " textons x " + std::to_string(params.patch_size) + " x " +
                std::to_string(params.patch_size) + " x 2 values)");
  }
  std::vector<double> map =
      parse_numbers<double>(linear_map_text, linear_map_name, "paparazzi linear map");
  if (map.size() != expected_map) {
    throw Error("paparazzi linear map '" + linear_map_name + "': " +
                std::to_string(map.size()) + " lines, expected " + std::to_string(expected_map) +
                " (intercept, then " + std::to_string(params.textons) + " weights)");
  }

  Model model;
  model.dictionary.format = PixelFormat::uyvy;
  model.dictionary.textons = params.textons;
  model.dictionary.patch_size = params.patch_size;
  model.dictionary.values = std::move(dictionary);
  model.regression.intercept = map[0];
  model.regression.weights.assign(map.begin() + 1, map.end());

  ModelParams& p = model.params;
  p.format = PixelFormat::uyvy;
  p.patches_per_image = params.patches_per_image;
  p.training_patches_per_image = kPaparazziPatchesPerImage;
  p.patch_budget = 200000;
  p.schedule = LearningRateSchedule::constant;
  p.alpha = 0.5;
  p.init = DictionaryInit::first_distinct;  // not recorded by the on-board files
  p.seed = 0;                               // likewise
  p.source = "imported from Paparazzi SSL files " + std::filesystem::path(dictionary_name).filename().string() + " and " +
             std::filesystem::path(linear_map_name).filename().string();
  try {
    model.validate();
  } catch (const Error& e) {
    throw Error("paparazzi import ('" + dictionary_name + "', '" +
                linear_map_name + "'): " + e.what());
  }
  return model;
}

Model import_paparazzi(const std::filesystem::path& dictionary_file,
                       const std::filesystem::path& linear_map_file,
                       const PaparazziImportParams& params) {
  const std::string dictionary = read_text(dictionary_file, "paparazzi dictionary");
  const std::string map = read_text(linear_map_file, "paparazzi linear map");
  return import_paparazzi_text(dictionary, map, params, dictionary_file.string(),
                               linear_map_file.string());
}

void export_paparazzi(const Model& model, const std::filesystem::path& dictionary_file,
                      const std::filesystem::path& linear_map_file) {
  model.validate();
  require(model.dictionary.format == PixelFormat::uyvy,
          "paparazzi export: the model's pixel format is " +
              std::string(pixel_format_name(model.dictionary.format)) +
              "; the on-board code reads uyvy only");
  require(model.regression.features == RegressionFeatures::histogram,
          "paparazzi export: the model's regression is linear in sqrt(q) (features sqrt); the "
          "on-board code applies a linear map to the histogram itself (train with "
          "ssl.features=histogram, as the ardrone2 preset does)");
  require(model.regression.target == RegressionTarget::linear,
          "paparazzi export: the model's regression learnt log(eps* + c) (target log); the "
          "on-board code takes the linear map's value as eps-hat (train with "
          "ssl.target=linear, as the ardrone2 preset does)");
  std::string dictionary;
  dictionary.reserve(model.dictionary.values.size() * 12);
  for (float v : model.dictionary.values) append_shortest(dictionary, v);
  std::string map;
  append_shortest(map, model.regression.intercept);
  for (double w : model.regression.weights) append_shortest(map, w);
  // Two files cannot be replaced together atomically; each one is, so a failure leaves either
  // file old or new, never half-written.
  write_file_atomic(dictionary_file, dictionary);
  write_file_atomic(linear_map_file, map);
}

}  // namespace landsight
