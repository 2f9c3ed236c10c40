// Built-in scenes and scene arguments (see builtin_scenes.h).
#include "synth/builtin_scenes.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "landsight/error.h"

namespace landsight::synth {
namespace {

NamedScene from_embedded(const EmbeddedFile& f) {
  return NamedScene{parse_scene(f.content, "builtin:" + std::string(f.path)),
                    "builtin:" + std::string(f.path), std::string(f.content)};
}

// "scenes/outdoor/01-meadow-cars.toml" -> "outdoor/01-meadow-cars".
std::string short_path(std::string_view path) {
  std::string s(path);
  if (s.rfind("scenes/", 0) == 0) s = s.substr(7);
  if (s.size() > 5 && s.substr(s.size() - 5) == ".toml") s.resize(s.size() - 5);
  return s;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read scene file '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::vector<NamedScene> builtin_evaluation_scenes() {
  std::vector<NamedScene> out;
  for (const EmbeddedFile& f : landsight_embedded_scenes()) {
    const std::string p(f.path);
    if (p.rfind("scenes/outdoor/", 0) == 0 || p.rfind("scenes/indoor/", 0) == 0) {
      out.push_back(from_embedded(f));
    }
  }
  return out;
}

std::vector<NamedScene> builtin_hard_scenes() {
  std::vector<NamedScene> out;
  for (const EmbeddedFile& f : landsight_embedded_scenes()) {
    if (std::string(f.path).rfind("scenes/hard/", 0) == 0) out.push_back(from_embedded(f));
  }
  return out;
}

NamedScene builtin_scene(std::string_view name) {
  std::string names;
  for (const EmbeddedFile& f : landsight_embedded_scenes()) {
    const std::string shortp = short_path(f.path);
    const Scene scene = parse_scene(f.content, "builtin:" + std::string(f.path));
    if (name == f.path || name == shortp || name == scene.name) return from_embedded(f);
    names += (names.empty() ? "" : ", ") + scene.name;
  }
  throw Error("no scene '" + std::string(name) + "': not a file, a folder or a built-in scene (" +
              names + ")");
}

std::vector<NamedScene> resolve_scenes(std::string_view what) {
  namespace fs = std::filesystem;
  const fs::path p{std::string(what)};
  std::vector<NamedScene> out;
  if (fs::is_directory(p)) {
    for (const fs::path& f : scene_files(p)) {
      const std::string text = read_text(f);
      out.push_back(NamedScene{parse_scene(text, f.string()), f.string(), text});
    }
    if (out.empty()) throw Error("folder '" + p.string() + "' holds no scene files (*.toml)");
    return out;
  }
  if (fs::is_regular_file(p)) {
    const std::string text = read_text(p);
    out.push_back(NamedScene{parse_scene(text, p.string()), p.string(), text});
    return out;
  }
  if (what.find('/') != std::string_view::npos && what.find(".toml") != std::string_view::npos) {
    // Looks like a path: say it is missing rather than listing built-in names.
    try {
      return {builtin_scene(what)};
    } catch (const Error&) {
      throw Error("scene file '" + p.string() + "' does not exist");
    }
  }
  out.push_back(builtin_scene(what));
  return out;
}

}  // namespace landsight::synth
