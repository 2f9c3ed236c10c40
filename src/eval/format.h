// Number formatting shared by the evaluation's reports: fixed decimals in the Markdown tables
// ("–" for a value that is not there), six significant digits in the JSON (null for NaN).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

namespace landsight::eval {

inline std::string report_fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

inline nlohmann::json report_number(double v) {
  if (!std::isfinite(v)) return nlohmann::json(nullptr);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return nlohmann::json(std::strtod(buf, nullptr));
}

}  // namespace landsight::eval
