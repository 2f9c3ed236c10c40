// A CSV flight log: a header row, then one row per sample, read by column name.
//
// Canonical columns (any order; extra columns are ignored; names are case-insensitive):
//   time                  s
//   gyro_x, gyro_y, gyro_z rad/s, about the camera axes of landsight/camera.h (all three or none)
//   height                m above the ground
//   vx, vy, vz            m/s, world frame, z up (all three or none)
//   frame                 frame number (as in the frame's file name), integer
//   x, y, z               m, position, world frame (all three or none; z alone is allowed)
// Aliases (the motion-capture export in shared/data/ris-downward/mocap.csv and common variants):
//   t_s, time_s, t -> time;  x_m, y_m, z_m -> x, y, z;  vx_mps, vy_mps, vz_mps -> vx, vy, vz;
//   wx, wy, wz -> gyro_*;  height_m, h -> height.
// When there is no height column, z is the height (ground at z = 0).
// Every used cell must be a finite number: an empty, non-numeric, NaN or infinite cell is an
// error naming the line and the column. Blank lines and lines starting with '#' are skipped.
//
// Matching log rows to frames (FlightLog::find):
//   - the log has a frame column: the row whose frame equals the frame's number;
//   - else it has a time column: frame index i is at time i / fps; the nearest row within half
//     a frame interval;
//   - else: row i belongs to frame index i.
// A frame with no matching row has no entry (not an error).
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "landsight/flow_geometry.h"

namespace landsight::io {

struct LogEntry {
  int line = 0;                          // 1-based line in the file
  std::optional<double> time;            // s
  std::optional<long> frame;             // frame number
  std::optional<GyroRates> gyro;         // rad/s, camera axes
  std::optional<double> height;          // m above ground
  std::optional<std::array<double, 3>> velocity;  // m/s, world, z up
  std::optional<std::array<double, 3>> position;  // m, world
  // sqrt(vx^2 + vy^2), the speed the roughness threshold (paper eq. 8) uses.
  std::optional<double> horizontal_speed() const;
};

// Gyro rates over the interval between two frames' log rows: the mean of both when both have
// rates, else the one that has them; none when neither does (a row may be absent: nullptr).
std::optional<GyroRates> interval_gyro(const LogEntry* a, const LogEntry* b);

enum class LogMatch { by_frame, by_time, by_index };
std::string_view log_match_name(LogMatch match);

class FlightLog {
 public:
  // Reads a file; throws Error for a missing/unreadable file or any content error above.
  static FlightLog read(const std::filesystem::path& path);
  // Parses CSV text; `source` names it in messages.
  static FlightLog parse(std::string_view text, const std::string& source);

  const std::vector<LogEntry>& entries() const { return entries_; }
  bool has_time() const { return has_time_; }
  bool has_frame() const { return has_frame_; }
  bool has_gyro() const { return has_gyro_; }
  bool has_height() const { return has_height_; }
  bool has_velocity() const { return has_velocity_; }
  LogMatch match_mode() const;

  // The row for the frame at `frame_index` in its sequence whose number (from its file name)
  // is `frame_number`, or nullptr. `fps` (> 0) is used only when matching by time.
  const LogEntry* find(int frame_index, long frame_number, double fps) const;

 private:
  std::string source_;
  std::vector<LogEntry> entries_;
  std::vector<std::size_t> by_time_;  // entry indices sorted by time
  std::vector<std::pair<long, std::size_t>> by_frame_;  // (frame, entry index), sorted
  bool has_time_ = false, has_frame_ = false, has_gyro_ = false, has_height_ = false,
       has_velocity_ = false;
};

}  // namespace landsight::io
