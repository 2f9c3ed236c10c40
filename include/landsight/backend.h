// Backend names, what was compiled in, and what is available on this machine.
//
// A backend is chosen per stage by name. make_<stage>(backend) throws Error when the backend is
// not compiled in, not available here (no AVX2 on this CPU, no OpenCL device), or does not
// implement that stage yet. There is never a silent fallback to another backend.
//
// Threads: one stage or pipeline object (FastStage ... SegmentStage, FlowPipeline,
// SelfSupervisedLoop, DictionaryLearner) belongs to one thread at a time; its configure() and
// run() must not overlap. Separate objects may run in separate threads at once, on every
// backend, OpenCL included: the functions of this header keep no state (they read the CPU's
// feature flags and the environment), and what the backends share is built once under a lock
// or a function-local static (the OpenCL device, context, queue and program cache) and is
// read-only after that, while every buffer and OpenCL kernel object belongs to one stage.
// OpenCL stages in several threads share the one in-order queue, so their device work runs one
// after the other, and each run()'s single wait also covers the other threads' earlier work;
// results are unaffected (tests/test_threads.cpp). Not safe: changing LANDSIGHT_* environment
// variables (setenv) while another thread uses the library.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace landsight {

// avx512 (AVX-512 F, BW, VL and VNNI on x86-64) has a port of `segment` only: the one stage
// whose work per frame fills 512-bit registers. The others are one AVX2 port away (avx2).
enum class Backend { scalar, sse41, avx2, avx512, neon, opencl };

inline constexpr std::array<Backend, 6> kAllBackends = {Backend::scalar, Backend::sse41,
                                                        Backend::avx2,   Backend::avx512,
                                                        Backend::neon,   Backend::opencl};

std::string_view backend_name(Backend backend);
// Parses "scalar", "sse41", "avx2", "avx512", "neon" or "opencl"; throws Error listing the valid names.
Backend parse_backend(std::string_view name);

struct BackendStatus {
  Backend backend = Backend::scalar;
  bool compiled = false;   // built into this library (config.h)
  bool available = false;  // usable on this machine now
  std::string detail;      // why unavailable, or what it runs on (CPU feature, OpenCL device)
};

BackendStatus backend_status(Backend backend);

// What a caller asks for: one backend by name, or `auto`.
//
// auto: per stage, the fastest port compiled in and usable on this machine, by a fixed
// preference order (auto_preference below, measured on the boards in results/):
//   - x86-64: avx512 (where a stage has that port: segment), then avx2, then sse41, then scalar;
//   - ARM: neon, then scalar;
//   - opencl only when LANDSIGHT_OPENCL_DEVICE names a device and that device is a GPU, and
//     then only for `segment`, the one stage whose work per call (a label at every patch
//     position of the frame) outweighs an upload and a queue round trip; the flow stages move
//     a few dozen points per frame, which a CPU port tracks in less time than one OpenCL round
//     trip takes. Without LANDSIGHT_OPENCL_DEVICE auto does not load the OpenCL driver at all
//     (loading PoCL alone costs 0.2 s of start-up). On a CPU device (PoCL) OpenCL runs only
//     when named.
struct BackendRequest {
  std::optional<Backend> backend;  // nullopt: auto
  bool is_auto() const { return !backend.has_value(); }
  friend bool operator==(const BackendRequest&, const BackendRequest&) = default;
};

inline constexpr BackendRequest kAutoBackend{};

// "auto" or a backend's name.
std::string backend_request_name(BackendRequest request);
// Parses "auto" or a backend name; throws Error listing the valid names.
BackendRequest parse_backend_request(std::string_view name);

// The request built in as the default (CMake -DLANDSIGHT_DEFAULT_BACKEND, "auto" unless set).
BackendRequest build_default_backend();
// The request named by the environment variable LANDSIGHT_BACKEND, if set (throws Error if it
// names no backend and is not "auto").
std::optional<BackendRequest> backend_from_environment();
// LANDSIGHT_BACKEND when set, else the build default: what callers use when no backend was given.
BackendRequest default_backend_request();

// auto's preference order for `stage` on this machine, best first, scalar last (not filtered by
// what is compiled in or available). Throws Error for an unknown stage.
std::vector<Backend> auto_preference(std::string_view stage);
// The backend auto picks for `stage`: the first of auto_preference() with a port compiled in and
// usable here (scalar at worst).
Backend auto_backend(std::string_view stage);
// `request` for one stage: auto -> auto_backend(stage); a named backend -> that backend, as is
// (make_<stage> then fails clearly when it is unavailable or has no port of the stage).
Backend resolve_backend(BackendRequest request, std::string_view stage);

// The backends with a port of `stage` ("fast", "lk", "fit", "texton", "segment") compiled into
// this library, scalar first; whether each is usable on this machine is backend_status(). Throws
// Error for an unknown stage name.
std::vector<Backend> stage_ports(std::string_view stage);
bool stage_has_port(std::string_view stage, Backend backend);

// Throws Error unless `backend` is compiled in and available. `stage` names the caller in the
// message, e.g. "fast".
void require_available(Backend backend, std::string_view stage);

}  // namespace landsight
