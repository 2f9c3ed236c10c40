// What every fuzz target shares: a parser may refuse its input with landsight::Error (the clear
// error its contract promises); anything else escaping it is a bug, reported as a crash.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "landsight/error.h"

namespace landsight::fuzz {

// Runs `parse`; true when it returned, false when it threw landsight::Error. Any other
// exception aborts with its message, so libFuzzer records the input.
template <class F>
bool accepts(F&& parse) {
  try {
    parse();
    return true;
  } catch (const Error&) {
    return false;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parser threw a non-landsight exception: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "parser threw a non-std exception\n");
    std::abort();
  }
}

// A broken invariant on an accepted input (round trip, sizes): a bug.
inline void check(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz check failed: %s\n", what);
    std::abort();
  }
}

inline std::string_view text_of(const unsigned char* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace landsight::fuzz
