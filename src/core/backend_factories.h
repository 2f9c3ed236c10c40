// Factory functions each backend exports to the registry (src/core/backend_registry.cpp).
// Only the registry calls these; users call make_<stage>(Backend).
#pragma once

#include <memory>
#include <string>

#include "landsight/config.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/texton.h"

namespace landsight {
namespace lk_driver {
struct LkKernels;  // simd/lk_driver.h
}
// The fit and texton ports are the shared drivers of simd/fit_driver.h and simd/texton_driver.h
// with each backend's kernels (fit_kernels(), texton_kernels(), declared there).
namespace scalar {
std::unique_ptr<FastStage> make_fast_stage();
std::unique_ptr<LkStage> make_lk_stage();
std::unique_ptr<FitStage> make_fit_stage();
std::unique_ptr<TextonStage> make_texton_stage();
std::unique_ptr<SegmentStage> make_segment_stage();
}  // namespace scalar
#if LANDSIGHT_HAVE_SSE41
namespace sse41 {
std::unique_ptr<FastStage> make_fast_stage();
const lk_driver::LkKernels* lk_kernels();
}  // namespace sse41
#endif
#if LANDSIGHT_HAVE_AVX2
namespace avx2 {
std::unique_ptr<FastStage> make_fast_stage();
const lk_driver::LkKernels* lk_kernels();
}  // namespace avx2
#endif
#if LANDSIGHT_HAVE_NEON
namespace neon {
std::unique_ptr<FastStage> make_fast_stage();
const lk_driver::LkKernels* lk_kernels();
}  // namespace neon
#endif
#if LANDSIGHT_HAVE_OPENCL
namespace opencl {
std::unique_ptr<FastStage> make_fast_stage();
std::unique_ptr<LkStage> make_lk_stage();
std::unique_ptr<FitStage> make_fit_stage();
std::unique_ptr<TextonStage> make_texton_stage();
std::unique_ptr<SegmentStage> make_segment_stage();
// Whether an OpenCL device can be used here; `detail` names the device or says why not.
bool device_available(std::string& detail);
// Whether that device is a GPU (CL_DEVICE_TYPE_GPU); false when there is no device.
bool device_is_gpu();
}  // namespace opencl
#endif
}  // namespace landsight
