#include "io/flight_log.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "io/image_io.h"
#include "landsight/error.h"

namespace landsight::io {
namespace {

// The fields a column can feed, in canonical order.
enum Field { kTime, kGyroX, kGyroY, kGyroZ, kHeight, kVx, kVy, kVz, kFrame, kX, kY, kZ, kFieldCount };

constexpr std::array<const char*, kFieldCount> kCanonical = {
    "time", "gyro_x", "gyro_y", "gyro_z", "height", "vx", "vy", "vz", "frame", "x", "y", "z"};

struct Alias {
  std::string_view name;
  Field field;
};
constexpr std::array<Alias, 24> kAliases = {{
    {"time", kTime},     {"t_s", kTime},      {"time_s", kTime},   {"t", kTime},
    {"gyro_x", kGyroX},  {"gyro_y", kGyroY},  {"gyro_z", kGyroZ},  {"wx", kGyroX},
    {"wy", kGyroY},      {"wz", kGyroZ},      {"height", kHeight}, {"height_m", kHeight},
    {"h", kHeight},      {"vx", kVx},         {"vy", kVy},         {"vz", kVz},
    {"vx_mps", kVx},     {"vy_mps", kVy},     {"vz_mps", kVz},     {"frame", kFrame},
    {"x", kX},           {"y", kY},           {"z", kZ},           {"z_m", kZ},
}};
// x_m and y_m are listed separately to keep the table above a readable square.
constexpr std::array<Alias, 2> kMoreAliases = {{{"x_m", kX}, {"y_m", kY}}};

std::optional<Field> field_of(std::string_view name) {
  for (const auto& a : kAliases)
    if (a.name == name) return a.field;
  for (const auto& a : kMoreAliases)
    if (a.name == name) return a.field;
  return std::nullopt;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

// A number as from_chars reads it, with the whole cell consumed. NaN/inf are recognised so that
// the message can name them instead of calling them "not a number".
std::optional<double> parse_number(std::string_view cell) {
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  double value = 0;
  const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (ec != std::errc() || ptr != cell.data() + cell.size() || cell.empty()) return std::nullopt;
  return value;
}

bool looks_numeric(std::string_view cell) { return parse_number(cell).has_value(); }

}  // namespace

std::optional<double> LogEntry::horizontal_speed() const {
  if (!velocity) return std::nullopt;
  return std::hypot((*velocity)[0], (*velocity)[1]);
}

std::string_view log_match_name(LogMatch match) {
  switch (match) {
    case LogMatch::by_frame: return "frame";
    case LogMatch::by_time: return "time";
    case LogMatch::by_index: return "index";
  }
  return "unknown";
}

FlightLog FlightLog::read(const std::filesystem::path& path) {
  require_readable_file(path, "log");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("cannot read log '" + path.string() + "': read error");
  return parse(text.str(), path.string());
}

FlightLog FlightLog::parse(std::string_view text, const std::string& source) {
  FlightLog log;
  log.source_ = source;
  const std::string where = "log '" + source + "'";

  // Split into lines, remembering 1-based line numbers for messages.
  std::vector<std::pair<int, std::string_view>> lines;
  {
    int number = 0;
    std::size_t start = 0;
    while (start <= text.size()) {
      const std::size_t nl = text.find('\n', start);
      std::string_view line = text.substr(start, nl == text.npos ? text.npos : nl - start);
      ++number;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const std::string_view t = trim(line);
      if (!t.empty() && t.front() != '#') lines.emplace_back(number, line);
      if (nl == text.npos) break;
      start = nl + 1;
    }
  }
  if (lines.empty()) throw Error(where + " is empty (expected a header row such as time,height,vx,vy,vz)");

  // Header.
  const auto header = split_cells(lines.front().second);
  if (std::all_of(header.begin(), header.end(), looks_numeric)) {
    throw Error(where + " has no header row: line " + std::to_string(lines.front().first) +
                " holds numbers, expected column names such as time,height,vx,vy,vz");
  }
  std::array<int, kFieldCount> column{};
  column.fill(-1);
  std::array<std::string, kFieldCount> column_name{};
  {
    std::map<std::string, int> seen;
    for (std::size_t c = 0; c < header.size(); ++c) {
      const std::string name = lower(header[c]);
      if (name.empty()) continue;
      if (auto it = seen.find(name); it != seen.end()) {
        throw Error(where + ": column '" + std::string(header[c]) + "' appears twice (columns " +
                    std::to_string(it->second + 1) + " and " + std::to_string(c + 1) + ")");
      }
      seen[name] = static_cast<int>(c);
      const auto f = field_of(name);
      if (!f) continue;  // extra columns are allowed and ignored
      if (column[*f] >= 0) {
        throw Error(where + ": columns '" + column_name[*f] + "' and '" + std::string(header[c]) +
                    "' both give '" + kCanonical[*f] + "'");
      }
      column[*f] = static_cast<int>(c);
      column_name[*f] = std::string(header[c]);
    }
  }
  auto has = [&](Field f) { return column[f] >= 0; };
  auto require_group = [&](std::initializer_list<Field> group, const char* what) {
    int present = 0;
    for (Field f : group) present += has(f) ? 1 : 0;
    if (present != 0 && present != static_cast<int>(group.size())) {
      std::string missing;
      for (Field f : group)
        if (!has(f)) missing += (missing.empty() ? "" : ", ") + std::string(kCanonical[f]);
      throw Error(where + ": " + what + " needs all three columns; missing " + missing);
    }
  };
  require_group({kGyroX, kGyroY, kGyroZ}, "gyro (gyro_x, gyro_y, gyro_z)");
  require_group({kVx, kVy, kVz}, "velocity (vx, vy, vz)");
  if (has(kX) || has(kY)) require_group({kX, kY, kZ}, "position (x, y, z)");
  const bool any_data = has(kTime) || has(kFrame) || has(kGyroX) || has(kHeight) || has(kZ) || has(kVx);
  if (!any_data) {
    throw Error(where + " has no known column (header: " + std::string(lines.front().second) +
                "); expected some of time, gyro_x, gyro_y, gyro_z, height, vx, vy, vz, frame, x, y, z");
  }
  log.has_time_ = has(kTime);
  log.has_frame_ = has(kFrame);
  log.has_gyro_ = has(kGyroX);
  log.has_height_ = has(kHeight) || has(kZ);
  log.has_velocity_ = has(kVx);

  // Rows.
  std::map<long, int> frame_line;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto [line_no, line] = lines[i];
    const auto cells = split_cells(line);
    if (cells.size() != header.size()) {
      throw Error(where + ": line " + std::to_string(line_no) + " has " +
                  std::to_string(cells.size()) + " cells, the header has " +
                  std::to_string(header.size()));
    }
    std::array<double, kFieldCount> v{};
    for (int f = 0; f < kFieldCount; ++f) {
      if (column[f] < 0) continue;
      const std::string_view cell = cells[static_cast<std::size_t>(column[f])];
      const std::string at = where + ": line " + std::to_string(line_no) + ", column '" +
                             column_name[f] + "': ";
      if (cell.empty()) throw Error(at + "empty value");
      const auto value = parse_number(cell);
      if (!value) throw Error(at + "'" + std::string(cell) + "' is not a number");
      if (std::isnan(*value)) throw Error(at + "NaN is not a valid value");
      if (std::isinf(*value)) throw Error(at + "infinity is not a valid value");
      v[f] = *value;
    }
    LogEntry e;
    e.line = line_no;
    if (has(kTime)) e.time = v[kTime];
    if (has(kFrame)) {
      const double f = v[kFrame];
      if (f != std::floor(f) || std::fabs(f) > 1e15) {
        throw Error(where + ": line " + std::to_string(line_no) + ", column '" +
                    column_name[kFrame] + "': frame must be an integer");
      }
      e.frame = static_cast<long>(f);
      if (auto it = frame_line.find(*e.frame); it != frame_line.end()) {
        throw Error(where + ": frame " + std::to_string(*e.frame) + " appears twice (lines " +
                    std::to_string(it->second) + " and " + std::to_string(line_no) + ")");
      }
      frame_line[*e.frame] = line_no;
    }
    if (has(kGyroX)) e.gyro = GyroRates{v[kGyroX], v[kGyroY], v[kGyroZ]};
    if (has(kHeight)) {
      e.height = v[kHeight];
    } else if (has(kZ)) {
      e.height = v[kZ];
    }
    if (has(kVx)) e.velocity = std::array<double, 3>{v[kVx], v[kVy], v[kVz]};
    if (has(kX)) e.position = std::array<double, 3>{v[kX], v[kY], v[kZ]};
    log.entries_.push_back(e);
  }

  if (log.has_frame_) {
    for (std::size_t i = 0; i < log.entries_.size(); ++i)
      log.by_frame_.emplace_back(*log.entries_[i].frame, i);
    std::sort(log.by_frame_.begin(), log.by_frame_.end());
  }
  if (log.has_time_) {
    log.by_time_.resize(log.entries_.size());
    for (std::size_t i = 0; i < log.by_time_.size(); ++i) log.by_time_[i] = i;
    std::stable_sort(log.by_time_.begin(), log.by_time_.end(), [&](std::size_t a, std::size_t b) {
      return *log.entries_[a].time < *log.entries_[b].time;
    });
  }
  return log;
}

LogMatch FlightLog::match_mode() const {
  if (has_frame_) return LogMatch::by_frame;
  if (has_time_) return LogMatch::by_time;
  return LogMatch::by_index;
}

const LogEntry* FlightLog::find(int frame_index, long frame_number, double fps) const {
  switch (match_mode()) {
    case LogMatch::by_frame: {
      const auto it = std::lower_bound(by_frame_.begin(), by_frame_.end(),
                                       std::pair<long, std::size_t>{frame_number, 0});
      if (it != by_frame_.end() && it->first == frame_number) return &entries_[it->second];
      return nullptr;
    }
    case LogMatch::by_time: {
      require(std::isfinite(fps) && fps > 0, "fps must be > 0 to match log rows by time");
      if (by_time_.empty()) return nullptr;
      const double t = frame_index / fps;
      const auto it = std::lower_bound(by_time_.begin(), by_time_.end(), t,
                                       [&](std::size_t i, double value) { return *entries_[i].time < value; });
      const LogEntry* best = nullptr;
      double best_gap = 0;
      for (auto cand : {it, it == by_time_.begin() ? it : it - 1}) {
        if (cand == by_time_.end()) continue;
        const LogEntry& e = entries_[*cand];
        const double gap = std::fabs(*e.time - t);
        if (best == nullptr || gap < best_gap) {
          best = &e;
          best_gap = gap;
        }
      }
      // Half a frame interval, with a little slack for times printed with few decimals.
      return best_gap <= 0.5 / fps * (1 + 1e-9) ? best : nullptr;
    }
    case LogMatch::by_index:
      if (frame_index >= 0 && frame_index < static_cast<int>(entries_.size()))
        return &entries_[static_cast<std::size_t>(frame_index)];
      return nullptr;
  }
  return nullptr;
}

std::optional<GyroRates> interval_gyro(const LogEntry* a, const LogEntry* b) {
  const bool ga = a != nullptr && a->gyro.has_value(), gb = b != nullptr && b->gyro.has_value();
  if (ga && gb) {
    return GyroRates{(a->gyro->wx + b->gyro->wx) / 2, (a->gyro->wy + b->gyro->wy) / 2,
                     (a->gyro->wz + b->gyro->wz) / 2};
  }
  if (ga) return a->gyro;
  if (gb) return b->gyro;
  return std::nullopt;
}

}  // namespace landsight::io
