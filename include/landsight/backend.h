// Backend names, what was compiled in, and what is available on this machine.
//
// A backend is chosen per stage by name. make_<stage>(backend) throws Error when the backend is
// not compiled in, not available here (no AVX2 on this CPU, no OpenCL device), or does not
// implement that stage yet. There is never a silent fallback to another backend.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace landsight {

enum class Backend { scalar, sse41, avx2, neon, opencl };

inline constexpr std::array<Backend, 5> kAllBackends = {Backend::scalar, Backend::sse41,
                                                        Backend::avx2, Backend::neon,
                                                        Backend::opencl};

std::string_view backend_name(Backend backend);
// Parses "scalar", "sse41", "avx2", "neon" or "opencl"; throws Error listing the valid names.
Backend parse_backend(std::string_view name);

struct BackendStatus {
  Backend backend = Backend::scalar;
  bool compiled = false;   // built into this library (config.h)
  bool available = false;  // usable on this machine now
  std::string detail;      // why unavailable, or what it runs on (CPU feature, OpenCL device)
};

BackendStatus backend_status(Backend backend);

// The backend named by the environment variable LANDSIGHT_BACKEND, if set (throws Error if it
// names no backend). Callers use it as the default when no backend was given explicitly.
std::optional<Backend> backend_from_environment();

// The backends with a port of `stage` ("fast", "lk", "fit", "texton", "segment") compiled into
// this library, scalar first; whether each is usable on this machine is backend_status(). Throws
// Error for an unknown stage name.
std::vector<Backend> stage_ports(std::string_view stage);
bool stage_has_port(std::string_view stage, Backend backend);

// Throws Error unless `backend` is compiled in and available. `stage` names the caller in the
// message, e.g. "fast".
void require_available(Backend backend, std::string_view stage);

}  // namespace landsight
