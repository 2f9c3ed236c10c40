// Internal entry points of fast/opencl and lk/opencl for the device-resident flow pipeline
// (flow_resident.cpp): the stages as FastStage / LkStage, plus calls that take and leave their
// data in device buffers, so that a frame uploaded once for lk also feeds FAST, and its pyramid
// stays on the device for the next frame pair. Nothing here waits unless it says so.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "landsight/fast.h"
#include "landsight/lk.h"
#include "opencl/opencl_runtime.h"

namespace landsight::opencl {

class FastDevice : public FastStage {
 public:
  // Copies the configured shape's pixels from `src` (top-left pixel at column x bytes, row y,
  // rows `pitch` bytes apart) into the stage's image, enqueues the detection and a read of the
  // header and the first corners into the stage's host array; `blocking` makes that read the
  // wait. configure() first.
  virtual void enqueue_detect(const cl::Buffer& src, std::size_t x, std::size_t y,
                              std::size_t pitch, bool blocking) = 0;
  // After that read has completed: the corners. When there were more than the first read
  // covered, a second, blocking read fetches the rest and `extra_wait` is set.
  virtual std::span<const Corner> finish_detect(bool& extra_wait) = 0;
};

class LkDevice : public LkStage {
 public:
  // Uploads `image` (checked: grey, the configured shape) into pyramid slot 0 or 1 and builds
  // that pyramid.
  virtual void enqueue_pyramid(int slot, const GreyView& image) = 0;
  // Writes the points to track (non-blocking: `points` must stay unchanged until the queue has
  // passed this command, which `done` then tells, when given and points is not empty). At most
  // max_points.
  virtual void enqueue_points(std::span<const Point2f> points, cl::Event* done) = 0;
  // Tracks the first tracked.size() written points from slot `prev_slot` to the other slot and
  // enqueues non-blocking reads of the positions and status into the spans.
  virtual void enqueue_track(int prev_slot, std::span<Point2f> tracked,
                             std::span<std::uint8_t> status) = 0;
  // Where the base image of a slot lies: its buffer, the interior's first column (bytes) and
  // row, and the row pitch in bytes.
  virtual const cl::Buffer& pyramid(int slot) const = 0;
  virtual std::size_t base_origin() const = 0;  // column and row (the margin width)
  virtual std::size_t base_pitch() const = 0;
};

std::unique_ptr<FastDevice> make_fast_device();
std::unique_ptr<LkDevice> make_lk_device();

}  // namespace landsight::opencl
