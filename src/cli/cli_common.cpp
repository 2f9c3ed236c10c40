#include "cli/cli_common.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::cli {

void add_preset_options(CLI::App& cmd, PresetOptions& opts) {
  std::string names;
  for (const auto& n : io::preset_names()) names += (names.empty() ? "" : ", ") + n;
  cmd.add_option("--preset", opts.preset,
                 "Parameter preset: a built-in name (" + names + ") or a .toml file")
      ->capture_default_str();
  cmd.add_option("--set", opts.sets,
                 "Override one preset parameter, section.key=value (repeatable), e.g. "
                 "--set fast.threshold=30 --set fit.model=linear")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
}

io::Preset resolve_preset(const PresetOptions& opts) {
  io::Preset preset = io::load_preset(opts.preset);
  for (const auto& s : opts.sets) io::apply_override(preset, s);
  return preset;
}

Backend command_backend(std::string_view stage, const std::string& flag) {
  const BackendRequest request = flag.empty() ? default_backend_request() : parse_backend_request(flag);
  return resolve_backend(request, stage);
}

Backend stage_backend(std::string_view stage, const std::string& stage_flag, const std::string& all_flag) {
  if (!stage_flag.empty()) return resolve_backend(parse_backend_request(stage_flag), stage);
  const BackendRequest request =
      all_flag.empty() ? default_backend_request() : parse_backend_request(all_flag);
  if (request.is_auto()) return auto_backend(stage);
  const Backend wanted = *request.backend;
  if (stage_has_port(stage, wanted)) return wanted;
  require_available(wanted, stage);
  std::cerr << stage << ": no " << backend_name(wanted) << " port yet, runs scalar\n";
  return Backend::scalar;
}

std::string backend_option_help(const std::string& stages) {
  return "Backend of " + stages + ": auto (per stage the fastest port here; `landsight backends` "
         "shows the picks), scalar, sse41, avx2, avx512 (segment only), neon, opencl (default: $LANDSIGHT_BACKEND, else " +
         backend_request_name(build_default_backend()) + ")";
}

void add_output_option(CLI::App& cmd, std::string& path) {
  cmd.add_option("-o,--output", path,
                 "Write the CSV to FILE (atomically: a temporary file renamed when complete) "
                 "instead of stdout")
      ->type_name("FILE");
}

void emit(const std::string& path, const std::string& content) {
  if (path.empty()) {
    std::cout << content;
    std::cout.flush();
    if (!std::cout) throw Error("cannot write to stdout");
    return;
  }
  io::write_file_atomic(path, content);
}

void require_min_size(Shape shape, int min_side, const std::string& what, const char* why) {
  if (shape.width < min_side || shape.height < min_side) {
    throw Error(what + " is " + std::to_string(shape.width) + "x" + std::to_string(shape.height) +
                " px, smaller than the " + std::to_string(min_side) + "x" + std::to_string(min_side) +
                " px " + why);
  }
}

int min_side_for_tracking(int lk_window) { return std::max(7, lk_window); }

std::string fixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

}  // namespace landsight::cli
