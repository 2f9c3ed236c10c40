// Work units and part files of a spread sweep (see eval_parts.h).
#include "eval/eval_parts.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <type_traits>

#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::eval {
namespace {

constexpr std::string_view kMagic = "landsight eval part\n";
constexpr int kFormat = 2;
constexpr std::uint32_t kByteOrder = 0x01020304u;  // read back in another order: refused

// Appends values as raw bytes.
class Writer {
 public:
  template <typename T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    out_.append(p, sizeof(T));
  }
  void i64(long long v) { pod(static_cast<std::int64_t>(v)); }
  void f64(double v) { pod(v); }
  void flag(bool v) { pod(static_cast<std::uint8_t>(v ? 1 : 0)); }
  void str(std::string_view s) {
    i64(static_cast<long long>(s.size()));
    out_.append(s.data(), s.size());
  }
  void doubles(const std::vector<double>& v) {
    i64(static_cast<long long>(v.size()));
    for (double d : v) f64(d);
  }
  void image(const Image& img) {
    i64(img.width());
    i64(img.height());
    i64(img.channels());
    const std::size_t n = static_cast<std::size_t>(img.stride()) * static_cast<std::size_t>(img.height());
    out_.append(reinterpret_cast<const char*>(img.data()), n);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

// Reads them back; every read is bounds-checked, a short file is an Error naming it.
class Reader {
 public:
  Reader(std::string_view data, std::string name) : data_(data), name_(std::move(name)) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  long long i64() { return pod<std::int64_t>(); }
  int i32() {
    const long long v = i64();
    if (v < -(1ll << 31) || v >= (1ll << 31)) corrupt("an integer out of range");
    return static_cast<int>(v);
  }
  std::size_t count(std::size_t item_bytes) {
    const long long n = i64();
    if (n < 0 || (item_bytes > 0 && static_cast<unsigned long long>(n) > (data_.size() - at_) / item_bytes))
      corrupt("a count larger than the file");
    return static_cast<std::size_t>(n);
  }
  double f64() { return pod<double>(); }
  bool flag() { return pod<std::uint8_t>() != 0; }
  std::string str() {
    const std::size_t n = count(1);
    std::string s(data_.substr(at_, n));
    at_ += n;
    return s;
  }
  std::vector<double> doubles() {
    std::vector<double> v(count(sizeof(double)));
    for (double& d : v) d = f64();
    return v;
  }
  Image image() {
    const int w = i32(), h = i32(), c = i32();
    if (w < 0 || h < 0 || c < 1 || c > 4) corrupt("an image of impossible size");
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * static_cast<std::size_t>(c);
    need(n);
    Image img(w, h, c);
    if (n > 0) std::memcpy(img.data(), data_.data() + at_, n);
    at_ += n;
    return img;
  }
  bool done() const { return at_ == data_.size(); }
  [[noreturn]] void corrupt(const std::string& what) const {
    throw Error("eval part '" + name_ + "' is corrupt (" + what + " at byte " + std::to_string(at_) + ")");
  }

 private:
  void need(std::size_t n) const {
    if (data_.size() - at_ < n)
      throw Error("eval part '" + name_ + "' is truncated (" + std::to_string(data_.size()) + " bytes)");
  }
  std::string_view data_;
  std::string name_;
  std::size_t at_ = 0;
};

void put_scene(Writer& w, const synth::Scene& s) {
  w.str(s.name);
  w.str(s.environment);
  w.str(s.description);
  w.f64(s.fps);
  w.i64(s.image.width);
  w.i64(s.image.height);
  w.f64(s.camera.fx);
  w.f64(s.camera.fy);
  w.f64(s.camera.cx);
  w.f64(s.camera.cy);
  w.pod(static_cast<std::uint64_t>(s.seed));
  w.str(s.ground_texture);
  w.f64(s.ground_texel);
  w.i64(static_cast<long long>(s.obstacles.size()));
  for (const synth::Obstacle& o : s.obstacles) {
    w.str(o.name);
    w.i64(static_cast<int>(o.shape));
    for (double v : {o.x, o.y, o.size_x, o.size_y, o.radius, o.height, o.yaw}) w.f64(v);
    w.str(o.top_texture);
    w.str(o.side_texture);
    w.f64(o.texel);
  }
  const synth::FlightPlan& f = s.flight;
  for (double v : {f.start_x, f.start_y, f.start_z, f.yaw, f.yaw_rate, f.wobble, f.wobble_period}) w.f64(v);
  w.i64(static_cast<long long>(f.segments.size()));
  for (const synth::FlightSegment& g : f.segments) {
    w.i64(static_cast<int>(g.kind));
    for (double v : {g.to_x, g.to_y, g.to_z, g.speed, g.duration}) w.f64(v);
  }
  w.i64(s.render.supersample);
  w.f64(s.render.noise);
  w.f64(s.render.blur);
  w.f64(s.detect.dh);
  w.f64(s.detect.min_fraction);
  w.f64(s.detect.min_threshold);
}

synth::Scene get_scene(Reader& r) {
  synth::Scene s;
  s.name = r.str();
  s.environment = r.str();
  s.description = r.str();
  s.fps = r.f64();
  s.image.width = r.i32();
  s.image.height = r.i32();
  s.camera.fx = r.f64();
  s.camera.fy = r.f64();
  s.camera.cx = r.f64();
  s.camera.cy = r.f64();
  s.seed = r.pod<std::uint64_t>();
  s.ground_texture = r.str();
  s.ground_texel = r.f64();
  s.obstacles.resize(r.count(1));
  for (synth::Obstacle& o : s.obstacles) {
    o.name = r.str();
    const int shape = r.i32();
    if (shape < 0 || shape > 1) r.corrupt("an unknown obstacle shape");
    o.shape = static_cast<synth::ObstacleShape>(shape);
    for (double* v : {&o.x, &o.y, &o.size_x, &o.size_y, &o.radius, &o.height, &o.yaw}) *v = r.f64();
    o.top_texture = r.str();
    o.side_texture = r.str();
    o.texel = r.f64();
  }
  synth::FlightPlan& f = s.flight;
  for (double* v : {&f.start_x, &f.start_y, &f.start_z, &f.yaw, &f.yaw_rate, &f.wobble, &f.wobble_period})
    *v = r.f64();
  f.segments.resize(r.count(1));
  for (synth::FlightSegment& g : f.segments) {
    const int kind = r.i32();
    if (kind < 0 || kind > 3) r.corrupt("an unknown flight segment kind");
    g.kind = static_cast<synth::SegmentKind>(kind);
    for (double* v : {&g.to_x, &g.to_y, &g.to_z, &g.speed, &g.duration}) *v = r.f64();
  }
  s.render.supersample = r.i32();
  s.render.noise = r.f64();
  s.render.blur = r.f64();
  s.detect.dh = r.f64();
  s.detect.min_fraction = r.f64();
  s.detect.min_threshold = r.f64();
  return s;
}

void put_record(Writer& w, const SceneRecord& rec) {
  w.str(rec.name);
  w.str(rec.environment);
  w.str(rec.file);
  put_scene(w, rec.scene);
  w.i64(static_cast<long long>(rec.frames.size()));
  for (const FrameRecord& f : rec.frames) {
    w.i64(f.index);
    for (double v : {f.time, f.height, f.speed, f.eps_star, f.divergence, f.true_divergence,
                     f.threshold, f.obstacle_fraction})
      w.f64(v);
    w.flag(f.moving);
    w.flag(f.flow_valid);
    w.flag(f.obstacle);
    w.i64(f.corners);
    w.i64(f.tracked);
    w.i64(f.tracked_on_obstacles);
    w.f64(f.footprint_obstacle);
    for (float v : f.cell_obstacle) w.f64(v);
  }
  w.i64(rec.patch_size);
  w.i64(rec.patches_per_frame);
  w.pod(rec.atlas_seed);
  w.image(rec.atlas);
  w.doubles(rec.endpoint_errors);
  w.i64(static_cast<long long>(rec.keyframes.size()));
  for (const KeyFrame& k : rec.keyframes) {
    w.i64(k.index);
    w.image(k.bgr);
    w.image(k.mask);
  }
  w.i64(static_cast<long long>(rec.texture_sources.size()));
  for (const auto& [name, source] : rec.texture_sources) {
    w.str(name);
    w.str(source);
  }
  const StageTimes& t = rec.times;
  for (double v : {t.corner_detection, t.tracking, t.flow_fitting, t.texton_distribution, t.regression})
    w.f64(v);
  w.i64(t.flow_frames);
  w.i64(t.appearance_frames);
  w.f64(rec.render_seconds);
}

SceneRecord get_record(Reader& r) {
  SceneRecord rec;
  rec.name = r.str();
  rec.environment = r.str();
  rec.file = r.str();
  rec.scene = get_scene(r);
  rec.frames.resize(r.count(1));
  for (FrameRecord& f : rec.frames) {
    f.index = r.i32();
    for (double* v : {&f.time, &f.height, &f.speed, &f.eps_star, &f.divergence, &f.true_divergence,
                      &f.threshold, &f.obstacle_fraction})
      *v = r.f64();
    f.moving = r.flag();
    f.flow_valid = r.flag();
    f.obstacle = r.flag();
    f.corners = r.i32();
    f.tracked = r.i32();
    f.tracked_on_obstacles = r.i32();
    f.footprint_obstacle = r.f64();
    for (float& v : f.cell_obstacle) v = static_cast<float>(r.f64());
  }
  rec.patch_size = r.i32();
  rec.patches_per_frame = r.i32();
  rec.atlas_seed = r.pod<std::uint64_t>();
  rec.atlas = r.image();
  rec.endpoint_errors = r.doubles();
  rec.keyframes.resize(r.count(1));
  for (KeyFrame& k : rec.keyframes) {
    k.index = r.i32();
    k.bgr = r.image();
    k.mask = r.image();
  }
  const std::size_t sources = r.count(1);
  for (std::size_t i = 0; i < sources; ++i) {
    std::string name = r.str();
    rec.texture_sources[name] = r.str();
  }
  StageTimes& t = rec.times;
  for (double* v : {&t.corner_detection, &t.tracking, &t.flow_fitting, &t.texton_distribution, &t.regression})
    *v = r.f64();
  t.flow_frames = static_cast<long>(r.i64());
  t.appearance_frames = static_cast<long>(r.i64());
  rec.render_seconds = r.f64();
  return rec;
}

void put_real(Writer& w, const RealSequenceResult& x) {
  w.flag(x.available);
  w.str(x.reason);
  for (int v : {x.pairs, x.valid, x.compared, x.detections, x.detections_eq8_only}) w.i64(v);
  for (double v : {x.div_correlation, x.div_gain, x.eps_median, x.eps_p95, x.fp_rate,
                   x.fp_rate_eq8_only, x.min_threshold})
    w.f64(v);
  for (const auto* v : {&x.div, &x.expected_div, &x.eps, &x.threshold}) w.doubles(*v);
}

RealSequenceResult get_real(Reader& r) {
  RealSequenceResult x;
  x.available = r.flag();
  x.reason = r.str();
  for (int* v : {&x.pairs, &x.valid, &x.compared, &x.detections, &x.detections_eq8_only}) *v = r.i32();
  for (double* v : {&x.div_correlation, &x.div_gain, &x.eps_median, &x.eps_p95, &x.fp_rate,
                    &x.fp_rate_eq8_only, &x.min_threshold})
    *v = r.f64();
  for (auto* v : {&x.div, &x.expected_div, &x.eps, &x.threshold}) *v = r.doubles();
  return x;
}

}  // namespace

std::vector<int> shard_units(int units, int shard, int of) {
  std::vector<int> out;
  for (int u = shard - 1; u < units; u += of) out.push_back(u);
  return out;
}

std::pair<int, int> parse_shard(std::string_view text, std::string_view flag) {
  const std::string f(flag);
  const auto bad = [&](const std::string& why) {
    throw Error(f + " '" + std::string(text) + "': " + why);
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) bad("expected I/N, e.g. 1/4 (part I of N, 1 <= I <= N)");
  const auto number = [&](std::string_view s) {
    long v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v > 100000)
      bad("expected I/N with whole numbers, e.g. 1/4 (part I of N, 1 <= I <= N)");
    return static_cast<int>(v);
  };
  const int i = number(text.substr(0, slash));
  const int n = number(text.substr(slash + 1));
  if (n < 1) bad("N must be >= 1");
  if (i < 1 || i > n) bad("part " + std::to_string(i) + " of " + std::to_string(n) +
                          " does not exist (I must be 1.." + std::to_string(n) + ")");
  return {i, n};
}

std::string fingerprint_hex(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string scene_bytes(const synth::Scene& scene) {
  Writer w;
  put_scene(w, scene);
  return std::move(w.bytes());
}

std::string part_file_name(int shard, int of) {
  return "eval-part-" + std::to_string(shard) + "-of-" + std::to_string(of) + ".lsev";
}

void write_part(const std::filesystem::path& outdir, const Part& part) {
  const PartHeader& h = part.header;
  nlohmann::json j;
  j["format"] = kFormat;
  j["shard"] = h.shard;
  j["of"] = h.of;
  j["settings"] = h.settings;
  j["fingerprint"] = h.fingerprint;
  j["revision"] = h.revision;
  j["scenes"] = h.scenes;
  j["real"] = h.real;
  j["units"] = h.units;
  j["seconds"] = h.seconds;
  Writer w;
  w.bytes() = std::string(kMagic) + j.dump() + "\n";
  w.pod(kByteOrder);
  w.i64(static_cast<long long>(part.records.size()));
  for (const auto& [index, rec] : part.records) {
    w.i64(index);
    put_record(w, rec);
  }
  w.flag(part.real.has_value());
  if (part.real) put_real(w, *part.real);
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (!std::filesystem::is_directory(outdir))
    throw Error("cannot create folder '" + outdir.string() + "'" + (ec ? ": " + ec.message() : ""));
  io::write_file_atomic(outdir / part_file_name(h.shard, h.of), w.bytes());
}

Part read_part(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("cannot read eval part '" + name + "'");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.compare(0, kMagic.size(), kMagic) != 0)
    throw Error("'" + name + "' is not an eval part (written by landsight eval --shard)");
  const std::size_t eol = data.find('\n', kMagic.size());
  if (eol == std::string::npos) throw Error("eval part '" + name + "' is truncated (no header)");
  Part part;
  PartHeader& h = part.header;
  try {
    const nlohmann::json j = nlohmann::json::parse(data.substr(kMagic.size(), eol - kMagic.size()));
    if (j.at("format").get<int>() != kFormat)
      throw Error("eval part '" + name + "' has format " + j.at("format").dump() + ", this build reads " +
                  std::to_string(kFormat));
    h.shard = j.at("shard").get<int>();
    h.of = j.at("of").get<int>();
    h.settings = j.at("settings");
    h.fingerprint = j.at("fingerprint").get<std::string>();
    h.revision = j.at("revision").get<std::string>();
    h.scenes = j.at("scenes").get<int>();
    h.real = j.at("real").get<bool>();
    h.units = j.at("units").get<std::vector<int>>();
    h.seconds = j.at("seconds").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error("eval part '" + name + "' has a broken header (" + e.what() + ")");
  }
  Reader r(std::string_view(data).substr(eol + 1), name);
  if (r.pod<std::uint32_t>() != kByteOrder)
    throw Error("eval part '" + name + "' was written on a machine of another byte order");
  const std::size_t records = r.count(1);
  for (std::size_t i = 0; i < records; ++i) {
    const int index = r.i32();
    part.records.emplace_back(index, get_record(r));
  }
  if (r.flag()) part.real = get_real(r);
  if (!r.done()) r.corrupt("trailing bytes");
  return part;
}

std::vector<std::filesystem::path> find_parts(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw Error("--merge '" + dir.string() + "' is not a folder");
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.is_regular_file() && n.rfind("eval-part-", 0) == 0 && e.path().extension() == ".lsev")
      out.push_back(e.path());
  }
  if (out.empty())
    throw Error("--merge '" + dir.string() + "' holds no eval part (eval-part-I-of-N.lsev, written "
                "by landsight eval --shard I/N)");
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace landsight::eval
