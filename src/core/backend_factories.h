// Factory functions each backend exports to the registry (src/core/backend_registry.cpp).
// Only the registry calls these; users call make_<stage>(Backend).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "landsight/config.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/texton.h"

namespace landsight {

// The device half of FlowPipeline when FAST and LK run on one device (opencl): frames stay on the
// device between calls. Slot "current" holds the last frame given (its pyramid and, once
// set_points() was called, the points to track from it); FlowPipeline keeps selection, the flow
// vectors and the fit on the host, as the stage contracts have them. Every wait is counted.
class DeviceFlow {
 public:
  virtual ~DeviceFlow() = default;
  virtual void configure(Shape shape, const FastParams& fast, const LkParams& lk) = 0;
  // Makes `image` the current frame: upload, pyramid, FAST. One wait (two when its corners
  // outgrow the first read). Forgets the points set before.
  virtual std::span<const Corner> start(const GreyView& image) = 0;
  // The points to track from the current frame (non-blocking write: `points` must stay
  // unchanged until the next start(), advance() or destruction, each of which waits for it).
  virtual void set_points(std::span<const Point2f> points) = 0;
  // Upload of `next` into the other slot, its pyramid, LK of the set points from the current
  // frame to it (tracked and status: as many as were set), FAST on it; then `next` is the
  // current frame, with no points set. One wait (two when its corners outgrow the first read).
  virtual std::span<const Corner> advance(const GreyView& next, std::span<Point2f> tracked,
                                          std::span<std::uint8_t> status) = 0;
  // Host waits since configure().
  virtual std::uint64_t waits() const = 0;
};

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
std::unique_ptr<DeviceFlow> make_device_flow();
}  // namespace opencl
#endif
}  // namespace landsight
