// The backend registry: names, what is compiled in and available, and the per-stage factories.
// It keeps no state of its own (no table filled on first use): every answer is computed from
// constants, the CPU's feature flags and the environment when asked, so any thread may call it.
// The one lazy piece behind it is the OpenCL runtime (opencl_runtime.cpp), built under a lock.
// The SIMD drivers' kernel tables (lk_kernels() etc.) are constant-initialised statics.
#include <algorithm>
#include <cstdlib>
#include <string>

#include "core/backend_factories.h"
#include "landsight/config.h"
#include "core/cpu_features.h"
#include "landsight/backend.h"
#include "landsight/error.h"
#include "simd/fit_driver.h"
#include "simd/lk_driver.h"
#include "simd/segment_driver.h"
#include "simd/texton_driver.h"

namespace landsight {

std::string_view backend_name(Backend backend) {
  switch (backend) {
    case Backend::scalar: return "scalar";
    case Backend::sse41: return "sse41";
    case Backend::avx2: return "avx2";
    case Backend::avx512: return "avx512";
    case Backend::neon: return "neon";
    case Backend::opencl: return "opencl";
  }
  return "unknown";
}

Backend parse_backend(std::string_view name) {
  for (Backend b : kAllBackends) {
    if (backend_name(b) == name) return b;
  }
  throw Error("unknown backend '" + std::string(name) +
              "' (valid: scalar, sse41, avx2, avx512, neon, opencl)");
}

BackendStatus backend_status(Backend backend) {
  BackendStatus s;
  s.backend = backend;
  switch (backend) {
    case Backend::scalar:
      s.compiled = s.available = true;
      s.detail = "portable C++ reference";
      break;
    case Backend::sse41:
      s.compiled = LANDSIGHT_HAVE_SSE41;
      s.available = s.compiled && cpu_has_sse41();
      s.detail = !s.compiled ? "not compiled in (x86-64 builds only, LANDSIGHT_WITH_SIMD)"
                 : s.available ? "CPU supports SSE4.1"
                               : "this CPU lacks SSE4.1";
      break;
    case Backend::avx2:
      s.compiled = LANDSIGHT_HAVE_AVX2;
      s.available = s.compiled && cpu_has_avx2();
      s.detail = !s.compiled ? "not compiled in (x86-64 builds only, LANDSIGHT_WITH_SIMD)"
                 : s.available ? "CPU supports AVX2"
                               : "this CPU lacks AVX2";
      break;
    case Backend::avx512:
      s.compiled = LANDSIGHT_HAVE_AVX512;
      s.available = s.compiled && cpu_has_avx512();
      s.detail = !s.compiled ? "not compiled in (x86-64 builds whose compiler takes -mavx512vnni, LANDSIGHT_WITH_SIMD)"
                 : s.available ? "CPU supports AVX-512 F, BW, VL and VNNI (segment only)"
                               : "this CPU lacks one of AVX-512 F, BW, VL, VNNI";
      break;
    case Backend::neon:
      s.compiled = LANDSIGHT_HAVE_NEON;
      s.available = s.compiled && cpu_has_neon();
      s.detail = !s.compiled ? "not compiled in (ARM builds only, LANDSIGHT_WITH_SIMD)"
                 : s.available ? "CPU supports NEON"
                               : "this CPU lacks NEON";
      break;
    case Backend::opencl:
#if LANDSIGHT_HAVE_OPENCL
      s.compiled = true;
      s.available = opencl::device_available(s.detail);
#else
      s.compiled = false;
      s.available = false;
      s.detail = "not compiled in (LANDSIGHT_WITH_OPENCL; needs the OpenCL ICD loader and headers)";
#endif
      break;
  }
  return s;
}

std::string backend_request_name(BackendRequest request) {
  return request.is_auto() ? std::string("auto") : std::string(backend_name(*request.backend));
}

BackendRequest parse_backend_request(std::string_view name) {
  if (name == "auto") return kAutoBackend;
  for (Backend b : kAllBackends) {
    if (backend_name(b) == name) return BackendRequest{b};
  }
  throw Error("unknown backend '" + std::string(name) +
              "' (valid: auto, scalar, sse41, avx2, avx512, neon, opencl)");
}

BackendRequest build_default_backend() {
  // CMake validates the name at configure time; parsing it again keeps one definition of names.
  return parse_backend_request(LANDSIGHT_DEFAULT_BACKEND);
}

std::optional<BackendRequest> backend_from_environment() {
  const char* value = std::getenv("LANDSIGHT_BACKEND");
  if (value == nullptr || *value == '\0') return std::nullopt;
  try {
    return parse_backend_request(value);
  } catch (const Error& e) {
    throw Error(std::string("LANDSIGHT_BACKEND: ") + e.what());
  }
}

BackendRequest default_backend_request() {
  if (auto env = backend_from_environment()) return *env;
  return build_default_backend();
}

void require_available(Backend backend, std::string_view stage) {
  const BackendStatus s = backend_status(backend);
  if (!s.available) {
    throw Error("backend '" + std::string(backend_name(backend)) + "' for stage '" +
                std::string(stage) + "' is unavailable: " + s.detail);
  }
}

namespace {
constexpr bool kSse41 = LANDSIGHT_HAVE_SSE41 != 0;
constexpr bool kAvx2 = LANDSIGHT_HAVE_AVX2 != 0;
constexpr bool kAvx512 = LANDSIGHT_HAVE_AVX512 != 0;
constexpr bool kNeon = LANDSIGHT_HAVE_NEON != 0;
constexpr bool kOpenCl = LANDSIGHT_HAVE_OPENCL != 0;

[[noreturn]] void not_implemented(Backend backend, std::string_view stage) {
  std::string ports;
  for (Backend b : stage_ports(stage)) ports += (ports.empty() ? "" : ", ") + std::string(backend_name(b));
  throw Error("stage '" + std::string(stage) + "' has no '" + std::string(backend_name(backend)) +
              "' backend yet (available for it: " + ports + ")");
}
}  // namespace

std::vector<Backend> stage_ports(std::string_view stage) {
  // Which ports exist; kept beside the make_<stage> switches below, which must agree.
  std::vector<Backend> out = {Backend::scalar};
  const auto add = [&out](bool compiled, Backend b) {
    if (compiled) out.push_back(b);
  };
  // Every stage has a port to every backend compiled in, except avx512: segment only.
  if (stage != "fast" && stage != "lk" && stage != "fit" && stage != "texton" && stage != "segment") {
    throw Error("unknown stage '" + std::string(stage) + "' (fast, lk, fit, texton, segment)");
  }
  add(kSse41, Backend::sse41);
  add(kAvx2, Backend::avx2);
  add(kAvx512 && stage == "segment", Backend::avx512);
  add(kNeon, Backend::neon);
  add(kOpenCl, Backend::opencl);
  return out;
}

std::vector<Backend> auto_preference(std::string_view stage) {
  (void)stage_ports(stage);  // rejects an unknown stage name
  std::vector<Backend> order;
  order.reserve(kAllBackends.size());
#if LANDSIGHT_HAVE_OPENCL
  // Only a GPU, and only for the stage with a frame's worth of work per call (backend.h).
  if (stage == "segment" && opencl::device_is_gpu()) order.push_back(Backend::opencl);
#endif
  // Measured order of the CPU ports (results/<board>/table.md): wider lanes win in every stage
  // that has both ports (avx512 over avx2 over sse41); any of them beats the scalar reference.
  // push_back rather than insert of a list: GCC 12 warns falsely (-Wstringop-overflow) on that.
  for (Backend b : {Backend::avx512, Backend::avx2, Backend::sse41, Backend::neon, Backend::scalar})
    order.push_back(b);
  return order;
}

Backend auto_backend(std::string_view stage) {
  for (Backend b : auto_preference(stage)) {
    if (stage_has_port(stage, b) && backend_status(b).available) return b;
  }
  return Backend::scalar;
}

Backend resolve_backend(BackendRequest request, std::string_view stage) {
  return request.is_auto() ? auto_backend(stage) : *request.backend;
}

bool stage_has_port(std::string_view stage, Backend backend) {
  const std::vector<Backend> ports = stage_ports(stage);
  return std::find(ports.begin(), ports.end(), backend) != ports.end();
}

std::unique_ptr<FastStage> make_fast(Backend backend) {
  require_available(backend, "fast");
  switch (backend) {
    case Backend::scalar: return scalar::make_fast_stage();
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return sse41::make_fast_stage();
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return avx2::make_fast_stage();
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return neon::make_fast_stage();
#endif
#if LANDSIGHT_HAVE_OPENCL
    case Backend::opencl: return opencl::make_fast_stage();
#endif
    default: break;
  }
  not_implemented(backend, "fast");
}

std::unique_ptr<LkStage> make_lk(Backend backend) {
  require_available(backend, "lk");
  switch (backend) {
    case Backend::scalar: return scalar::make_lk_stage();
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return lk_driver::make_cpu_lk_stage(sse41::lk_kernels());
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return lk_driver::make_cpu_lk_stage(avx2::lk_kernels());
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return lk_driver::make_cpu_lk_stage(neon::lk_kernels());
#endif
#if LANDSIGHT_HAVE_OPENCL
    case Backend::opencl: return opencl::make_lk_stage();
#endif
    default: break;
  }
  not_implemented(backend, "lk");
}

std::unique_ptr<FitStage> make_fit(Backend backend) {
  require_available(backend, "fit");
  switch (backend) {
    case Backend::scalar: return scalar::make_fit_stage();
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return fit_driver::make_cpu_fit_stage(sse41::fit_kernels());
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return fit_driver::make_cpu_fit_stage(avx2::fit_kernels());
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return fit_driver::make_cpu_fit_stage(neon::fit_kernels());
#endif
#if LANDSIGHT_HAVE_OPENCL
    case Backend::opencl: return opencl::make_fit_stage();
#endif
    default: break;
  }
  not_implemented(backend, "fit");
}

std::unique_ptr<TextonStage> make_texton(Backend backend) {
  require_available(backend, "texton");
  switch (backend) {
    case Backend::scalar: return scalar::make_texton_stage();
#if LANDSIGHT_HAVE_OPENCL
    case Backend::opencl: return opencl::make_texton_stage();
#endif
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return texton_driver::make_cpu_texton_stage(sse41::texton_kernels());
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return texton_driver::make_cpu_texton_stage(avx2::texton_kernels());
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return texton_driver::make_cpu_texton_stage(neon::texton_kernels());
#endif
    default: break;
  }
  not_implemented(backend, "texton");
}

std::unique_ptr<SegmentStage> make_segment(Backend backend) {
  require_available(backend, "segment");
  switch (backend) {
    case Backend::scalar: return scalar::make_segment_stage();
#if LANDSIGHT_HAVE_SSE41
    case Backend::sse41: return segment_driver::make_cpu_segment_stage(sse41::segment_kernels());
#endif
#if LANDSIGHT_HAVE_AVX2
    case Backend::avx2: return segment_driver::make_cpu_segment_stage(avx2::segment_kernels());
#endif
#if LANDSIGHT_HAVE_NEON
    case Backend::neon: return segment_driver::make_cpu_segment_stage(neon::segment_kernels());
#endif
#if LANDSIGHT_HAVE_AVX512
    case Backend::avx512: return segment_driver::make_cpu_segment_stage(avx512::segment_kernels());
#endif
#if LANDSIGHT_HAVE_OPENCL
    case Backend::opencl: return opencl::make_segment_stage();
#endif
    default: break;
  }
  not_implemented(backend, "segment");
}

}  // namespace landsight
