// The device half of the device-resident flow pipeline (DeviceFlow, core/backend_factories.h) on
// fast/opencl and lk/opencl: a frame is uploaded once, into an lk pyramid slot; FAST reads it
// from there (a device-to-device copy into its own padded image, whose layout its kernels
// need); the pyramid stays in its slot for the next frame pair, so each advance() builds one
// pyramid, not two.
//
// Queue order of advance(), all on the runtime's one in-order queue: upload `next` + pyramid
// into the free slot, lk_track current -> free with non-blocking reads of positions and status,
// copy of `next` into FAST's image, FAST's four kernels, and a blocking read of FAST's header and
// first corners: that read is advance()'s one wait and covers everything before it. A second
// blocking read happens only on a frame with more corners than any before it had room for
// (fast_opencl.cpp), and is counted.
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "opencl/flow_resident.h"
#include "opencl/opencl_runtime.h"

namespace landsight::opencl {
namespace {

class DeviceFlowOpenCl final : public DeviceFlow {
 public:
  ~DeviceFlowOpenCl() override {
    // A non-blocking points write may still read the caller's host array: wait for that write
    // only (other users of the shared queue are not ours to wait for).
    if (pending_) {
      try {
        written_.wait();
      } catch (...) {  // nothing to report from a destructor
      }
    }
  }

  void configure(Shape shape, const FastParams& fast, const LkParams& lk) override {
    configured_ = false;
    if (pending_) checked("flow/opencl configure", [&] { written_.wait(); });
    fast_ = make_fast_device();
    fast_->configure(shape, fast);
    lk_ = make_lk_device();
    lk_->configure(shape, lk);
    slot_ = 0;
    points_ = 0;
    waits_ = 0;
    pending_ = false;
    configured_ = true;
  }

  std::span<const Corner> start(const GreyView& image) override {
    if (!configured_) throw Error("flow/opencl: start() before configure()");
    points_ = 0;
    lk_->enqueue_pyramid(slot_, image);
    return detect(slot_);
  }

  void set_points(std::span<const Point2f> points) override {
    if (!configured_) throw Error("flow/opencl: set_points() before configure()");
    points_ = 0;
    pending_ = false;
    lk_->enqueue_points(points, &written_);
    points_ = points.size();
    pending_ = points_ > 0;
  }

  std::span<const Corner> advance(const GreyView& next, std::span<Point2f> tracked,
                                  std::span<std::uint8_t> status) override {
    if (!configured_) throw Error("flow/opencl: advance() before configure()");
    if (tracked.size() != points_ || status.size() != points_)
      throw Error("flow/opencl: advance() with " + std::to_string(tracked.size()) +
                  " positions and " + std::to_string(status.size()) + " status entries for " +
                  std::to_string(points_) + " points set");
    const int other = 1 - slot_;
    lk_->enqueue_pyramid(other, next);
    lk_->enqueue_track(slot_, tracked, status);
    // Whatever happens next, the points belong to the old current frame.
    points_ = 0;
    const std::span<const Corner> corners = detect(other);
    slot_ = other;
    return corners;
  }

  std::uint64_t waits() const override { return waits_; }

 private:
  // FAST on the base image of `slot`, and the wait.
  std::span<const Corner> detect(int slot) {
    fast_->enqueue_detect(lk_->pyramid(slot), lk_->base_origin(), lk_->base_origin(),
                          lk_->base_pitch(), true);
    ++waits_;
    pending_ = false;
    bool extra = false;
    const std::span<const Corner> corners = fast_->finish_detect(extra);
    if (extra) ++waits_;
    return corners;
  }

  bool configured_ = false;
  std::unique_ptr<FastDevice> fast_;
  std::unique_ptr<LkDevice> lk_;
  int slot_ = 0;             // the current frame's pyramid slot
  std::size_t points_ = 0;   // points set to track from it
  std::uint64_t waits_ = 0;
  bool pending_ = false;     // written_ may not have completed yet
  cl::Event written_;        // the last points write
};

}  // namespace

std::unique_ptr<DeviceFlow> make_device_flow() { return std::make_unique<DeviceFlowOpenCl>(); }

}  // namespace landsight::opencl
