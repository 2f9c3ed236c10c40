// The backend registry: names, status, factories that fail clearly, LANDSIGHT_BACKEND, and the
// CI guard LANDSIGHT_REQUIRE_BACKENDS (every backend listed there must be available here).
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>
#include <string>

#include "landsight/config.h"
#include "landsight/error.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/texton.h"
#include "test_support.h"

namespace landsight {
namespace {

TEST(Registry, NamesRoundTrip) {
  for (Backend b : kAllBackends) EXPECT_EQ(parse_backend(backend_name(b)), b);
}

TEST(Registry, UnknownNameListsTheValidOnes) {
  try {
    parse_backend("cuda");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'cuda'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("scalar, sse41, avx2, avx512, neon, opencl"), std::string::npos);
  }
}

TEST(Registry, ScalarAlwaysAvailable) {
  const BackendStatus s = backend_status(Backend::scalar);
  EXPECT_TRUE(s.compiled);
  EXPECT_TRUE(s.available);
  EXPECT_EQ(make_fast(Backend::scalar)->name(), "fast/scalar");
  EXPECT_EQ(make_lk(Backend::scalar)->name(), "lk/scalar");
  EXPECT_EQ(make_fit(Backend::scalar)->name(), "fit/scalar");
}

TEST(Registry, CompiledFlagsMatchConfigHeader) {
  EXPECT_EQ(backend_status(Backend::sse41).compiled, LANDSIGHT_HAVE_SSE41 == 1);
  EXPECT_EQ(backend_status(Backend::avx2).compiled, LANDSIGHT_HAVE_AVX2 == 1);
  EXPECT_EQ(backend_status(Backend::avx512).compiled, LANDSIGHT_HAVE_AVX512 == 1);
  EXPECT_EQ(backend_status(Backend::neon).compiled, LANDSIGHT_HAVE_NEON == 1);
  EXPECT_EQ(backend_status(Backend::opencl).compiled, LANDSIGHT_HAVE_OPENCL == 1);
}

TEST(Registry, UnavailableBackendFailsClearlyNeverFallsBack) {
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    if (s.available && stage_has_port("fast", b)) {
      EXPECT_EQ(make_fast(b)->name(), "fast/" + std::string(backend_name(b)));
      continue;
    }
    if (s.available) {  // avx512: segment only
      EXPECT_THROW(make_fast(b), Error) << backend_name(b);
      continue;
    }
    try {
      make_fast(b);
      FAIL() << "make_fast(" << backend_name(b) << ") returned a stage";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(std::string(backend_name(b))), std::string::npos) << msg;
      EXPECT_NE(msg.find("unavailable"), std::string::npos) << msg;
    }
  }
}

// The matrix is full but for avx512: every stage has a port to every backend compiled into this
// build, and avx512 is a port of segment alone.
TEST(Registry, EveryStageHasEveryCompiledBackend) {
  for (const std::string stage : {"fast", "lk", "fit", "texton", "segment"}) {
    std::vector<Backend> compiled;
    for (Backend b : kAllBackends) {
      if (backend_status(b).compiled && (b != Backend::avx512 || stage == "segment")) compiled.push_back(b);
    }
    EXPECT_EQ(stage_ports(stage), compiled) << stage;
  }
}

// avx512 where the CPU has it: segment says its name; every other stage names the ports it has.
TEST(Registry, Avx512IsASegmentPortOnly) {
  if (!backend_status(Backend::avx512).available) GTEST_SKIP() << backend_status(Backend::avx512).detail;
  EXPECT_EQ(make_segment(Backend::avx512)->name(), "segment/avx512");
  EXPECT_EQ(auto_backend("segment"), Backend::avx512);
  for (const std::string stage : {"fast", "lk", "fit", "texton"}) {
    EXPECT_EQ(auto_backend(stage), Backend::avx2) << stage;
    try {
      if (stage == "fast") make_fast(Backend::avx512);
      if (stage == "lk") make_lk(Backend::avx512);
      if (stage == "fit") make_fit(Backend::avx512);
      if (stage == "texton") make_texton(Backend::avx512);
      FAIL() << stage << " made an avx512 stage";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("has no 'avx512' backend"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("avx2"), std::string::npos) << e.what();
    }
  }
}

// lk runs on every available backend, and each says which it is.
TEST(Registry, LkOnEveryAvailableBackend) {
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    if (s.available && !stage_has_port("lk", b)) {
      EXPECT_THROW(make_lk(b), Error) << backend_name(b);
      continue;
    }
    if (!s.available) {
      try {
        make_lk(b);
        FAIL() << "make_lk(" << backend_name(b) << ") returned a stage";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("unavailable"), std::string::npos) << e.what();
      }
      continue;
    }
    EXPECT_EQ(make_lk(b)->name(), "lk/" + std::string(backend_name(b)));
  }
}

// stage_ports() (what --backend and `landsight backends` go by) agrees with the factories: on
// every available backend, make_<stage> succeeds exactly where stage_ports lists the backend.
TEST(Registry, StagePortsAgreeWithTheFactories) {
  const auto makes = [](const std::string& stage, Backend b) {
    try {
      if (stage == "fast") return make_fast(b) != nullptr;
      if (stage == "lk") return make_lk(b) != nullptr;
      if (stage == "fit") return make_fit(b) != nullptr;
      if (stage == "texton") return make_texton(b) != nullptr;
      return make_segment(b) != nullptr;
    } catch (const Error&) {
      return false;
    }
  };
  for (const std::string stage : {"fast", "lk", "fit", "texton", "segment"}) {
    EXPECT_TRUE(stage_has_port(stage, Backend::scalar)) << stage;
    for (Backend b : kAllBackends) {
      if (!backend_status(b).available) continue;
      EXPECT_EQ(makes(stage, b), stage_has_port(stage, b)) << stage << "/" << backend_name(b);
    }
  }
  EXPECT_THROW(stage_ports("nosuch"), Error);
}

TEST(Registry, BackendFromEnvironment) {
  ::setenv("LANDSIGHT_BACKEND", "avx2", 1);
  EXPECT_EQ(backend_from_environment(), BackendRequest{Backend::avx2});
  EXPECT_EQ(default_backend_request(), BackendRequest{Backend::avx2});
  ::setenv("LANDSIGHT_BACKEND", "auto", 1);
  EXPECT_EQ(backend_from_environment(), kAutoBackend);
  ::setenv("LANDSIGHT_BACKEND", "bogus", 1);
  EXPECT_THROW(backend_from_environment(), Error);
  ::unsetenv("LANDSIGHT_BACKEND");
  EXPECT_EQ(backend_from_environment(), std::nullopt);
  EXPECT_EQ(default_backend_request(), build_default_backend());
}

TEST(Registry, BackendRequestNames) {
  EXPECT_TRUE(parse_backend_request("auto").is_auto());
  EXPECT_EQ(backend_request_name(kAutoBackend), "auto");
  for (Backend b : kAllBackends) {
    EXPECT_EQ(parse_backend_request(backend_name(b)), BackendRequest{b});
    EXPECT_EQ(backend_request_name(BackendRequest{b}), backend_name(b));
  }
  EXPECT_THROW(parse_backend_request("Auto"), Error);
  EXPECT_THROW(parse_backend_request(""), Error);
}

// auto picks, per stage, the first backend of its preference order that has a port and is
// usable here; never a backend that is unavailable, and a named request is passed through.
TEST(Registry, AutoPicksTheFirstAvailablePortOfThePreferenceOrder) {
  for (const std::string stage : {"fast", "lk", "fit", "texton", "segment"}) {
    const std::vector<Backend> order = auto_preference(stage);
    ASSERT_FALSE(order.empty());
    EXPECT_EQ(order.back(), Backend::scalar) << stage;
    Backend expected = Backend::scalar;
    for (Backend b : order) {
      if (stage_has_port(stage, b) && backend_status(b).available) {
        expected = b;
        break;
      }
    }
    const Backend picked = auto_backend(stage);
    EXPECT_EQ(picked, expected) << stage;
    EXPECT_TRUE(backend_status(picked).available) << stage;
    EXPECT_TRUE(stage_has_port(stage, picked)) << stage;
    EXPECT_EQ(resolve_backend(kAutoBackend, stage), picked) << stage;
    EXPECT_EQ(resolve_backend(BackendRequest{Backend::scalar}, stage), Backend::scalar) << stage;
    // On x86 with AVX2 (every CI machine) auto must not leave a stage with an avx2 port on
    // scalar; segment takes avx512 over it where the CPU has that.
    if (stage_has_port(stage, Backend::avx512) && backend_status(Backend::avx512).available) {
      EXPECT_EQ(picked, Backend::avx512) << stage;
    } else if (stage_has_port(stage, Backend::avx2) && backend_status(Backend::avx2).available) {
      EXPECT_EQ(picked, Backend::avx2) << stage;
    }
    // A CPU OpenCL device (PoCL) is never picked by auto.
    if (picked == Backend::opencl) {
      EXPECT_EQ(stage, "segment");
    }
  }
  EXPECT_THROW(auto_preference("nosuch"), Error);
}

// CI lists the backends that must run on its machine; a missing one fails here (and every
// equivalence test for it fails instead of skipping).
TEST(Registry, RequiredBackendsAreAvailable) {
  const char* list = std::getenv("LANDSIGHT_REQUIRE_BACKENDS");
  if (list == nullptr || *list == '\0') GTEST_SKIP() << "LANDSIGHT_REQUIRE_BACKENDS is not set";
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const BackendStatus s = backend_status(parse_backend(name));
    EXPECT_TRUE(s.available) << name << ": " << s.detail;
  }
}

}  // namespace
}  // namespace landsight
