// The scoring of the segmentation and of the landing strategies (eval/scoring.h) on hand-built
// inputs with known answers; the segment stage (scalar) is the oracle of the strided map.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "eval/scoring.h"
#include "landsight/error.h"
#include "landsight/segment.h"

namespace landsight::eval {
namespace {

// A grey image: left half a checkerboard (the "obstacle"), right half flat grey with a ramp.
Image test_image(int w, int h) {
  Image img(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) = static_cast<std::uint8_t>(x < w / 2 ? (((x + y) & 1) ? 230 : 20) : 100 + (x + 3 * y) % 9);
  return img;
}

// Three 4x4 grey textons: the checkerboard in both phases and flat grey; eps-hat = the share
// of checkerboard positions.
AppearanceModel test_model() {
  AppearanceModel m;
  TextonDictionary& d = m.dictionary;
  d.format = PixelFormat::grey;
  d.patch_size = 4;
  d.textons = 3;
  d.values.resize(3 * 16);
  for (int i = 0; i < 16; ++i) {
    const bool odd = ((i % 4) + (i / 4)) & 1;
    d.values[static_cast<std::size_t>(i)] = odd ? 230.0f : 20.0f;
    d.values[static_cast<std::size_t>(16 + i)] = odd ? 20.0f : 230.0f;
    d.values[static_cast<std::size_t>(32 + i)] = 104.0f;
  }
  m.regression.weights = {1.0, 1.0, 0.0};
  m.regression.intercept = 0.0;
  m.threshold = 0.5;
  return m;
}

// The segment stage's exact map (window 16, stride 4) of img under m, and the stage for its labels.
struct StageMap {
  SegmentParams params;
  std::unique_ptr<SegmentStage> stage;
  std::vector<float> map;
};
StageMap exact_stage_map(const Image& img, const AppearanceModel& m) {
  StageMap out;
  out.params.window = 16;
  out.params.stride = 4;
  out.params.mode = SegmentMode::exact;
  out.stage = make_segment(Backend::scalar);
  out.stage->configure(img.shape(), m.dictionary, m.regression, out.params);
  out.map.resize(static_cast<std::size_t>(out.stage->grid().rows) * out.stage->grid().cols);
  out.stage->run(img.view(), out.map);
  return out;
}

TEST(EvalScoring, StridedMapAtStrideOneIsTheSegmentStage) {
  const Image img = test_image(64, 48);
  const AppearanceModel m = test_model();
  const StageMap sm = exact_stage_map(img, m);
  const SegmentParams& p = sm.params;
  const SegmentStage* stage = sm.stage.get();
  const std::vector<float>& map = sm.map;
  const std::vector<float> mine =
      strided_exact_map(stage->labels(), img.shape(), 4, m.regression, p.window, p.stride, 1);
  ASSERT_EQ(mine.size(), map.size());
  for (std::size_t i = 0; i < map.size(); ++i) EXPECT_NEAR(mine[i], map[i], 1e-5) << i;
  // Windows wholly on the checkerboard read 1, wholly on the flat half 0, at every stride.
  for (int s : {1, 2, 3}) {
    const std::vector<float> m2 =
        strided_exact_map(stage->labels(), img.shape(), 4, m.regression, p.window, p.stride, s);
    const int cols = stage->grid().cols;
    EXPECT_FLOAT_EQ(m2[0], 1.0f) << "stride " << s;
    EXPECT_FLOAT_EQ(m2[static_cast<std::size_t>(cols - 1)], 0.0f) << "stride " << s;
  }
  EXPECT_THROW(strided_exact_map(stage->labels(), img.shape(), 4, m.regression, 16, 4, 0), Error);
}

TEST(EvalScoring, StridedMapInSqrtFeaturesIsTheSegmentStageToo) {
  // A regression in sqrt(q): windows counted, not box sums; at stride 1 the stage's map.
  const Image img = test_image(64, 48);
  AppearanceModel m = test_model();
  m.regression.features = RegressionFeatures::sqrt;
  const StageMap sm = exact_stage_map(img, m);
  const SegmentParams& p = sm.params;
  const SegmentStage* stage = sm.stage.get();
  const std::vector<float>& map = sm.map;
  // Wholly on the checkerboard: its 13 x 13 positions alternate between the two phases, 85 and
  // 84 of them, so sqrt(85 / 169) + sqrt(84 / 169) (the linear model: 1).
  EXPECT_NEAR(map[0], std::sqrt(85.0 / 169.0) + std::sqrt(84.0 / 169.0), 1e-6);
  const std::vector<float> one =
      strided_exact_map(stage->labels(), img.shape(), 4, m.regression, p.window, p.stride, 1);
  ASSERT_EQ(one.size(), map.size());
  for (std::size_t i = 0; i < map.size(); ++i) EXPECT_NEAR(one[i], map[i], 1e-5) << i;
  // Every second position: all of one phase, q = (1, 0, 0): sqrt 1. The flat half: 0.
  for (int s : {2, 3}) {
    const std::vector<float> mine =
        strided_exact_map(stage->labels(), img.shape(), 4, m.regression, p.window, p.stride, s);
    const int cols = stage->grid().cols;
    if (s == 2) {
      EXPECT_FLOAT_EQ(mine[0], 1.0f);
    }
    EXPECT_FLOAT_EQ(mine[static_cast<std::size_t>(cols - 1)], 0.0f) << "stride " << s;
  }
}

TEST(EvalScoring, StridedMapOfALogTargetIsTheSegmentStageToo) {
  // A regression learnt on log(eps* + c): every window's value is exp(min(f, learnt_max)) - c of
  // its linear part f (1 on the checkerboard, 0 on the flat half); here c = 0.5 and the cap at
  // 0.75, so the checkerboard reads exp(0.75) - 0.5 and the flat half exp(0) - 0.5.
  const Image img = test_image(64, 48);
  AppearanceModel m = test_model();
  m.regression.target = RegressionTarget::log;
  m.regression.target_offset = 0.5;
  m.regression.learnt_max = 0.75;
  const StageMap sm = exact_stage_map(img, m);
  const SegmentParams& p = sm.params;
  const int cols = sm.stage->grid().cols;
  EXPECT_NEAR(sm.map[0], std::exp(0.75) - 0.5, 1e-6);
  EXPECT_NEAR(sm.map[static_cast<std::size_t>(cols - 1)], 0.5, 1e-6);
  for (int s : {1, 2, 3}) {
    const std::vector<float> mine =
        strided_exact_map(sm.stage->labels(), img.shape(), 4, m.regression, p.window, p.stride, s);
    ASSERT_EQ(mine.size(), sm.map.size());
    if (s == 1) {
      for (std::size_t i = 0; i < mine.size(); ++i) EXPECT_NEAR(mine[i], sm.map[i], 1e-5) << i;
    }
    EXPECT_NEAR(mine[0], std::exp(0.75) - 0.5, 1e-6) << "stride " << s;
    EXPECT_NEAR(mine[static_cast<std::size_t>(cols - 1)], 0.5, 1e-6) << "stride " << s;
  }
}

TEST(EvalScoring, KeyframeWindowsScoredAgainstTheMask) {
  // One scene, one keyframe: the mask marks the checkerboard half as obstacle, so every window
  // with >= 20 % obstacle pixels reads higher than every clear one: AUC 1.
  std::vector<SceneRecord> records(1);
  SceneRecord& r = records[0];
  r.scene.image = {64, 48};
  r.frames.resize(1);
  KeyFrame k;
  k.index = 0;
  k.bgr = test_image(64, 48);
  k.mask = Image(64, 48, 1);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 32; ++x) k.mask.at(x, y) = 1;
  r.keyframes.push_back(k);
  SegmentParams p;
  p.window = 16;
  p.stride = 4;
  const std::vector<SegmentedScene> seg = segment_keyframes(test_model(), records, {{0, 0}}, p, true);
  ASSERT_EQ(seg.size(), 1u);
  EXPECT_EQ(seg[0].keyframes, 1);
  // Window columns: x0 = 0, 4, ..., 48; obstacle share >= 0.2 for x0 <= 28 (x0 + 16 - 32 >= 3.2
  // px of obstacle), none for x0 >= 32.
  EXPECT_EQ(seg[0].strides[0].positive.size(), 8u * 9u);
  EXPECT_EQ(seg[0].strides[0].negative.size(), 5u * 9u);
  for (const WindowScores& w : seg[0].strides) EXPECT_DOUBLE_EQ(w.auc(), 1.0);
  // A frame not among the test frames is not scored.
  EXPECT_TRUE(segment_keyframes(test_model(), records, {{0, 1}}, p, false).empty());
}

TEST(EvalScoring, WindowScoresAuc) {
  WindowScores w;
  EXPECT_TRUE(std::isnan(w.auc()));
  w.positive = {0.9f, 0.8f};
  w.negative = {0.1f, 0.85f};
  EXPECT_DOUBLE_EQ(w.auc(), 0.75);  // 3 of the 4 pairs ordered
}

TEST(EvalScoring, FlyingLandingPicksTheMiddleOfTheLongestSafeRun) {
  SceneRecord r;
  r.scene.fps = 2.0;  // stretches of 4 s = 8 frames
  // 16 frames: stretch 1 (0-7): safe run 1-6, its middle (3) free; stretch 2 (8-15): safe run
  // 8-11, middle 9 on an obstacle (the footprint), a free frame exists (14).
  for (int f = 0; f < 16; ++f) {
    FrameRecord fr;
    fr.index = f;
    fr.moving = true;
    fr.speed = 1.0;
    fr.flow_valid = true;
    fr.threshold = 0.5;
    const bool safe = (f >= 1 && f <= 6) || (f >= 8 && f <= 11);
    fr.eps_star = safe ? 0.1 : 0.9;
    fr.footprint_obstacle = (f == 9) ? 0.3 : 0.0;
    r.frames.push_back(fr);
  }
  const FlyingLanding l = flying_landing(r, 0.3);
  EXPECT_EQ(l.stretches.decisions, 2);
  EXPECT_EQ(l.stretches.chosen, 2);
  EXPECT_EQ(l.stretches.free, 1);
  EXPECT_DOUBLE_EQ(l.stretches.rate(), 0.5);
  EXPECT_EQ(l.flight.chosen, 1);  // the whole flight: the run 1-6, middle 3: free
  EXPECT_EQ(l.flight.free, 1);
  // Too slow to count: no safe run, no choice.
  const FlyingLanding slow = flying_landing(r, 2.0);
  EXPECT_EQ(slow.stretches.decisions, 2);
  EXPECT_EQ(slow.stretches.chosen, 0);
}

}  // namespace
}  // namespace landsight::eval
