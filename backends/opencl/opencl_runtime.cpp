// The OpenCL runtime: device selection, shared context and queue, the program cache.
// See opencl_runtime.h for the why.
#include "opencl/opencl_runtime.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/backend_factories.h"
#include "core/embedded_files.h"
#include "landsight/error.h"

namespace landsight::opencl {

std::string status_name(cl_int status) {
  switch (status) {
#define LANDSIGHT_CL_STATUS(name) \
  case name: return #name;
    LANDSIGHT_CL_STATUS(CL_SUCCESS)
    LANDSIGHT_CL_STATUS(CL_DEVICE_NOT_FOUND)
    LANDSIGHT_CL_STATUS(CL_DEVICE_NOT_AVAILABLE)
    LANDSIGHT_CL_STATUS(CL_COMPILER_NOT_AVAILABLE)
    LANDSIGHT_CL_STATUS(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    LANDSIGHT_CL_STATUS(CL_OUT_OF_RESOURCES)
    LANDSIGHT_CL_STATUS(CL_OUT_OF_HOST_MEMORY)
    LANDSIGHT_CL_STATUS(CL_PROFILING_INFO_NOT_AVAILABLE)
    LANDSIGHT_CL_STATUS(CL_MEM_COPY_OVERLAP)
    LANDSIGHT_CL_STATUS(CL_IMAGE_FORMAT_MISMATCH)
    LANDSIGHT_CL_STATUS(CL_IMAGE_FORMAT_NOT_SUPPORTED)
    LANDSIGHT_CL_STATUS(CL_BUILD_PROGRAM_FAILURE)
    LANDSIGHT_CL_STATUS(CL_MAP_FAILURE)
    LANDSIGHT_CL_STATUS(CL_MISALIGNED_SUB_BUFFER_OFFSET)
    LANDSIGHT_CL_STATUS(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    LANDSIGHT_CL_STATUS(CL_COMPILE_PROGRAM_FAILURE)
    LANDSIGHT_CL_STATUS(CL_LINKER_NOT_AVAILABLE)
    LANDSIGHT_CL_STATUS(CL_LINK_PROGRAM_FAILURE)
    LANDSIGHT_CL_STATUS(CL_DEVICE_PARTITION_FAILED)
    LANDSIGHT_CL_STATUS(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    LANDSIGHT_CL_STATUS(CL_INVALID_VALUE)
    LANDSIGHT_CL_STATUS(CL_INVALID_DEVICE_TYPE)
    LANDSIGHT_CL_STATUS(CL_INVALID_PLATFORM)
    LANDSIGHT_CL_STATUS(CL_INVALID_DEVICE)
    LANDSIGHT_CL_STATUS(CL_INVALID_CONTEXT)
    LANDSIGHT_CL_STATUS(CL_INVALID_QUEUE_PROPERTIES)
    LANDSIGHT_CL_STATUS(CL_INVALID_COMMAND_QUEUE)
    LANDSIGHT_CL_STATUS(CL_INVALID_HOST_PTR)
    LANDSIGHT_CL_STATUS(CL_INVALID_MEM_OBJECT)
    LANDSIGHT_CL_STATUS(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    LANDSIGHT_CL_STATUS(CL_INVALID_IMAGE_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_SAMPLER)
    LANDSIGHT_CL_STATUS(CL_INVALID_BINARY)
    LANDSIGHT_CL_STATUS(CL_INVALID_BUILD_OPTIONS)
    LANDSIGHT_CL_STATUS(CL_INVALID_PROGRAM)
    LANDSIGHT_CL_STATUS(CL_INVALID_PROGRAM_EXECUTABLE)
    LANDSIGHT_CL_STATUS(CL_INVALID_KERNEL_NAME)
    LANDSIGHT_CL_STATUS(CL_INVALID_KERNEL_DEFINITION)
    LANDSIGHT_CL_STATUS(CL_INVALID_KERNEL)
    LANDSIGHT_CL_STATUS(CL_INVALID_ARG_INDEX)
    LANDSIGHT_CL_STATUS(CL_INVALID_ARG_VALUE)
    LANDSIGHT_CL_STATUS(CL_INVALID_ARG_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_KERNEL_ARGS)
    LANDSIGHT_CL_STATUS(CL_INVALID_WORK_DIMENSION)
    LANDSIGHT_CL_STATUS(CL_INVALID_WORK_GROUP_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_WORK_ITEM_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_GLOBAL_OFFSET)
    LANDSIGHT_CL_STATUS(CL_INVALID_EVENT_WAIT_LIST)
    LANDSIGHT_CL_STATUS(CL_INVALID_EVENT)
    LANDSIGHT_CL_STATUS(CL_INVALID_OPERATION)
    LANDSIGHT_CL_STATUS(CL_INVALID_GL_OBJECT)
    LANDSIGHT_CL_STATUS(CL_INVALID_BUFFER_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_MIP_LEVEL)
    LANDSIGHT_CL_STATUS(CL_INVALID_GLOBAL_WORK_SIZE)
    LANDSIGHT_CL_STATUS(CL_INVALID_PROPERTY)
    LANDSIGHT_CL_STATUS(CL_INVALID_IMAGE_DESCRIPTOR)
    LANDSIGHT_CL_STATUS(CL_INVALID_COMPILER_OPTIONS)
    LANDSIGHT_CL_STATUS(CL_INVALID_LINKER_OPTIONS)
    LANDSIGHT_CL_STATUS(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef LANDSIGHT_CL_STATUS
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";  // from the ICD loader, not in cl.h
    default: break;
  }
  return "CL_UNKNOWN_ERROR(" + std::to_string(status) + ")";
}

void throw_status(cl_int status, std::string_view what) {
  throw Error("OpenCL: " + std::string(what) + " failed with " + status_name(status));
}

std::uint64_t source_hash(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

namespace {

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read kernel file '" + path + "' (LANDSIGHT_KERNEL_DIR is set)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One kernel file's text, from the kernel directory when the developer set one.
std::string kernel_file(std::string_view file) {
  const char* dir = std::getenv("LANDSIGHT_KERNEL_DIR");
  if (dir != nullptr && *dir != '\0') return read_text_file(std::string(dir) + "/" + std::string(file));
  return std::string(
      find_embedded(landsight_embedded_kernels(), "kernels/" + std::string(file)).content);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

struct Candidate {
  cl::Platform platform;
  cl::Device device;
  std::string name;  // "<platform> / <device>"
};

std::vector<Candidate> enumerate_devices() {
  std::vector<cl::Platform> platforms;
  // The ICD loader reports "no platform" as an error (CL_PLATFORM_NOT_FOUND_KHR); that simply
  // means an empty list here.
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error&) {
    platforms.clear();
  }
  std::vector<Candidate> out;
  for (auto& p : platforms) {
    std::vector<cl::Device> devices;
    try {
      p.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;  // a platform without devices (CL_DEVICE_NOT_FOUND) is not an error
    }
    const std::string pname = p.getInfo<CL_PLATFORM_NAME>();
    for (auto& d : devices) {
      if (!d.getInfo<CL_DEVICE_AVAILABLE>() || !d.getInfo<CL_DEVICE_COMPILER_AVAILABLE>()) continue;
      out.push_back({p, d, pname + " / " + d.getInfo<CL_DEVICE_NAME>()});
    }
  }
  return out;
}

Candidate select_device() {
  const std::vector<Candidate> all = enumerate_devices();
  if (all.empty()) {
    throw Error("no OpenCL device found (no ICD platform with an available device that has a "
                "compiler; install an OpenCL driver such as pocl-opencl-icd)");
  }
  const char* env = std::getenv("LANDSIGHT_OPENCL_DEVICE");
  if (env == nullptr || *env == '\0') return all.front();
  const std::string want(env);
  std::string listing;
  for (std::size_t i = 0; i < all.size(); ++i)
    listing += (i ? "; " : "") + std::to_string(i) + ": " + all[i].name;
  if (std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const unsigned long index = std::stoul(want);
    if (index < all.size()) return all[index];
    throw Error("LANDSIGHT_OPENCL_DEVICE=" + want + " is out of range (devices: " + listing + ")");
  }
  for (const auto& c : all)
    if (lower(c.name).find(lower(want)) != std::string::npos) return c;
  throw Error("LANDSIGHT_OPENCL_DEVICE='" + want + "' matches no device (devices: " + listing + ")");
}

}  // namespace

std::string kernel_source(std::string_view file) {
  // #line keeps compiler messages pointing at the kernel file's own line numbers.
  return kernel_file("common.clh") + "\n#line 1\n" + kernel_file(file);
}

std::string kernel_source(std::initializer_list<std::string_view> files) {
  std::string out = kernel_file("common.clh");
  for (std::string_view file : files) out += "\n#line 1\n" + kernel_file(file);
  return out;
}

Runtime::Runtime(cl::Platform platform, cl::Device device)
    : platform_(std::move(platform)), device_(std::move(device)) {
  checked("creating the context and queue", [&] {
    context_ = cl::Context(device_);
    queue_ = cl::CommandQueue(context_, device_, cl::QueueProperties::None);
    description_ = platform_.getInfo<CL_PLATFORM_NAME>() + " / " + device_.getInfo<CL_DEVICE_NAME>() +
                   " / " + device_.getInfo<CL_DEVICE_VERSION>();
  });
}

Runtime& Runtime::get() {
  // Created once; a failure is remembered so that every caller gets the same reason cheaply.
  // The statics are initialised thread-safely (C++11 function-local statics); the mutex makes
  // the first creation and the failure record one step, so that two threads configuring their
  // first OpenCL stage at once get one runtime (one context, one queue), not two.
  static std::mutex mutex;
  static std::unique_ptr<Runtime> instance;
  static std::string failure;
  std::lock_guard<std::mutex> lock(mutex);
  if (instance) return *instance;
  if (!failure.empty()) throw Error(failure);
  try {
    Candidate c = checked("enumerating OpenCL devices", [] { return select_device(); });
    instance.reset(new Runtime(std::move(c.platform), std::move(c.device)));
  } catch (const Error& e) {
    failure = e.what();
    throw;
  }
  return *instance;
}

cl::Program Runtime::program(std::string_view label, std::string_view source,
                             std::string_view options) {
  const Key key{source_hash(source), source.size(), std::string(options), device_()};
  // The whole lookup-or-build under the lock: two threads configuring the same stage at once
  // build the program once, and the second gets the first's. A cl::Program is shared by
  // handle; kernels are created from it per stage (clCreateKernel is thread-safe).
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second;

  cl::Program program = checked("creating program " + std::string(label), [&] {
    return cl::Program(context_, std::string(source));
  });
  const auto start = std::chrono::steady_clock::now();
  const std::string opts(options);
  const cl_int status = clBuildProgram(program(), 1, &device_(), opts.c_str(), nullptr, nullptr);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (status != CL_SUCCESS) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
    } catch (const cl::Error&) {
      log = "(no build log available)";
    }
    throw Error("OpenCL: building " + std::string(label) + " (options '" + opts + "') on " +
                description_ + " failed with " + status_name(status) + "; build log:\n" + log);
  }
  programs_.emplace(key, program);
  builds_.push_back({std::string(label), std::get<0>(key), opts, seconds});
  return program;
}

std::size_t Runtime::build_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return builds_.size();
}

std::vector<ProgramBuild> Runtime::builds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return builds_;
}

double Runtime::total_build_seconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  double total = 0.0;
  for (const auto& b : builds_) total += b.seconds;
  return total;
}

bool device_available(std::string& detail) {
  try {
    detail = Runtime::get().description();
    return true;
  } catch (const std::exception& e) {
    detail = e.what();
  } catch (...) {
    detail = "unknown failure while looking for an OpenCL device";
  }
  return false;
}

bool device_is_gpu() {
  // auto asks this before every segment stage. Merely loading an OpenCL driver costs start-up
  // time (PoCL: 0.2 s, measured, a hundred times a 320x240 exact segmentation on AVX2), so the
  // driver is consulted only when LANDSIGHT_OPENCL_DEVICE names a device; then the answer comes
  // from the device list alone, once, without creating the context and queue. A function-local
  // static: its initialiser runs exactly once even when several threads ask at once.
  static const bool gpu = [] {
    const char* named = std::getenv("LANDSIGHT_OPENCL_DEVICE");
    if (named == nullptr || *named == '\0') return false;
    try {
      const Candidate c = select_device();
      return (c.device.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_GPU) != 0;
    } catch (const std::exception&) {
      return false;  // no usable device: auto does not pick OpenCL
    }
  }();
  return gpu;
}

}  // namespace landsight::opencl
