// Flight logs (io/flight_log.h): FlightLog::parse on arbitrary text, then the frame lookup in
// whichever matching mode the log has, as `landsight flow` / `run` use it.
#include <cmath>
#include <cstdint>

#include "fuzz_support.h"
#include "io/flight_log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  io::FlightLog log;
  if (!fuzz::accepts([&] { log = io::FlightLog::parse(fuzz::text_of(data, size), "fuzz.csv"); })) {
    return 0;
  }
  (void)io::log_match_name(log.match_mode());
  for (const io::LogEntry& e : log.entries()) {
    // Every cell is finite, so the speed is a number (it may overflow to infinity).
    if (const auto s = e.horizontal_speed()) fuzz::check(!std::isnan(*s), "speed is NaN");
  }
  const io::LogEntry* previous = nullptr;
  for (int i = 0; i < 8; ++i) {
    for (const double fps : {30.0, 60.0, 1e-3}) {
      const io::LogEntry* row = log.find(i, i, fps);
      if (row) fuzz::check(row >= log.entries().data() &&
                               row < log.entries().data() + log.entries().size(),
                           "find returned a row outside the log");
      (void)io::interval_gyro(previous, row);
      previous = row;
    }
  }
  return 0;
}
