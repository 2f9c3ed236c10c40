// The OpenCL runtime: device discovery, the program cache, and errors that name the OpenCL
// status and carry the build log.
#include <gtest/gtest.h>

#include <string>

#include "core/backend_factories.h"
#include "landsight/error.h"
#include "opencl/opencl_runtime.h"
#include "test_support.h"

namespace landsight {
namespace {

TEST(OpenClRuntime, DeviceAvailableNamesTheDevice) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << backend_status(Backend::opencl).detail;
  std::string detail;
  ASSERT_TRUE(opencl::device_available(detail)) << detail;
  // "<platform> / <device> / <version>"
  EXPECT_NE(detail.find(" / "), std::string::npos) << detail;
  EXPECT_NE(detail.find("OpenCL"), std::string::npos) << detail;
  std::cout << "OpenCL device: " << detail << "\n";
}

TEST(OpenClRuntime, StatusNames) {
  EXPECT_EQ(opencl::status_name(CL_BUILD_PROGRAM_FAILURE), "CL_BUILD_PROGRAM_FAILURE");
  EXPECT_EQ(opencl::status_name(CL_INVALID_VALUE), "CL_INVALID_VALUE");
  EXPECT_EQ(opencl::status_name(-12345), "CL_UNKNOWN_ERROR(-12345)");
}

TEST(OpenClRuntime, BuildErrorNamesStatusAndCarriesBuildLog) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << backend_status(Backend::opencl).detail;
  auto& rt = opencl::Runtime::get();
  const std::string bad =
      "__kernel void broken(__global int* out) { out[0] = landsight_undeclared_name; }\n";
  try {
    rt.program("test/broken.cl", bad);
    FAIL() << "a kernel with an undeclared identifier built";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("CL_BUILD_PROGRAM_FAILURE"), std::string::npos) << msg;
    EXPECT_NE(msg.find("test/broken.cl"), std::string::npos) << msg;
    // The compiler's log names the offending identifier.
    EXPECT_NE(msg.find("landsight_undeclared_name"), std::string::npos) << msg;
  }
}

TEST(OpenClRuntime, ProgramCacheBuildsOncePerKey) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << backend_status(Backend::opencl).detail;
  auto& rt = opencl::Runtime::get();
  // A source no other test builds, so the first request is a miss in this process.
  const std::string src =
      "__kernel void cache_probe(__global int* out) { out[get_global_id(0)] = PROBE; }\n";
  const std::size_t before = rt.build_count();
  cl::Program a = rt.program("test/cache_probe.cl", src, "-DPROBE=1");
  EXPECT_EQ(rt.build_count(), before + 1);
  cl::Program b = rt.program("test/cache_probe.cl", src, "-DPROBE=1");
  EXPECT_EQ(rt.build_count(), before + 1) << "same key rebuilt";
  EXPECT_EQ(a(), b()) << "same key gave a different program";
  // Different options are a different key.
  cl::Program c = rt.program("test/cache_probe.cl", src, "-DPROBE=2");
  EXPECT_EQ(rt.build_count(), before + 2);
  EXPECT_NE(a(), c());
  const auto builds = rt.builds();
  ASSERT_FALSE(builds.empty());
  EXPECT_EQ(builds.back().options, "-DPROBE=2");
  EXPECT_GT(builds.back().seconds, 0.0);
  std::cout << "build time of a small program: " << builds.back().seconds << " s\n";
}

TEST(OpenClRuntime, EmbeddedKernelsBuild) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << backend_status(Backend::opencl).detail;
  const std::string src = opencl::kernel_source("fast.cl");
  EXPECT_NE(src.find("fast_score"), std::string::npos);
  EXPECT_NE(src.find("LS_AT"), std::string::npos) << "common.clh not prepended";
  EXPECT_NO_THROW(opencl::Runtime::get().program("kernels/fast.cl", src, "-cl-std=CL1.2"));
}

TEST(OpenClRuntime, MissingKernelFileIsAnError) {
  EXPECT_THROW(opencl::kernel_source("no_such_kernel.cl"), Error);
}

}  // namespace
}  // namespace landsight
