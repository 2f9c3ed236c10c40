// landsight::Error — the one error type of the library.
//
// Every failure the caller can cause (a bad parameter, an image of the wrong shape, a backend
// that is not compiled in, a corrupt file) is reported as an Error whose message says what was
// wrong, which value, and what is allowed. The CLI prints what() as one line and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>
#include <type_traits>

namespace landsight {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error(message) when `condition` is false. For checks in configure(): a std::string
// argument is built (and allocated) even when the check passes.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

// The same with the message made only on failure: require(ok, [&] { return "..." + ...; }).
// For checks in run(), which must not allocate.
template <typename MakeMessage>
  requires std::is_invocable_r_v<std::string, MakeMessage>
inline void require(bool condition, MakeMessage&& make_message) {
  if (!condition) throw Error(make_message());
}

}  // namespace landsight
