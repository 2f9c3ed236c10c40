// landsight::Error — the one error type of the library.
//
// Every failure the caller can cause (a bad parameter, an image of the wrong shape, a backend
// that is not compiled in, a corrupt file) is reported as an Error whose message says what was
// wrong, which value, and what is allowed. The CLI prints what() as one line and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace landsight {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error(message) when `condition` is false. For checks in configure(); in run(), which
// must not allocate, test first and build the message only on failure (a std::string argument
// is built even when the check passes).
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace landsight
