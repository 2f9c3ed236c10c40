// Scene files: a strict TOML reader (every key is known, every value checked) and the range
// checks of Scene::validate. Messages name the file (or the scene) and the key as it is written
// in the file, e.g. "scene 'meadow.toml': obstacle[2].height = -1 must be > 0 m"; indices of
// [[obstacle]] and [[flight.segment]] entries count from 0 in the order of the file.
#include "synth/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <system_error>

#include <toml++/toml.h>

#include "landsight/error.h"
#include "synth/texture.h"

namespace landsight::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kReferenceFx = 343.1211;  // the ardrone2 preset, 320 px wide
constexpr double kReferenceFy = 348.5053;
constexpr int kReferenceWidth = 320;
constexpr std::size_t kMaxObstacles = 255;  // surface ids are 8-bit, 0 = ground

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

std::string join(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

std::string indexed(std::string_view base, std::size_t i) {
  return std::string(base) + "[" + std::to_string(i) + "]";
}

// Reads one TOML table: typed getters that name the full key on a type error, and a check that
// the table holds no key outside an allowed list.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix, const std::string& where)
      : table_(table), prefix_(std::move(prefix)), where_(where) {}

  std::string key(std::string_view k) const {
    return prefix_.empty() ? std::string(k) : prefix_ + "." + std::string(k);
  }

  void only(const std::vector<std::string_view>& allowed, std::string_view context = {}) const {
    for (const auto& [k, node] : table_) {
      const std::string_view name = k.str();
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        std::string msg = where_ + ": unknown key '" + key(name) + "'";
        if (!context.empty()) msg += " " + std::string(context);
        msg += " (valid: " + join(allowed) + ")";
        throw Error(msg);
      }
    }
  }

  bool has(std::string_view k) const { return table_.contains(k); }

  [[noreturn]] void missing(std::string_view k) const {
    throw Error(where_ + ": missing required key '" + key(k) + "'");
  }

  std::optional<double> real(std::string_view k) const {
    const toml::node* n = table_.get(k);
    if (n == nullptr) return std::nullopt;
    return number(*n, key(k));
  }
  double real_or(std::string_view k, double fallback) const { return real(k).value_or(fallback); }
  double required_real(std::string_view k) const {
    if (auto v = real(k)) return *v;
    missing(k);
  }

  std::optional<std::int64_t> integer(std::string_view k) const {
    const toml::node* n = table_.get(k);
    if (n == nullptr) return std::nullopt;
    if (auto v = n->value_exact<std::int64_t>()) return *v;
    throw Error(where_ + ": '" + key(k) + "' must be an integer");
  }

  std::optional<std::string> text(std::string_view k) const {
    const toml::node* n = table_.get(k);
    if (n == nullptr) return std::nullopt;
    if (auto v = n->value_exact<std::string>()) return *v;
    throw Error(where_ + ": '" + key(k) + "' must be a string");
  }
  std::string required_text(std::string_view k) const {
    if (auto v = text(k)) return *v;
    missing(k);
  }

  // An array of exactly `n` numbers.
  std::optional<std::vector<double>> reals(std::string_view k, std::size_t n) const {
    const toml::node* node = table_.get(k);
    if (node == nullptr) return std::nullopt;
    const toml::array* a = node->as_array();
    if (a == nullptr || a->size() != n) {
      throw Error(where_ + ": '" + key(k) + "' must be an array of " + std::to_string(n) +
                  " numbers");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(number((*a)[i], indexed(key(k), i)));
    return out;
  }
  std::vector<double> required_reals(std::string_view k, std::size_t n) const {
    if (auto v = reals(k, n)) return *v;
    missing(k);
  }

  const toml::table* table(std::string_view k) const {
    const toml::node* n = table_.get(k);
    if (n == nullptr) return nullptr;
    if (const toml::table* t = n->as_table()) return t;
    throw Error(where_ + ": '" + key(k) + "' must be a table ([" + key(k) + "])");
  }

  // An array of tables ([[k]]), each checked to be a table.
  std::vector<const toml::table*> tables(std::string_view k) const {
    std::vector<const toml::table*> out;
    const toml::node* n = table_.get(k);
    if (n == nullptr) return out;
    const toml::array* a = n->as_array();
    if (a == nullptr) {
      throw Error(where_ + ": '" + key(k) + "' must be an array of tables ([[" + key(k) + "]])");
    }
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = (*a)[i].as_table();
      if (t == nullptr) {
        throw Error(where_ + ": '" + indexed(key(k), i) + "' must be a table ([[" + key(k) +
                    "]])");
      }
      out.push_back(t);
    }
    return out;
  }

 private:
  // Integers are accepted where numbers are ("height = 2" must not be an error).
  double number(const toml::node& n, const std::string& full_key) const {
    if (auto v = n.value_exact<double>()) return *v;
    if (auto v = n.value_exact<std::int64_t>()) return static_cast<double>(*v);
    throw Error(where_ + ": '" + full_key + "' must be a number");
  }

  const toml::table& table_;
  std::string prefix_;
  const std::string& where_;
};

int to_int(std::int64_t v, const std::string& where, const std::string& key) {
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw Error(where + ": " + key + " = " + std::to_string(v) + " is out of range");
  }
  return static_cast<int>(v);
}

// Principal point scaling that keeps the same field of view: pixel centres are at integers, so
// the image spans [-0.5, width - 0.5]. Negative (= centre) stays negative.
double scale_centre(double c, double s) { return c < 0 ? c : (c + 0.5) * s - 0.5; }

void check(bool ok, const std::string& where, const std::string& key, double value,
           const char* rule) {
  if (!ok) throw Error(where + ": " + key + " = " + fmt(value) + " " + rule);
}

void check_texture(const std::string& where, const std::string& key, const std::string& name) {
  try {
    catalogue_entry(name);
  } catch (const Error& e) {
    throw Error(where + ": " + key + " = \"" + name + "\": " + e.what());
  }
}

bool finite(double v) { return std::isfinite(v); }

void validate_scene(const Scene& s, const std::string& where) {
  if (s.name.empty()) throw Error(where + ": name must not be empty");
  if (s.environment != "outdoor" && s.environment != "indoor") {
    throw Error(where + ": environment = \"" + s.environment +
                "\" is not allowed (valid: \"outdoor\", \"indoor\")");
  }
  check(finite(s.fps) && s.fps > 0 && s.fps <= 10000, where, "fps", s.fps,
        "must be in (0, 10000] frames/s");
  check(s.image.width >= 16 && s.image.width <= 8192, where, "width", s.image.width,
        "must be in [16, 8192] px");
  check(s.image.height >= 16 && s.image.height <= 8192, where, "height", s.image.height,
        "must be in [16, 8192] px");
  check(finite(s.camera.fx) && s.camera.fx > 0, where, "camera.fx", s.camera.fx, "must be > 0 px");
  check(finite(s.camera.fy) && s.camera.fy > 0, where, "camera.fy", s.camera.fy, "must be > 0 px");
  check(finite(s.camera.cx) && s.camera.cx < s.image.width, where, "camera.cx", s.camera.cx,
        "must be finite and inside the image (negative = centre)");
  check(finite(s.camera.cy) && s.camera.cy < s.image.height, where, "camera.cy", s.camera.cy,
        "must be finite and inside the image (negative = centre)");
  check_texture(where, "ground.texture", s.ground_texture);
  check(finite(s.ground_texel) && s.ground_texel > 0, where, "ground.texel", s.ground_texel,
        "must be > 0 m");
  if (s.obstacles.size() > kMaxObstacles) {
    throw Error(where + ": " + std::to_string(s.obstacles.size()) + " obstacles, at most " +
                std::to_string(kMaxObstacles) + " are allowed");
  }
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const Obstacle& o = s.obstacles[i];
    const std::string k = indexed("obstacle", i);
    check(finite(o.x), where, k + ".x", o.x, "must be finite");
    check(finite(o.y), where, k + ".y", o.y, "must be finite");
    check(finite(o.height) && o.height > 0, where, k + ".height", o.height, "must be > 0 m");
    if (o.shape == ObstacleShape::box) {
      check(finite(o.size_x) && o.size_x > 0, where, k + ".size[0]", o.size_x, "must be > 0 m");
      check(finite(o.size_y) && o.size_y > 0, where, k + ".size[1]", o.size_y, "must be > 0 m");
      check(finite(o.yaw), where, k + ".yaw", o.yaw / kDeg, "must be finite (deg)");
    } else {
      check(finite(o.radius) && o.radius > 0, where, k + ".radius", o.radius, "must be > 0 m");
    }
    check_texture(where, k + ".top", o.top_texture);
    check_texture(where, k + ".side", o.side_texture);
    check(finite(o.texel) && o.texel > 0, where, k + ".texel", o.texel, "must be > 0 m");
  }
  const FlightPlan& f = s.flight;
  check(finite(f.start_x), where, "flight.start[0]", f.start_x, "must be finite");
  check(finite(f.start_y), where, "flight.start[1]", f.start_y, "must be finite");
  check(finite(f.start_z) && f.start_z > 0, where, "flight.start[2]", f.start_z,
        "must be > 0 m (height above the ground)");
  check(finite(f.yaw), where, "flight.yaw", f.yaw / kDeg, "must be finite (deg)");
  check(finite(f.yaw_rate), where, "flight.yaw_rate", f.yaw_rate / kDeg, "must be finite (deg/s)");
  check(finite(f.wobble) && f.wobble >= 0 && f.wobble <= 30 * kDeg, where, "flight.wobble",
        f.wobble / kDeg, "must be in [0, 30] deg");
  check(finite(f.wobble_period) && f.wobble_period > 0, where, "flight.wobble_period",
        f.wobble_period, "must be > 0 s");
  if (f.segments.empty()) {
    throw Error(where + ": the flight needs at least one [[flight.segment]]");
  }
  for (std::size_t i = 0; i < f.segments.size(); ++i) {
    const FlightSegment& g = f.segments[i];
    const std::string k = indexed("flight.segment", i);
    if (g.kind == SegmentKind::hover) {
      check(finite(g.duration) && g.duration > 0, where, k + ".duration", g.duration,
            "must be > 0 s");
      continue;
    }
    check(finite(g.speed) && g.speed > 0, where, k + ".speed", g.speed, "must be > 0 m/s");
    if (g.kind == SegmentKind::pass || g.kind == SegmentKind::move) {
      check(finite(g.to_x), where, k + ".to[0]", g.to_x, "must be finite");
      check(finite(g.to_y), where, k + ".to[1]", g.to_y, "must be finite");
    }
    if (g.kind == SegmentKind::vertical) {
      check(finite(g.to_z) && g.to_z > 0, where, k + ".to", g.to_z,
            "must be > 0 m (height above the ground)");
    }
    if (g.kind == SegmentKind::move) {
      check(finite(g.to_z) && g.to_z > 0, where, k + ".to[2]", g.to_z,
            "must be > 0 m (height above the ground)");
    }
  }
  check(s.render.supersample >= 1 && s.render.supersample <= 4, where, "render.supersample",
        s.render.supersample, "must be in [1, 4]");
  check(finite(s.render.noise) && s.render.noise >= 0, where, "render.noise", s.render.noise,
        "must be >= 0 grey levels");
  check(finite(s.render.blur) && s.render.blur >= 0 && s.render.blur <= 20, where, "render.blur",
        s.render.blur, "must be in [0, 20] px");
  check(finite(s.detect.dh) && s.detect.dh > 0, where, "detect.dh", s.detect.dh, "must be > 0 m");
  check(finite(s.detect.min_fraction) && s.detect.min_fraction > 0 && s.detect.min_fraction <= 1,
        where, "detect.min_fraction", s.detect.min_fraction, "must be in (0, 1]");
  check(finite(s.detect.min_threshold) && s.detect.min_threshold >= 0, where,
        "detect.min_threshold", s.detect.min_threshold, "must be >= 0 px/frame");
}

Obstacle read_obstacle(const toml::table& t, std::size_t index, const std::string& where) {
  const TableReader r(t, indexed("obstacle", index), where);
  Obstacle o;
  const std::string shape = r.required_text("shape");
  if (shape == "box") {
    o.shape = ObstacleShape::box;
    r.only({"shape", "name", "x", "y", "size", "height", "yaw", "top", "side", "texel"},
           "for shape \"box\"");
    const std::vector<double> size = r.required_reals("size", 2);
    o.size_x = size[0];
    o.size_y = size[1];
    o.yaw = r.real_or("yaw", 0.0) * kDeg;
  } else if (shape == "cylinder") {
    o.shape = ObstacleShape::cylinder;
    r.only({"shape", "name", "x", "y", "radius", "height", "top", "side", "texel"},
           "for shape \"cylinder\"");
    o.radius = r.required_real("radius");
  } else {
    throw Error(where + ": " + r.key("shape") + " = \"" + shape +
                "\" is not allowed (valid: \"box\", \"cylinder\")");
  }
  o.name = r.text("name").value_or(shape + " " + std::to_string(index));
  o.x = r.required_real("x");
  o.y = r.required_real("y");
  o.height = r.required_real("height");
  o.top_texture = r.text("top").value_or("metal");
  o.side_texture = r.text("side").value_or(o.top_texture);
  o.texel = r.real_or("texel", o.texel);
  return o;
}

FlightSegment read_segment(const toml::table& t, std::size_t index, const std::string& where) {
  const TableReader r(t, indexed("flight.segment", index), where);
  FlightSegment g;
  const std::string kind = r.required_text("kind");
  if (kind == "hover") {
    g.kind = SegmentKind::hover;
    r.only({"kind", "duration"}, "for kind \"hover\"");
    g.duration = r.real_or("duration", g.duration);
    return g;
  }
  if (kind == "pass") {
    g.kind = SegmentKind::pass;
    r.only({"kind", "to", "speed"}, "for kind \"pass\"");
    const std::vector<double> to = r.required_reals("to", 2);
    g.to_x = to[0];
    g.to_y = to[1];
  } else if (kind == "vertical") {
    g.kind = SegmentKind::vertical;
    r.only({"kind", "to", "speed"}, "for kind \"vertical\"");
    g.to_z = r.required_real("to");
  } else if (kind == "move") {
    g.kind = SegmentKind::move;
    r.only({"kind", "to", "speed"}, "for kind \"move\"");
    const std::vector<double> to = r.required_reals("to", 3);
    g.to_x = to[0];
    g.to_y = to[1];
    g.to_z = to[2];
  } else {
    throw Error(where + ": " + r.key("kind") + " = \"" + kind +
                "\" is not allowed (valid: \"pass\", \"hover\", \"vertical\", \"move\")");
  }
  g.speed = r.real_or("speed", g.speed);
  return g;
}

Scene read_scene(const toml::table& root, const std::string& where) {
  const TableReader top(root, "", where);
  top.only({"name", "environment", "description", "fps", "width", "height", "seed", "camera",
            "ground", "obstacle", "flight", "render", "detect"});
  Scene s;
  s.name = top.required_text("name");
  s.environment = top.required_text("environment");
  s.description = top.text("description").value_or("");
  s.fps = top.real_or("fps", s.fps);
  if (auto w = top.integer("width")) s.image.width = to_int(*w, where, "width");
  if (auto h = top.integer("height")) s.image.height = to_int(*h, where, "height");
  if (auto seed = top.integer("seed")) {
    if (*seed < 0) throw Error(where + ": seed = " + std::to_string(*seed) + " must be >= 0");
    s.seed = static_cast<std::uint64_t>(*seed);
  }

  // Camera: given for reference_width pixels (default 320, the width of the ardrone2 values),
  // scaled to the scene's width.
  double fx = kReferenceFx, fy = kReferenceFy, cx = -1.0, cy = -1.0;
  int reference_width = kReferenceWidth;
  if (const toml::table* cam = top.table("camera")) {
    const TableReader r(*cam, "camera", where);
    r.only({"fx", "fy", "cx", "cy", "reference_width"});
    fx = r.real_or("fx", fx);
    fy = r.real_or("fy", fy);
    cx = r.real_or("cx", cx);
    cy = r.real_or("cy", cy);
    if (auto w = r.integer("reference_width")) {
      reference_width = to_int(*w, where, "camera.reference_width");
      if (reference_width <= 0) {
        throw Error(where + ": camera.reference_width = " + std::to_string(reference_width) +
                    " must be > 0 px");
      }
    }
  }
  const double scale = static_cast<double>(s.image.width) / reference_width;
  s.camera.fx = fx * scale;
  s.camera.fy = fy * scale;
  s.camera.cx = scale_centre(cx, scale);
  s.camera.cy = scale_centre(cy, scale);

  const toml::table* ground = top.table("ground");
  if (ground == nullptr) top.missing("ground.texture");
  {
    const TableReader r(*ground, "ground", where);
    r.only({"texture", "texel"});
    s.ground_texture = r.required_text("texture");
    s.ground_texel = r.real_or("texel", s.ground_texel);
  }

  const std::vector<const toml::table*> obstacles = top.tables("obstacle");
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    s.obstacles.push_back(read_obstacle(*obstacles[i], i, where));
  }

  const toml::table* flight = top.table("flight");
  if (flight == nullptr) top.missing("flight.start");
  {
    const TableReader r(*flight, "flight", where);
    r.only({"start", "yaw", "yaw_rate", "wobble", "wobble_period", "segment"});
    const std::vector<double> start = r.required_reals("start", 3);
    FlightPlan& p = s.flight;
    p.start_x = start[0];
    p.start_y = start[1];
    p.start_z = start[2];
    p.yaw = r.real_or("yaw", 0.0) * kDeg;
    p.yaw_rate = r.real_or("yaw_rate", 0.0) * kDeg;
    p.wobble = r.real_or("wobble", 0.0) * kDeg;
    p.wobble_period = r.real_or("wobble_period", p.wobble_period);
    const std::vector<const toml::table*> segments = r.tables("segment");
    if (segments.empty()) r.missing("segment");
    for (std::size_t i = 0; i < segments.size(); ++i) {
      p.segments.push_back(read_segment(*segments[i], i, where));
    }
  }

  if (const toml::table* render = top.table("render")) {
    const TableReader r(*render, "render", where);
    r.only({"supersample", "noise", "blur"});
    if (auto v = r.integer("supersample")) s.render.supersample = to_int(*v, where, "render.supersample");
    s.render.noise = r.real_or("noise", s.render.noise);
    s.render.blur = r.real_or("blur", s.render.blur);
  }
  if (const toml::table* detect = top.table("detect")) {
    const TableReader r(*detect, "detect", where);
    r.only({"dh", "min_fraction", "min_threshold"});
    s.detect.dh = r.real_or("dh", s.detect.dh);
    s.detect.min_fraction = r.real_or("min_fraction", s.detect.min_fraction);
    s.detect.min_threshold = r.real_or("min_threshold", s.detect.min_threshold);
  }
  validate_scene(s, where);
  return s;
}

}  // namespace

void Scene::validate() const { validate_scene(*this, "scene '" + name + "'"); }

Scene parse_scene(std::string_view text, std::string_view origin) {
  const std::string where = "scene '" + std::string(origin) + "'";
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw Error(where + ", line " + std::to_string(begin.line) + ", column " +
                std::to_string(begin.column) + ": " + std::string(e.description()));
  }
  return read_scene(root, where);
}

Scene load_scene(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw Error("scene '" + path.string() + "': no such file");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("scene '" + path.string() + "' is a folder, not a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("scene '" + path.string() + "': cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("scene '" + path.string() + "': read error");
  return parse_scene(text.str(), path.string());
}

std::vector<std::filesystem::path> scene_files(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) {
    throw Error("scene folder '" + folder.string() + "' does not exist or is not a folder");
  }
  std::vector<std::filesystem::path> out;
  for (auto it = std::filesystem::recursive_directory_iterator(folder, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".toml") out.push_back(it->path());
  }
  if (ec) throw Error("scene folder '" + folder.string() + "': " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

void resize_scene(Scene& scene, Shape image) {
  require(image.width >= 16 && image.height >= 16 && image.width <= 8192 && image.height <= 8192,
          "resize_scene: image " + std::to_string(image.width) + "x" +
              std::to_string(image.height) + " must be in [16, 8192] px per side");
  const double s = static_cast<double>(image.width) / scene.image.width;
  scene.camera.fx *= s;
  scene.camera.fy *= s;
  scene.camera.cx = scale_centre(scene.camera.cx, s);
  scene.camera.cy = scale_centre(scene.camera.cy, s);
  scene.image = image;
}

}  // namespace landsight::synth
