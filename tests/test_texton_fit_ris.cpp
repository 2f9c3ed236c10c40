// The texton and fit ports (stage_ports) against scalar on real frames: shared/data/ris-downward
// (320x240 grey frames of a downward camera). Skipped when the data is absent.
//  - texton: frames as grey; three consecutive frames as the B, G, R planes of a colour image;
//    a frame as luma with a neighbouring frame squeezed around 128 as the UYVY chroma byte.
//    The dictionaries are real patches of another frame (integers, the narrow kernel), plus the
//    AR.Drone 2 float dictionary on the UYVY images (the wide kernel). Sub-views with odd
//    offsets and widths, so strides are not the width; each stage runs twice.
//    Asserted: labels and histograms bit-identical.
//  - fit: the flow of FAST corners tracked by lk/scalar over frame pairs 1, 2 and 5 apart;
//    both models; the same seed. Asserted: identical inlier counts and sets, numbers bit-identical
//    (the contract asks 1e-5 relative; the shared driver gives exactly scalar's winner).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/rng.h"
#include "io/image_io.h"
#include "landsight/fast.h"
#include "landsight/fit.h"
#include "landsight/lk.h"
#include "landsight/texton.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

std::vector<Image> load_frames(int first, int count) {
  std::vector<Image> out;
  const std::string dir = test::shared_data("ris-downward");
  if (dir.empty()) return out;
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d.png", first + i);
    const cv::Mat m = io::read_grey_image(fs::path(dir) / "frames" / name);
    Image img(m.cols, m.rows, 1);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) img.at(x, y) = m.at<std::uint8_t>(y, x);
    out.push_back(std::move(img));
  }
  return out;
}

// Interleaves planes into one image of planes.size() channels.
Image interleave(const std::vector<const Image*>& planes) {
  const int ch = static_cast<int>(planes.size());
  Image out(planes[0]->width(), planes[0]->height(), ch);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x)
      for (int c = 0; c < ch; ++c) out.at(x, y, c) = planes[static_cast<std::size_t>(c)]->at(x, y);
  return out;
}

// A dictionary of `textons` real patches of `image` (integer values), drawn with `seed`.
TextonDictionary patches_of(const Image& image, PixelFormat format, int textons, int patch,
                            std::uint64_t seed) {
  TextonDictionary d;
  d.format = format;
  d.textons = textons;
  d.patch_size = patch;
  std::vector<PatchPosition> at(static_cast<std::size_t>(textons));
  draw_patch_positions(0, 0, image.width(), image.height(), patch, seed, at);
  for (const PatchPosition& p : at)
    for (int r = 0; r < patch; ++r)
      for (int c = 0; c < patch; ++c)
        for (int z = 0; z < image.channels(); ++z)
          d.values.push_back(static_cast<float>(image.at(p.x + c, p.y + r, z)));
  return d;
}

std::vector<Backend> ports(const char* stage) {
  std::vector<Backend> out;
  for (Backend b : stage_ports(stage))
    if (b != Backend::scalar) out.push_back(b);
  return out;
}

class TextonRealFrames : public ::testing::TestWithParam<Backend> {};

TEST_P(TextonRealFrames, LabelsAndHistogramsBitIdentical) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const std::vector<Image> frames = load_frames(700, 6);
  if (frames.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  const Image bgr = interleave({&frames[0], &frames[1], &frames[2]});
  Image chroma = frames[3];
  for (int y = 0; y < chroma.height(); ++y)
    for (int x = 0; x < chroma.width(); ++x)
      chroma.at(x, y) = static_cast<std::uint8_t>(128 + (chroma.at(x, y) - 128) / 4);
  const Image uyvy = interleave({&chroma, &frames[4]});

  TextonDictionary paparazzi;
  const std::string pp = test::shared_data("paparazzi-ssl");
  if (!pp.empty()) {
    std::ifstream in(pp + "/Dictionary_00000.dat");
    paparazzi.format = PixelFormat::uyvy;
    paparazzi.textons = 30;
    paparazzi.patch_size = 6;
    for (double v; in >> v;) paparazzi.values.push_back(static_cast<float>(v));
  }

  struct Case {
    const Image* image;
    PixelFormat format;
    const Image* source;  // whose patches make the dictionary
  };
  const Image bgr_source = interleave({&frames[3], &frames[4], &frames[5]});
  const Image uyvy_source = interleave({&chroma, &frames[5]});
  std::size_t patches = 0, mismatches = 0;
  for (const Case& c : {Case{&frames[0], PixelFormat::grey, &frames[5]},
                        Case{&bgr, PixelFormat::bgr, &bgr_source},
                        Case{&uyvy, PixelFormat::uyvy, &uyvy_source}}) {
    // An odd sub-view: stride = full width, width odd.
    const ImageView view = c.image->view().sub(3, 5, c.image->width() - 8, c.image->height() - 10);
    std::vector<TextonDictionary> dictionaries = {patches_of(*c.source, c.format, 30, 6, 3),
                                                  patches_of(*c.source, c.format, 45, 5, 4)};
    if (c.format == PixelFormat::uyvy && paparazzi.values.size() == 2160u) dictionaries.push_back(paparazzi);
    for (const TextonDictionary& d : dictionaries) {
      SCOPED_TRACE(std::string(pixel_format_name(c.format)) + " " + std::to_string(d.textons) + " textons");
      std::vector<PatchPosition> positions(2000);
      draw_patch_positions(0, 0, view.width, view.height, d.patch_size, 11, positions);
      auto reference = make_texton(Backend::scalar);
      reference->configure(view.shape(), d, 2000);
      std::vector<std::uint16_t> want(positions.size()), got(positions.size());
      std::vector<float> want_hist(static_cast<std::size_t>(d.textons)), hist(want_hist.size());
      reference->run(view, positions, want, want_hist);
      auto stage = make_texton(b);
      stage->configure(view.shape(), d, 2000);
      for (int pass = 0; pass < 2; ++pass) {
        std::fill(got.begin(), got.end(), 0xffff);
        stage->run(view, positions, got, hist);
        std::size_t bad = 0;
        for (std::size_t i = 0; i < got.size(); ++i) bad += got[i] != want[i];
        patches += got.size();
        mismatches += bad;
        EXPECT_EQ(bad, 0u) << "pass " << pass;
        EXPECT_EQ(hist, want_hist) << "pass " << pass;
      }
    }
  }
  std::printf("[texton/%s real frames] %zu patches, %zu label mismatches\n",
              std::string(backend_name(b)).c_str(), patches, mismatches);
}

INSTANTIATE_TEST_SUITE_P(Ports, TextonRealFrames, ::testing::ValuesIn(ports("texton")),
                         test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(TextonRealFrames);

std::vector<FlowVector> tracked_flow(const Image& a, const Image& b) {
  auto fast = make_fast(Backend::scalar);
  fast->configure(a.shape(), FastParams{});
  std::vector<Point2f> pts;
  for (const Corner& k : fast->run(a.view()))
    pts.push_back({static_cast<float>(k.x), static_cast<float>(k.y)});
  if (pts.size() > 400) pts.resize(400);
  auto lk = make_lk(Backend::scalar);
  lk->configure(a.shape(), LkParams{});
  std::vector<Point2f> out(pts.size());
  std::vector<std::uint8_t> status(pts.size());
  lk->run(a.view(), b.view(), pts, out, status);
  std::vector<FlowVector> flow;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (status[i]) flow.push_back({pts[i].x, pts[i].y, out[i].x - pts[i].x, out[i].y - pts[i].y});
  return flow;
}

class FitRealFlow : public ::testing::TestWithParam<Backend> {};

TEST_P(FitRealFlow, SameInliersAndNumbersAsScalar) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const std::vector<Image> frames = load_frames(800, 6);
  if (frames.empty()) GTEST_SKIP() << "shared/data/ris-downward is absent";
  const Intrinsics camera = Intrinsics{}.resolved(frames[0].width(), frames[0].height());
  int runs = 0, valid = 0;
  for (int gap : {1, 2, 5}) {
    const std::vector<FlowVector> flow = tracked_flow(frames[0], frames[static_cast<std::size_t>(gap)]);
    ASSERT_GT(flow.size(), 20u);
    for (FlowModel model : {FlowModel::quadratic, FlowModel::linear}) {
      SCOPED_TRACE("gap " + std::to_string(gap) + " " + std::string(flow_model_name(model)));
      FitParams params;
      params.model = model;
      params.hypotheses = 100;
      auto reference = make_fit(Backend::scalar);
      reference->configure(camera, params);
      auto stage = make_fit(b);
      stage->configure(camera, params);
      for (std::uint64_t seed : {1u, 7u}) {
        const FitResult e = reference->run(flow, seed);
        for (int pass = 0; pass < 2; ++pass) {
          const FitResult r = stage->run(flow, seed);
          ++runs;
          valid += r.valid ? 1 : 0;
          ASSERT_EQ(r.valid, e.valid);
          EXPECT_EQ(r.inliers_u, e.inliers_u);
          EXPECT_EQ(r.inliers_v, e.inliers_v);
          EXPECT_EQ(r.pu, e.pu);
          EXPECT_EQ(r.pv, e.pv);
          EXPECT_EQ(r.eps_u, e.eps_u);
          EXPECT_EQ(r.eps_v, e.eps_v);
          EXPECT_EQ(r.divergence_per_frame, e.divergence_per_frame);
        }
      }
    }
  }
  std::printf("[fit/%s real flow] %d runs compared with scalar, %d valid\n",
              std::string(backend_name(b)).c_str(), runs, valid);
  EXPECT_GT(valid, 0);
}

INSTANTIATE_TEST_SUITE_P(Ports, FitRealFlow, ::testing::ValuesIn(ports("fit")), test::BackendName());
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FitRealFlow);

}  // namespace
}  // namespace landsight
