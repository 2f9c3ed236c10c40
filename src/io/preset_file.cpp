#include "io/preset_file.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <variant>

#include <toml++/toml.h>

#include "core/embedded_files.h"
#include "landsight/error.h"

namespace landsight::io {
namespace {

using Value = std::variant<std::int64_t, double, bool, std::string>;
enum class Kind { integer, real, boolean, text };

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::integer: return "an integer";
    case Kind::real: return "a number";
    case Kind::boolean: return "true or false";
    case Kind::text: return "a string";
  }
  return "?";
}

// One table drives the TOML loader, the --set overrides and the list of keys, so a parameter
// added here is accepted everywhere at once.
struct Param {
  const char* section;  // "" for top-level keys
  const char* key;
  Kind kind;
  std::function<void(Preset&, const Value&)> set;
};

int to_int(const Value& v, const std::string& key) {
  const auto i = std::get<std::int64_t>(v);
  if (i < std::numeric_limits<int>::min() || i > std::numeric_limits<int>::max()) {
    throw Error(key + " = " + std::to_string(i) + " is out of range");
  }
  return static_cast<int>(i);
}

// Seeds are uint64 in the structs, but TOML integers are signed: negative ones are refused
// rather than wrapped.
std::uint64_t to_seed(const Value& v, const std::string& key) {
  const auto i = std::get<std::int64_t>(v);
  if (i < 0) throw Error(key + " = " + std::to_string(i) + " is out of range (must be >= 0)");
  return static_cast<std::uint64_t>(i);
}

// The loop's checks (SslParams::validate names the field without its section).
void validate_ssl(const SslParams& s) {
  try {
    s.validate();
  } catch (const Error& e) {
    throw Error(std::string("[ssl]: ") + e.what());
  }
}

const std::vector<Param>& params() {
  static const std::vector<Param> table = {
      {"", "name", Kind::text, [](Preset& p, const Value& v) { p.name = std::get<std::string>(v); }},
      {"", "description", Kind::text,
       [](Preset& p, const Value& v) { p.description = std::get<std::string>(v); }},
      {"fast", "threshold", Kind::integer,
       [](Preset& p, const Value& v) { p.fast.threshold = to_int(v, "fast.threshold"); }},
      {"fast", "nonmax", Kind::boolean, [](Preset& p, const Value& v) { p.fast.nonmax = std::get<bool>(v); }},
      {"select", "min_distance", Kind::real,
       [](Preset& p, const Value& v) { p.select.min_distance = std::get<double>(v); }},
      {"select", "max_corners", Kind::integer,
       [](Preset& p, const Value& v) { p.select.max_corners = to_int(v, "select.max_corners"); }},
      {"select", "grid_cols", Kind::integer,
       [](Preset& p, const Value& v) { p.select.grid_cols = to_int(v, "select.grid_cols"); }},
      {"select", "grid_rows", Kind::integer,
       [](Preset& p, const Value& v) { p.select.grid_rows = to_int(v, "select.grid_rows"); }},
      {"lk", "window", Kind::integer, [](Preset& p, const Value& v) { p.lk.window = to_int(v, "lk.window"); }},
      {"lk", "levels", Kind::integer, [](Preset& p, const Value& v) { p.lk.levels = to_int(v, "lk.levels"); }},
      {"lk", "max_iterations", Kind::integer,
       [](Preset& p, const Value& v) { p.lk.max_iterations = to_int(v, "lk.max_iterations"); }},
      {"lk", "epsilon", Kind::real, [](Preset& p, const Value& v) { p.lk.epsilon = std::get<double>(v); }},
      {"lk", "min_eigenvalue", Kind::real,
       [](Preset& p, const Value& v) { p.lk.min_eigenvalue = std::get<double>(v); }},
      {"lk", "max_points", Kind::integer,
       [](Preset& p, const Value& v) { p.lk.max_points = to_int(v, "lk.max_points"); }},
      {"fit", "model", Kind::text,
       [](Preset& p, const Value& v) { p.fit.model = parse_flow_model(std::get<std::string>(v)); }},
      {"fit", "hypotheses", Kind::integer,
       [](Preset& p, const Value& v) { p.fit.hypotheses = to_int(v, "fit.hypotheses"); }},
      {"fit", "inlier_threshold", Kind::real,
       [](Preset& p, const Value& v) { p.fit.inlier_threshold = std::get<double>(v); }},
      {"fit", "max_points", Kind::integer,
       [](Preset& p, const Value& v) { p.fit.max_points = to_int(v, "fit.max_points"); }},
      {"camera", "fx", Kind::real, [](Preset& p, const Value& v) { p.camera.fx = std::get<double>(v); }},
      {"camera", "fy", Kind::real, [](Preset& p, const Value& v) { p.camera.fy = std::get<double>(v); }},
      {"camera", "cx", Kind::real, [](Preset& p, const Value& v) { p.camera.cx = std::get<double>(v); }},
      {"camera", "cy", Kind::real, [](Preset& p, const Value& v) { p.camera.cy = std::get<double>(v); }},
      {"camera", "fps", Kind::real, [](Preset& p, const Value& v) { p.fps = std::get<double>(v); }},
      {"threshold", "dh", Kind::real, [](Preset& p, const Value& v) { p.threshold.dh = std::get<double>(v); }},
      // [ssl]: SslParams, with the nested dictionary / regression / Naive Bayes fields flat.
      {"ssl", "texton_patches", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.texton_patches = to_int(v, "ssl.texton_patches"); }},
      {"ssl", "judge", Kind::text,
       [](Preset& p, const Value& v) {
         const std::string& name = std::get<std::string>(v);
         if (name != "sampled" && name != "every_position") {
           throw Error("ssl.judge = '" + name + "' (valid: sampled, every_position)");
         }
         p.ssl.judge_every_position = name == "every_position";
       }},
      {"ssl", "dictionary_frames", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary_frames = to_int(v, "ssl.dictionary_frames"); }},
      {"ssl", "min_samples", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.min_samples = to_int(v, "ssl.min_samples"); }},
      {"ssl", "retrain_interval", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.retrain_interval = to_int(v, "ssl.retrain_interval"); }},
      {"ssl", "holdout_fraction", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.holdout_fraction = std::get<double>(v); }},
      {"ssl", "max_nrmse", Kind::real, [](Preset& p, const Value& v) { p.ssl.max_nrmse = std::get<double>(v); }},
      {"ssl", "max_entropy", Kind::real, [](Preset& p, const Value& v) { p.ssl.max_entropy = std::get<double>(v); }},
      {"ssl", "max_novelty", Kind::real, [](Preset& p, const Value& v) { p.ssl.max_novelty = std::get<double>(v); }},
      {"ssl", "entropy_frames", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.entropy_frames = to_int(v, "ssl.entropy_frames"); }},
      {"ssl", "min_speed", Kind::real, [](Preset& p, const Value& v) { p.ssl.min_speed = std::get<double>(v); }},
      {"ssl", "fixed_threshold", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.fixed_threshold = std::get<double>(v); }},
      {"ssl", "min_threshold", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.min_threshold = std::get<double>(v); }},
      {"ssl", "flow_in_appearance", Kind::boolean,
       [](Preset& p, const Value& v) { p.ssl.flow_in_appearance = std::get<bool>(v); }},
      {"ssl", "calibrate_threshold", Kind::boolean,
       [](Preset& p, const Value& v) { p.ssl.calibrate_threshold = std::get<bool>(v); }},
      {"ssl", "ground_scale", Kind::boolean,
       [](Preset& p, const Value& v) { p.ssl.ground_scale = std::get<bool>(v); }},
      {"ssl", "grid_rows", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.grid_rows = to_int(v, "ssl.grid_rows"); }},
      {"ssl", "grid_cols", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.grid_cols = to_int(v, "ssl.grid_cols"); }},
      {"ssl", "seed", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.seed = to_seed(v, "ssl.seed"); }},
      {"ssl", "format", Kind::text,
       [](Preset& p, const Value& v) { p.ssl.dictionary.format = parse_pixel_format(std::get<std::string>(v)); }},
      {"ssl", "textons", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary.textons = to_int(v, "ssl.textons"); }},
      {"ssl", "patch_size", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary.patch_size = to_int(v, "ssl.patch_size"); }},
      {"ssl", "patches_per_image", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary.patches_per_image = to_int(v, "ssl.patches_per_image"); }},
      {"ssl", "patch_budget", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary.patch_budget = std::get<std::int64_t>(v); }},
      {"ssl", "schedule", Kind::text,
       [](Preset& p, const Value& v) {
         p.ssl.dictionary.schedule = parse_learning_rate_schedule(std::get<std::string>(v));
       }},
      {"ssl", "alpha", Kind::real, [](Preset& p, const Value& v) { p.ssl.dictionary.alpha = std::get<double>(v); }},
      {"ssl", "half_life", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.dictionary.half_life = std::get<double>(v); }},
      {"ssl", "init", Kind::text,
       [](Preset& p, const Value& v) { p.ssl.dictionary.init = parse_dictionary_init(std::get<std::string>(v)); }},
      {"ssl", "dictionary_seed", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.dictionary.seed = to_seed(v, "ssl.dictionary_seed"); }},
      {"ssl", "ridge", Kind::real, [](Preset& p, const Value& v) { p.ssl.regression.ridge = std::get<double>(v); }},
      {"ssl", "features", Kind::text,
       [](Preset& p, const Value& v) {
         p.ssl.regression.features = parse_regression_features(std::get<std::string>(v));
       }},
      {"ssl", "target", Kind::text,
       [](Preset& p, const Value& v) {
         p.ssl.regression.target = parse_regression_target(std::get<std::string>(v));
       }},
      {"ssl", "grid_neighbour_weight", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.grid_neighbour_weight = std::get<double>(v); }},
      {"ssl", "naive_bayes_density", Kind::text,
       [](Preset& p, const Value& v) {
         p.ssl.naive_bayes.density = parse_naive_bayes_density(std::get<std::string>(v));
       }},
      {"ssl", "naive_bayes_bins", Kind::integer,
       [](Preset& p, const Value& v) { p.ssl.naive_bayes.histogram_bins = to_int(v, "ssl.naive_bayes_bins"); }},
      {"ssl", "variance_floor_fraction", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.naive_bayes.variance_floor_fraction = std::get<double>(v); }},
      {"ssl", "min_variance", Kind::real,
       [](Preset& p, const Value& v) { p.ssl.naive_bayes.min_variance = std::get<double>(v); }},
      {"segment", "window", Kind::integer,
       [](Preset& p, const Value& v) { p.segment.window = to_int(v, "segment.window"); }},
      {"segment", "stride", Kind::integer,
       [](Preset& p, const Value& v) { p.segment.stride = to_int(v, "segment.stride"); }},
      {"segment", "patches", Kind::integer,
       [](Preset& p, const Value& v) { p.segment.patches = to_int(v, "segment.patches"); }},
      {"segment", "mode", Kind::text,
       [](Preset& p, const Value& v) { p.segment.mode = parse_segment_mode(std::get<std::string>(v)); }},
      {"segment", "seed", Kind::integer,
       [](Preset& p, const Value& v) { p.segment.seed = to_seed(v, "segment.seed"); }},
  };
  return table;
}

std::string full_key(const Param& p) {
  return std::string(p.section).empty() ? std::string(p.key) : std::string(p.section) + "." + p.key;
}

const Param* find_param(std::string_view section, std::string_view key) {
  for (const auto& p : params())
    if (section == p.section && key == p.key) return &p;
  return nullptr;
}

std::string keys_of_section(std::string_view section) {
  std::string out;
  for (const auto& p : params())
    if (section == p.section) out += (out.empty() ? "" : ", ") + std::string(p.key);
  return out;
}

std::string known_sections() {
  std::vector<std::string> names;
  for (const auto& p : params())
    if (*p.section && std::find(names.begin(), names.end(), p.section) == names.end())
      names.emplace_back(p.section);
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// A TOML node converted to the parameter's kind; integers are accepted for real parameters
// (writing "fx = 343" must not be an error).
Value value_from_toml(const toml::node& node, const Param& p, const std::string& where) {
  const std::string key = full_key(p);
  switch (p.kind) {
    case Kind::integer:
      if (auto v = node.value_exact<std::int64_t>()) return *v;
      break;
    case Kind::real:
      if (auto v = node.value_exact<double>()) return *v;
      if (auto v = node.value_exact<std::int64_t>()) return static_cast<double>(*v);
      break;
    case Kind::boolean:
      if (auto v = node.value_exact<bool>()) return *v;
      break;
    case Kind::text:
      if (auto v = node.value_exact<std::string>()) return *v;
      break;
  }
  throw Error(where + ": '" + key + "' must be " + kind_name(p.kind));
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

Value value_from_text(std::string_view text, const Param& p) {
  const std::string key = full_key(p);
  const std::string bad = "--set " + key + "=" + std::string(text) + ": the value must be " + kind_name(p.kind);
  switch (p.kind) {
    case Kind::integer: {
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) throw Error(bad);
      return v;
    }
    case Kind::real: {
      double v = 0;
      std::string_view t = text;
      if (!t.empty() && t.front() == '+') t.remove_prefix(1);
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
      if (ec != std::errc() || ptr != t.data() + t.size() || t.empty()) throw Error(bad);
      if (!std::isfinite(v)) throw Error("--set " + key + "=" + std::string(text) + ": the value must be finite");
      return v;
    }
    case Kind::boolean: {
      const std::string l = lower(text);
      if (l == "true" || l == "1" || l == "yes" || l == "on") return true;
      if (l == "false" || l == "0" || l == "no" || l == "off") return false;
      throw Error(bad + " (true/false, 1/0, yes/no, on/off)");
    }
    case Kind::text: {
      // Allow TOML-style quotes so that a value can be copied from a preset file.
      std::string_view t = text;
      if (t.size() >= 2 && (t.front() == '"' || t.front() == '\'') && t.back() == t.front()) {
        t = t.substr(1, t.size() - 2);
      }
      return std::string(t);
    }
  }
  throw Error(bad);
}

void set_checked(Preset& preset, const Param& p, const Value& v, const std::string& where) {
  try {
    p.set(preset, v);
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
}

}  // namespace

void Preset::validate() const {
  fast.validate();
  select.validate();
  lk.validate();
  fit.validate();
  camera.validate();
  threshold.validate();
  validate_ssl(ssl_params());
  try {
    segment.validate();
  } catch (const Error& e) {
    throw Error(std::string("[segment]: ") + e.what());
  }
  if (segment.window < ssl.dictionary.patch_size) {
    throw Error("segment.window = " + std::to_string(segment.window) +
                " is invalid: must be >= ssl.patch_size (" + std::to_string(ssl.dictionary.patch_size) + ")");
  }
  if (!(std::isfinite(fps) && fps > 0 && fps <= 100000)) {
    std::ostringstream msg;
    msg << "camera.fps = " << fps << " is invalid: must be > 0 frames/s";
    throw Error(msg.str());
  }
}

SslParams Preset::ssl_params() const {
  SslParams s = ssl;
  s.threshold = threshold;
  return s;
}

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& f : landsight_embedded_presets()) {
    std::filesystem::path p(f.path);
    names.push_back(p.stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> preset_keys() {
  std::vector<std::string> keys;
  for (const auto& p : params()) keys.push_back(full_key(p));
  return keys;
}

Preset parse_preset(std::string_view toml_text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw Error("preset '" + source + "', line " + std::to_string(begin.line) + ", column " +
                std::to_string(begin.column) + ": " + std::string(e.description()));
  }
  Preset preset;
  const std::string where = "preset '" + source + "'";
  for (const auto& [key, node] : root) {
    const std::string_view k = key.str();
    if (const toml::table* section = node.as_table()) {
      bool known_section = false;
      for (const auto& p : params()) known_section |= (k == p.section);
      if (!known_section) {
        throw Error(where + ": unknown section [" + std::string(k) + "] (valid: " + known_sections() + ")");
      }
      for (const auto& [sub_key, sub_node] : *section) {
        const Param* p = find_param(k, sub_key.str());
        if (p == nullptr) {
          throw Error(where + ": unknown key '" + std::string(k) + "." + std::string(sub_key.str()) +
                      "' (valid in [" + std::string(k) + "]: " + keys_of_section(k) + ")");
        }
        set_checked(preset, *p, value_from_toml(sub_node, *p, where), where);
      }
    } else {
      const Param* p = find_param("", k);
      if (p == nullptr) {
        throw Error(where + ": unknown key '" + std::string(k) + "' (valid at the top: " +
                    keys_of_section("") + "; sections: " + known_sections() + ")");
      }
      set_checked(preset, *p, value_from_toml(node, *p, where), where);
    }
  }
  try {
    preset.validate();
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  return preset;
}

Preset load_preset(std::string_view name_or_path) {
  const std::string arg(name_or_path);
  require(!arg.empty(), "preset name is empty");
  const bool is_path = arg.find('/') != std::string::npos ||
                       (arg.size() > 5 && arg.compare(arg.size() - 5, 5, ".toml") == 0);
  if (!is_path) {
    for (const auto& f : landsight_embedded_presets()) {
      if (std::filesystem::path(f.path).stem().string() == arg) {
        Preset p = parse_preset(f.content, std::string(f.path));
        if (p.name.empty()) p.name = arg;
        return p;
      }
    }
    std::string known;
    for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
    throw Error("unknown preset '" + arg + "' (built in: " + known + "; or give a path to a .toml file)");
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(arg, ec)) {
    throw Error("cannot read preset '" + arg + "': no such file");
  }
  std::ifstream in(arg, std::ios::binary);
  if (!in) throw Error("cannot read preset '" + arg + "': unreadable");
  std::ostringstream text;
  text << in.rdbuf();
  Preset p = parse_preset(text.str(), arg);
  if (p.name.empty()) p.name = std::filesystem::path(arg).stem().string();
  return p;
}

void apply_override(Preset& preset, std::string_view assignment) {
  const std::string shown(assignment);
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    throw Error("--set '" + shown + "': expected section.key=value, e.g. fast.threshold=30");
  }
  const std::string_view lhs = trim(assignment.substr(0, eq));
  const std::string_view rhs = trim(assignment.substr(eq + 1));
  if (lhs.empty()) throw Error("--set '" + shown + "': the key is empty (expected section.key=value)");
  if (rhs.empty()) throw Error("--set '" + shown + "': the value is empty");
  const std::size_t dot = lhs.find('.');
  const std::string_view section = dot == lhs.npos ? std::string_view() : lhs.substr(0, dot);
  const std::string_view key = dot == lhs.npos ? lhs : lhs.substr(dot + 1);
  const Param* p = find_param(section, key);
  if (p == nullptr) {
    std::string valid;
    for (const auto& k : preset_keys()) valid += (valid.empty() ? "" : ", ") + k;
    throw Error("--set: unknown key '" + std::string(lhs) + "' (valid: " + valid + ")");
  }
  const Value v = value_from_text(rhs, *p);
  set_checked(preset, *p, v, "--set " + std::string(lhs));
}

FlowConfig flow_config(const Preset& preset) {
  FlowConfig config;
  config.fast = preset.fast;
  config.select = preset.select;
  config.lk = preset.lk;
  config.fit = preset.fit;
  config.camera = preset.camera;
  return config;
}

}  // namespace landsight::io
