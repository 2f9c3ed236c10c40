// run() of every stage allocates nothing after configure(): the global operator new is
// replaced by one that counts, and each stage's run() (the first one included) must leave the
// count unchanged. Covers every available backend of `fast`, `lk`, `fit`, `texton` and
// `segment`, the selector, the whole FlowPipeline::process() and the C API's ls_flow_feed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/flow_pipeline.h"
#include "landsight/lk.h"
#include "landsight/segment.h"
#include "landsight/texton.h"
#include "test_support.h"
#if LANDSIGHT_HAVE_CAPI
#include <cmath>
#include <vector>

#include "landsight/landsight.h"
#endif

// GCC warns about free() on memory from the replaced operator new; here both sides are ours.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace landsight {
namespace {

long allocations() { return g_allocations.load(std::memory_order_relaxed); }

class FastNoAlloc : public ::testing::TestWithParam<Backend> {};

TEST_P(FastNoAlloc, RunAllocatesNothing) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const Image img = test::textured_image(321, 241, 7);
  auto fast = make_fast(backend);
  fast->configure(img.shape(), FastParams{});
  const long before = allocations();
  std::size_t corners = 0;
  for (int i = 0; i < 3; ++i) corners += fast->run(img.view()).size();
  EXPECT_EQ(allocations() - before, 0) << fast->name();
  EXPECT_GT(corners, 0u);
}

INSTANTIATE_TEST_SUITE_P(Backends, FastNoAlloc, ::testing::ValuesIn(stage_ports("fast")),
                         test::BackendName());

TEST(SelectNoAlloc, SelectAllocatesNothing) {
  const Image img = test::textured_image(320, 240, 3);
  auto fast = make_fast(Backend::scalar);
  fast->configure(img.shape(), FastParams{});
  const auto corners = fast->run(img.view());
  // Plain ranking, and the spatial budget's two passes (the paper preset's 5x5 cells).
  for (int cells : {1, 5}) {
    CornerSelector selector;
    SelectParams params;
    params.grid_cols = params.grid_rows = cells;
    selector.configure(img.shape(), params);
    const long before = allocations();
    const auto kept = selector.select(corners);
    EXPECT_EQ(allocations() - before, 0) << cells << "x" << cells;
    EXPECT_EQ(kept.size(), 25u);
  }
}

class LkNoAlloc : public ::testing::TestWithParam<Backend> {};

TEST_P(LkNoAlloc, RunAllocatesNothing) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const Image img0 = test::textured_image(320, 240, 5);
  Image img1(320, 240);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) img1.at(x, y) = img0.at(x > 2 ? x - 2 : 0, y > 1 ? y - 1 : 0);
  std::vector<Point2f> pts, out(25);
  std::vector<std::uint8_t> status(25);
  for (int i = 0; i < 25; ++i) pts.push_back({40.0f + 10.0f * (i % 5) * 5, 40.0f + 30.0f * (i / 5)});
  // Points near the borders too: base-level windows copied into reflected patches.
  pts[0] = {3.5f, 4.25f};
  pts[1] = {317.f, 236.5f};
  auto lk = make_lk(backend);
  LkParams params;
  params.max_points = 25;
  lk->configure(img0.shape(), params);
  const long before = allocations();
  lk->run(img0.view(), img1.view(), pts, out, status);
  lk->run(img0.view(), img1.view(), pts, out, status);
  EXPECT_EQ(allocations() - before, 0) << lk->name();
  int tracked = 0;
  for (auto s : status) tracked += s;
  EXPECT_GT(tracked, 20) << lk->name();
}

// The backends with an lk stage.
INSTANTIATE_TEST_SUITE_P(Backends, LkNoAlloc, ::testing::ValuesIn(stage_ports("lk")),
                         test::BackendName());

class FitNoAlloc : public ::testing::TestWithParam<Backend> {};

TEST_P(FitNoAlloc, RunAllocatesNothing) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  std::vector<FlowVector> flow;
  for (int i = 0; i < 25; ++i) {
    const float x = 20.0f + 11.0f * (i % 5) * 5.0f, y = 20.0f + 9.0f * (i / 5) * 5.0f;
    flow.push_back({x, y, 1.0f + 0.01f * x, -0.5f + 0.02f * y});
  }
  Intrinsics cam;
  cam.cx = 160;
  cam.cy = 120;
  for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
    auto fit = make_fit(backend);
    FitParams params;
    params.model = model;
    params.max_points = 25;
    fit->configure(cam, params);
    const long before = allocations();
    const FitResult r = fit->run(flow, 42);
    fit->run(flow, 43);
    EXPECT_EQ(allocations() - before, 0) << fit->name() << " " << flow_model_name(model);
    EXPECT_TRUE(r.valid);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, FitNoAlloc, ::testing::ValuesIn(stage_ports("fit")),
                         test::BackendName());

TEST(FlowPipelineNoAlloc, ProcessAllocatesNothing) {
  const Image big = test::textured_image(340, 260, 11);
  const Image a = Image::copy_of(big.view().sub(10, 10, 320, 240));
  const Image b = Image::copy_of(big.view().sub(13, 12, 320, 240));
  FlowPipeline pipeline;
  pipeline.configure(a.shape(), FlowConfig{});
  const long before = allocations();
  const FramePairFlow r1 = pipeline.process(a.view(), b.view(), 1.0 / 60, GyroRates{0.1, 0, 0}, 0);
  const FramePairFlow r2 = pipeline.process(b.view(), a.view(), 1.0 / 60, std::nullopt, 1);
  EXPECT_EQ(allocations() - before, 0);
  EXPECT_GT(r1.tracked, 10);
  EXPECT_GT(r2.tracked, 10);
}

// Device-resident mode (fast, lk, fit on opencl): a discontinuity (the first call), the steady
// state and a pair that goes back.
TEST(FlowPipelineNoAlloc, DeviceResidentProcessAllocatesNothing) {
  if (test::skip_unless_available(Backend::opencl)) GTEST_SKIP() << backend_status(Backend::opencl).detail;
  const Image big = test::textured_image(340, 260, 11);
  const Image a = Image::copy_of(big.view().sub(10, 10, 320, 240));
  const Image b = Image::copy_of(big.view().sub(13, 12, 320, 240));
  FlowConfig config;
  config.fast_backend = config.lk_backend = config.fit_backend = Backend::opencl;
  FlowPipeline pipeline;
  pipeline.configure(a.shape(), config);
  ASSERT_TRUE(pipeline.device_resident());
  const long before = allocations();
  const FramePairFlow r1 = pipeline.process(a.view(), b.view(), 1.0 / 60, GyroRates{0.1, 0, 0}, 0);
  const int t1 = r1.tracked;
  const FramePairFlow r2 = pipeline.process(b.view(), a.view(), 1.0 / 60, std::nullopt, 1);
  const int t2 = r2.tracked;
  const FramePairFlow r3 = pipeline.process(b.view(), a.view(), 1.0 / 60, std::nullopt, 2);
  EXPECT_EQ(allocations() - before, 0);
  EXPECT_GT(t1, 10);
  EXPECT_GT(t2, 10);
  EXPECT_GT(r3.tracked, 10);
}

#if LANDSIGHT_HAVE_CAPI
// The C API's flow handle copies each frame into buffers made at create: feeding grey and UYVY
// frames (the first one, which makes no pair, included) allocates nothing, so an autopilot's
// video thread never waits on the heap.
TEST(CApiNoAlloc, FlowFeedAllocatesNothing) {
  const Image big = test::textured_image(340, 260, 11);
  const Image a = Image::copy_of(big.view().sub(10, 10, 320, 240));
  const Image b = Image::copy_of(big.view().sub(13, 12, 320, 240));
  std::vector<std::uint8_t> uyvy(320u * 240u * 2u, 128);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) uyvy[(y * 320u + x) * 2u + 1u] = a.at(x, y);
  ls_camera cam{};
  cam.width = 320;
  cam.height = 240;
  ls_flow* flow = nullptr;
  ASSERT_EQ(ls_flow_create("paper", &cam, "scalar", &flow), LS_OK) << ls_last_error();
  const ls_frame fa{a.data(), 320, 240, 320, LS_PIXEL_GREY};
  const ls_frame fb{b.data(), 320, 240, 320, LS_PIXEL_GREY};
  const ls_frame fu{uyvy.data(), 320, 240, 640, LS_PIXEL_UYVY};
  const double gyro[3] = {0.1, 0.0, -0.05};
  ls_flow_result r1{}, r2{}, r3{}, r4{};
  const long before = allocations();
  const ls_status s1 = ls_flow_feed(flow, &fa, 0.0, gyro, 1.0, &r1);
  const ls_status s2 = ls_flow_feed(flow, &fb, 1.0 / 60, gyro, 1.0, &r2);
  const ls_status s3 = ls_flow_feed_dt(flow, &fu, NAN, nullptr, NAN, &r3);
  const ls_status s4 = ls_flow_feed_dt(flow, &fb, 1.0 / 60, nullptr, NAN, &r4);
  EXPECT_EQ(allocations() - before, 0);
  EXPECT_EQ(s1, LS_OK);
  EXPECT_EQ(s2, LS_OK);
  EXPECT_EQ(s3, LS_OK);
  EXPECT_EQ(s4, LS_OK);
  EXPECT_EQ(r1.has_result, 0);
  EXPECT_GT(r2.tracked, 10);
  EXPECT_GT(r3.tracked, 10);
  EXPECT_GT(r4.tracked, 10);
  ls_flow_destroy(flow);
}
#endif

// A 3-channel image and an integer 30-texton 6x6x3 dictionary drawn from it.
struct AppearanceFixture {
  Image image{160, 120, 3};
  TextonDictionary dictionary;
  LinearRegression regression;
  AppearanceFixture() {
    const Image grey = test::textured_image(160, 120, 21);
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x)
        for (int c = 0; c < 3; ++c) image.at(x, y, c) = grey.at((x + 7 * c) % 160, y);
    dictionary.format = PixelFormat::bgr;
    for (int k = 0; k < dictionary.textons; ++k)
      for (int r = 0; r < 6; ++r)
        for (int col = 0; col < 6; ++col)
          for (int c = 0; c < 3; ++c)
            dictionary.values.push_back(static_cast<float>(image.at(5 * k + col, 40 + r, c)));
    for (int k = 0; k < dictionary.textons; ++k) regression.weights.push_back(0.1 * k);
    regression.intercept = 0.5;
  }
};

class TextonNoAlloc : public ::testing::TestWithParam<Backend> {};

// The integer dictionary (the backend's kernel) and a floating-point one (the scalar int64 kernel).
TEST_P(TextonNoAlloc, RunAllocatesNothing) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const AppearanceFixture f;
  TextonDictionary fractional = f.dictionary;
  for (float& v : fractional.values) v += 0.25f;
  for (const TextonDictionary* d : {&f.dictionary, static_cast<const TextonDictionary*>(&fractional)}) {
    auto texton = make_texton(backend);
    texton->configure(f.image.shape(), *d, 25);
    std::vector<PatchPosition> positions(25);
    std::vector<std::uint16_t> labels(25);
    std::vector<float> histogram(30);
    const long before = allocations();
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      draw_patch_positions(0, 0, 160, 120, 6, seed, positions);
      texton->run(f.image.view(), positions, labels, histogram);
    }
    EXPECT_EQ(allocations() - before, 0) << texton->name();
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, TextonNoAlloc,
                         ::testing::Values(Backend::scalar, Backend::sse41, Backend::avx2, Backend::neon, Backend::opencl),
                         test::BackendName());

class SegmentNoAlloc : public ::testing::TestWithParam<Backend> {};

// Both modes, and exact mode on both of its paths: the integer dictionary (fast path, the
// backend's kernel; with 40 textons the scalar kernel) and a floating-point one (wide path).
TEST_P(SegmentNoAlloc, RunAllocatesNothingInBothModes) {
  const Backend backend = GetParam();
  if (test::skip_unless_available(backend)) GTEST_SKIP() << backend_status(backend).detail;
  const AppearanceFixture f;
  TextonDictionary floats = f.dictionary;
  for (float& v : floats.values) v += 0.5f;
  TextonDictionary many = f.dictionary;
  many.textons = 40;
  many.values.insert(many.values.end(), f.dictionary.values.begin(),
                     f.dictionary.values.begin() + 10 * static_cast<std::ptrdiff_t>(f.dictionary.texton_length()));
  LinearRegression many_reg = f.regression;
  many_reg.weights.resize(40, 0.25);
  struct Case {
    const char* what;
    SegmentMode mode;
    const TextonDictionary* dictionary;
    const LinearRegression* regression;
  };
  const Case cases[] = {{"exact", SegmentMode::exact, &f.dictionary, &f.regression},
                        {"sampled", SegmentMode::sampled, &f.dictionary, &f.regression},
                        {"exact, float dictionary", SegmentMode::exact, &floats, &f.regression},
                        {"exact, 40 textons", SegmentMode::exact, &many, &many_reg}};
  for (const Case& c : cases) {
    auto segment = make_segment(backend);
    SegmentParams params;
    params.mode = c.mode;
    segment->configure(f.image.shape(), *c.dictionary, *c.regression, params);
    std::vector<float> map(static_cast<std::size_t>(segment->grid().rows) * segment->grid().cols);
    const long before = allocations();
    segment->run(f.image.view(), map);
    segment->run(f.image.view(), map);
    EXPECT_EQ(allocations() - before, 0) << segment->name() << " " << c.what;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, SegmentNoAlloc,
                         ::testing::Values(Backend::scalar, Backend::sse41, Backend::avx2, Backend::avx512,
                                           Backend::neon, Backend::opencl),
                         test::BackendName());

}  // namespace
}  // namespace landsight

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
