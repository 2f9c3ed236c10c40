// The OpenCL runtime shared by every OpenCL stage: one device, one context, one in-order queue,
// and a process-wide program cache.
//
// Why one of each: on PoCL a cold program build costs ~1 s and a queue round trip tens of
// microseconds, so stages share the context (buffers could be passed between stages later), build
// each program once per process (cache key: source hash, build options, device), and enqueue a
// frame's work on the one in-order queue with a single wait at the end.
//
// Device: the first device of the first platform that has one, unless LANDSIGHT_OPENCL_DEVICE
// names another, by index in that enumeration order ("1") or by a case-insensitive substring of
// "<platform name> / <device name>" ("pthread", "NVIDIA").
//
// Kernels: kernels/<file> from the table embedded at build time, or from $LANDSIGHT_KERNEL_DIR/
// <file> when that variable is set (for editing kernels without rebuilding). The embedder does not
// resolve #include, so kernel_source() prepends common.clh to every kernel file.
//
// Every OpenCL failure becomes a landsight::Error naming the operation and the OpenCL status
// (e.g. CL_BUILD_PROGRAM_FAILURE); a failed build also carries the compiler's build log.
#pragma once

// Must match the definitions cmake/backends.cmake gives the library's own sources, so that
// tests including this header see the same cl:: classes.
#ifndef CL_HPP_TARGET_OPENCL_VERSION
#define CL_HPP_TARGET_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_MINIMUM_OPENCL_VERSION
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_ENABLE_EXCEPTIONS
#endif
#include <CL/opencl.hpp>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

namespace landsight::opencl {

// "CL_INVALID_VALUE" for -30, "CL_UNKNOWN_ERROR(<code>)" for codes it does not know.
std::string status_name(cl_int status);

// Throws Error("<what>: <status name>"); for cl::Error use rethrow() below.
[[noreturn]] void throw_status(cl_int status, std::string_view what);

// Runs f(); a cl::Error escaping it becomes an Error naming `what` and the status.
template <typename F>
decltype(auto) checked(std::string_view what, F&& f) {
  try {
    return f();
  } catch (const cl::Error& e) {
    throw_status(e.err(), std::string(what) + " (" + e.what() + ")");
  }
}

// One program build, as recorded by the cache (configure-time cost, reported on its own).
struct ProgramBuild {
  std::string label;         // e.g. "kernels/fast.cl"
  std::uint64_t source_hash = 0;
  std::string options;
  double seconds = 0.0;      // wall time of clBuildProgram
};

// The source text of kernels/<file> with kernels/common.clh in front, embedded or from
// $LANDSIGHT_KERNEL_DIR. Throws Error when the file is not there.
std::string kernel_source(std::string_view file);
// Several kernel files in order behind one common.clh, as one program (a stage whose kernels
// reuse another file's device functions, e.g. segment.cl after texton.cl).
std::string kernel_source(std::initializer_list<std::string_view> files);

// 64-bit FNV-1a of the text: the source part of the program cache key.
std::uint64_t source_hash(std::string_view text);

class Runtime {
 public:
  // The process-wide runtime, created on first use. Throws Error saying why when no OpenCL device
  // can be used (no platform, no device, LANDSIGHT_OPENCL_DEVICE matching nothing); it does not
  // retry after a failure.
  // Thread-safe: created under a lock, and never changed after (device, context, queue and
  // description are read-only; the program cache has its own lock).
  static Runtime& get();

  const cl::Device& device() const { return device_; }
  const cl::Context& context() const { return context_; }
  // In-order queue shared by all stages and threads. OpenCL 1.2 makes every call thread-safe
  // except clSetKernelArg on one kernel object from two threads, and every cl::Kernel here
  // belongs to one stage object (itself used by one thread), so stages in several threads may
  // enqueue at once. In order means a blocking read or finish() in one thread also waits for
  // what other threads enqueued before it: their device work runs one after the other, and
  // each stays correct because every stage's commands keep their own order.
  const cl::CommandQueue& queue() const { return queue_; }
  // "<platform> / <device> / <device version>"
  const std::string& description() const { return description_; }

  // The program for (source, options, this device), built on the first request and cached for
  // the life of the process. Throws Error with CL_BUILD_PROGRAM_FAILURE and the build log when
  // the source does not compile. `label` names the program in messages and build records.
  cl::Program program(std::string_view label, std::string_view source,
                      std::string_view options = {});

  // How many programs this process has built (cache misses), and the record of each build.
  std::size_t build_count() const;
  std::vector<ProgramBuild> builds() const;
  double total_build_seconds() const;

  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

 private:
  Runtime(cl::Platform platform, cl::Device device);

  cl::Platform platform_;
  cl::Device device_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::string description_;

  using Key = std::tuple<std::uint64_t, std::size_t, std::string, cl_device_id>;
  mutable std::mutex mutex_;  // guards programs_ and builds_; builds run under it (rare, cold)
  std::map<Key, cl::Program> programs_;
  std::vector<ProgramBuild> builds_;
};

}  // namespace landsight::opencl
