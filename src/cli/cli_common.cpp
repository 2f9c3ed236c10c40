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

Backend resolve_backend(const std::string& flag) {
  if (!flag.empty()) return parse_backend(flag);
  if (auto env = backend_from_environment()) return *env;
  return Backend::scalar;
}

Backend stage_backend(std::string_view stage, const std::string& stage_flag, const std::string& all_flag) {
  if (!stage_flag.empty()) return parse_backend(stage_flag);
  const Backend wanted = resolve_backend(all_flag);
  if (stage_has_port(stage, wanted)) return wanted;
  require_available(wanted, stage);
  std::cerr << stage << ": no " << backend_name(wanted) << " port yet, runs scalar\n";
  return Backend::scalar;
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
