// judge_frame (what `landsight predict` computes) and TextonBatch (several groups of patches in
// one texton run): known answers on a two-texton model of black and white patches, and, on
// every texton port, bit-identity with one stage run per group (the way it was computed before
// the groups were batched).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "landsight/error.h"
#include "landsight/judge.h"
#include "landsight/naive_bayes.h"
#include "landsight/novelty.h"
#include "test_support.h"

namespace landsight {
namespace {

// Two grey textons of patch 4: all black (0) and all white (255). eps_hat = 0.2 h0 + 0.9 h1,
// so a black region scores 0.2 and a white one 0.9.
Model black_white_model() {
  Model m;
  m.dictionary.format = PixelFormat::grey;
  m.dictionary.textons = 2;
  m.dictionary.patch_size = 4;
  m.dictionary.values.assign(16, 0.0f);
  m.dictionary.values.resize(32, 255.0f);
  m.regression.weights = {0.2, 0.9};
  m.regression.intercept = 0.0;
  m.params.format = PixelFormat::grey;
  m.params.patches_per_image = 40;
  m.params.roughness_threshold = 0.5;
  m.validate();
  return m;
}

// 60 x 40 grey image: white in the top-right 30 x 20 quarter, black elsewhere.
Image quarter_image() {
  Image img(60, 40, 1, 0);
  for (int y = 0; y < 20; ++y)
    for (int x = 30; x < 60; ++x) img.at(x, y) = 255;
  return img;
}

TEST(Judge, WholeImageAndGridOfKnownRegions) {
  const Model model = black_white_model();
  const Image img = quarter_image();
  JudgeParams p;
  p.every_position = true;
  p.grid_rows = 2;
  p.grid_cols = 2;
  p.height_m = 2.0;
  const FrameJudgement j = judge_frame(model, img.view(), p);

  // Every position of the whole image: 57 x 37; the white ones lie wholly inside the quarter
  // or straddle it: a patch is labelled by its nearest texton (more white pixels than black).
  EXPECT_EQ(j.whole.patches, 57u * 37u);
  ASSERT_EQ(j.cells.size(), 4u);
  // Cells of 30 x 20 px: every position of a cell lies inside one region.
  const double expected[4] = {0.2, 0.9, 0.2, 0.2};
  for (int i = 0; i < 4; ++i) {
    const CellJudgement& c = j.cells[static_cast<std::size_t>(i)];
    EXPECT_EQ(c.row, i / 2);
    EXPECT_EQ(c.col, i % 2);
    EXPECT_EQ(c.judgement.patches, 27u * 17u);
    EXPECT_NEAR(c.judgement.eps_hat, expected[i], 1e-12) << "cell " << i;
    ASSERT_TRUE(c.judgement.obstacle.has_value());
    EXPECT_EQ(*c.judgement.obstacle, i == 1);
    EXPECT_EQ(c.judgement.entropy, 0.0);  // no classifier
  }
  ASSERT_TRUE(j.threshold.has_value());
  EXPECT_EQ(*j.threshold, 0.5);  // the model's
  ASSERT_TRUE(j.landing.has_value());
  EXPECT_EQ(j.landing->index, 0);  // lowest eps_hat, ties to the lowest index
  EXPECT_FALSE(j.landing->no_safe_cell);
  // Cell 0 centre (14.5, 9.5), image centre (29.5, 19.5): offset (-15, -10) px; at 2 m the
  // move is offset * 2 / f.
  EXPECT_DOUBLE_EQ(j.landing->offset_x_px, -15.0);
  EXPECT_DOUBLE_EQ(j.landing->offset_y_px, -10.0);
  EXPECT_DOUBLE_EQ(j.landing->move_x_m, -15.0 * 2.0 / p.camera.fx);
  EXPECT_DOUBLE_EQ(j.landing->move_y_m, -10.0 * 2.0 / p.camera.fy);
}

TEST(Judge, ThresholdAndHeightOptional) {
  Model model = black_white_model();
  model.params.roughness_threshold.reset();
  const Image img = quarter_image();
  JudgeParams p;
  p.grid_rows = 1;
  p.grid_cols = 2;
  const FrameJudgement j = judge_frame(model, img.view(), p);
  EXPECT_FALSE(j.threshold.has_value());
  EXPECT_FALSE(j.whole.obstacle.has_value());
  EXPECT_EQ(j.whole.patches, 40u);  // the model's K
  ASSERT_TRUE(j.landing.has_value());
  EXPECT_EQ(j.landing->index, 0);   // left half: all black
  EXPECT_FALSE(j.landing->no_safe_cell);  // no threshold: every cell counts as safe
  EXPECT_EQ(j.landing->move_x_m, 0.0);    // no height, no metric move
  // A threshold given by the caller overrides the model's absence of one.
  p.threshold = 0.1;
  const FrameJudgement t = judge_frame(model, img.view(), p);
  ASSERT_TRUE(t.whole.obstacle.has_value());
  EXPECT_TRUE(*t.whole.obstacle);
  EXPECT_TRUE(t.landing->no_safe_cell);
}

TEST(Judge, AppearanceThresholdBeforeRoughnessThreshold) {
  // The image's eps-hat: 3/4 black (0.2) + 1/4 white (0.9) of every patch position on average;
  // with every position (deterministic) it is between 0.2 and 0.9, so thresholds on either side
  // of it decide the flag.
  Model model = black_white_model();
  const Image img = quarter_image();
  JudgeParams p;
  p.every_position = true;
  const double eps_hat = judge_frame(model, img.view(), p).whole.eps_hat;
  ASSERT_GT(eps_hat, 0.2);
  ASSERT_LT(eps_hat, 0.5);  // below the roughness threshold 0.5: clear by that rule
  model.params.appearance_threshold = eps_hat - 0.05;  // the model's own obstacle threshold
  const FrameJudgement j = judge_frame(model, img.view(), p);
  ASSERT_TRUE(j.threshold.has_value());
  EXPECT_EQ(*j.threshold, eps_hat - 0.05);
  EXPECT_TRUE(*j.whole.obstacle);
  // The caller's threshold still comes first.
  p.threshold = 0.5;
  EXPECT_FALSE(*judge_frame(model, img.view(), p).whole.obstacle);
}

TEST(Judge, RejectsBadInputWithClearErrors) {
  const Model model = black_white_model();
  const Image img = quarter_image();
  auto message = [&](const ImageView& view, const JudgeParams& p) {
    try {
      judge_frame(model, view, p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const Image bgr(60, 40, 3, 0);
  EXPECT_NE(message(bgr.view(), {}).find("channel"), std::string::npos);
  const Image tiny(3, 3, 1, 0);
  EXPECT_NE(message(tiny.view(), {}).find("smaller than the model's 4x4"), std::string::npos);
  JudgeParams fine_grid;
  fine_grid.grid_rows = 20;
  fine_grid.grid_cols = 20;
  EXPECT_NE(message(img.view(), fine_grid).find("cells of 3x2 px"), std::string::npos);
  JudgeParams bad;
  bad.patches = 0;
  EXPECT_NE(message(img.view(), bad).find("patches"), std::string::npos);
  JudgeParams half_grid;
  half_grid.grid_rows = 3;
  EXPECT_NE(message(img.view(), half_grid).find("grid"), std::string::npos);
  JudgeParams height;
  height.height_m = std::nan("");
  EXPECT_NE(message(img.view(), height).find("height"), std::string::npos);
}

TEST(Judge, GroundScaleResamplesToTheModelsReferenceHeight) {
  Model model = black_white_model();
  model.params.reference_height_m = 1.0;
  const Image img = quarter_image();
  JudgeParams p;
  p.every_position = true;
  p.grid_rows = 2;
  p.grid_cols = 2;
  p.height_m = 2.0;  // twice the reference: the 60 x 40 frame is judged as 120 x 80
  const FrameJudgement j = judge_frame(model, img.view(), p);
  EXPECT_EQ(j.ground_scale, 2.0);
  EXPECT_EQ(j.whole.patches, 117u * 77u);
  ASSERT_EQ(j.cells.size(), 4u);
  const double expected[4] = {0.2, 0.9, 0.2, 0.2};
  for (int i = 0; i < 4; ++i) {
    const CellJudgement& c = j.cells[static_cast<std::size_t>(i)];
    EXPECT_EQ(c.judgement.patches, 57u * 37u) << "cell " << i;  // 60 x 40 cells of the resampled frame
    EXPECT_NEAR(c.judgement.eps_hat, expected[i], 1e-12) << "cell " << i;
    // ... reported in the given frame's pixels.
    EXPECT_EQ(c.rect.x, 30 * (i % 2));
    EXPECT_EQ(c.rect.y, 20 * (i / 2));
    EXPECT_EQ(c.rect.width, 30);
    EXPECT_EQ(c.rect.height, 20);
  }
  ASSERT_TRUE(j.landing.has_value());
  EXPECT_EQ(j.landing->index, 0);
  EXPECT_DOUBLE_EQ(j.landing->offset_x_px, -15.0);
  EXPECT_DOUBLE_EQ(j.landing->offset_y_px, -10.0);
  EXPECT_DOUBLE_EQ(j.landing->move_x_m, -15.0 * 2.0 / p.camera.fx);

  // Within the tolerance, switched off, or without a reference height: the frame as it is.
  JudgeParams near = p;
  near.height_m = 1.05;
  EXPECT_EQ(judge_frame(model, img.view(), near).whole.patches, 57u * 37u);
  JudgeParams off = p;
  off.ground_scale = false;
  const FrameJudgement o = judge_frame(model, img.view(), off);
  EXPECT_EQ(o.ground_scale, 1.0);
  EXPECT_EQ(o.whole.patches, 57u * 37u);
  EXPECT_EQ(ground_scale_factor(black_white_model(), 2.0), 1.0);
  EXPECT_EQ(ground_scale_factor(model, std::nullopt), 1.0);
  EXPECT_EQ(ground_scale_factor(model, 0.5), 0.5);
  EXPECT_EQ(ground_scale_factor(model, 10.0), kMaxGroundScale);
  EXPECT_EQ(ground_scale_factor(model, 0.1), kMinGroundScale);
}

// ---------------------------------------------------------------------------------------------
// Batched groups on every port == one stage run per group, bit for bit.

// Scalar and every other port of `stage`.
std::vector<Backend> stage_backends(std::string_view stage) {
  std::vector<Backend> out{Backend::scalar};
  for (Backend b : test::non_scalar_backends(stage)) out.push_back(b);
  return out;
}

class JudgeBackends : public ::testing::TestWithParam<Backend> {};

TEST_P(JudgeBackends, BatchEqualsOneRunPerGroup) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  TextonDictionary d;
  d.format = PixelFormat::grey;
  d.textons = 7;
  d.patch_size = 5;
  for (int i = 0; i < 7 * 25; ++i) d.values.push_back(static_cast<float>((i * 37) % 256));
  const Image img = test::textured_image(97, 61, 5);
  const Shape shape{img.width(), img.height()};

  const std::vector<std::size_t> sizes = {25, 0, 300, 1, 64};
  std::vector<PatchPosition> positions;
  std::vector<std::vector<PatchPosition>> groups;
  for (std::size_t g = 0; g < sizes.size(); ++g) {
    std::vector<PatchPosition> grp(sizes[g]);
    if (!grp.empty()) draw_patch_positions(0, 0, shape.width, shape.height, 5, 100 + g, grp);
    positions.insert(positions.end(), grp.begin(), grp.end());
    groups.push_back(grp);
  }
  TextonBatch batch(b);
  batch.configure(shape, d, static_cast<int>(positions.size()));
  std::vector<float> batched(sizes.size() * 7, -1.0f);
  batch.run(img.view(), positions, sizes, batched);
  batch.run(img.view(), positions, sizes, batched);  // twice on one object

  auto stage = make_texton(b);
  stage->configure(shape, d, 300);
  for (std::size_t g = 0; g < sizes.size(); ++g) {
    std::vector<std::uint16_t> labels(sizes[g]);
    std::vector<float> h(7, -1.0f);
    stage->run(img.view(), groups[g], labels, h);
    for (int k = 0; k < 7; ++k) {
      EXPECT_EQ(batched[g * 7 + static_cast<std::size_t>(k)], h[static_cast<std::size_t>(k)])
          << "group " << g << " texton " << k;
    }
  }
  // Sizes that do not add up, or too many positions, are errors.
  const std::vector<std::size_t> wrong = {25, 1};
  std::vector<float> two(14);
  EXPECT_THROW(batch.run(img.view(), positions, wrong, two), Error);
}

// Six grey textons of patch 6 and a fixed regression; with_classifier: a Gaussian Naive Bayes
// and a novelty too.
Model six_texton_model(bool with_classifier) {
  Model model;
  model.dictionary.format = PixelFormat::grey;
  model.dictionary.textons = 6;
  model.dictionary.patch_size = 6;
  for (int i = 0; i < 6 * 36; ++i) model.dictionary.values.push_back(static_cast<float>((i * 53) % 256));
  model.regression.weights = {0.1, 0.7, -0.3, 0.4, 0.05, 0.9};
  model.regression.intercept = 0.02;
  model.params.format = PixelFormat::grey;
  model.params.patches_per_image = 100;
  model.params.roughness_threshold = 0.3;
  if (!with_classifier) {
    model.validate();
    return model;
  }
  // A classifier and a novelty of histograms that differ, so entropy and novelty vary.
  std::vector<std::vector<float>> h;
  std::vector<bool> obstacle;
  for (int i = 0; i < 40; ++i) {
    std::vector<float> q(6, 0.0f);
    q[static_cast<std::size_t>(i % 6)] = 0.5f + 0.01f * static_cast<float>(i);
    q[static_cast<std::size_t>((i + 1) % 6)] = 0.5f - 0.01f * static_cast<float>(i);
    h.push_back(q);
    obstacle.push_back(i % 3 == 0);
  }
  NaiveBayesParams gaussian;  // continuous densities: any change of the histogram moves the entropy
  gaussian.density = NaiveBayesDensity::gaussian;
  model.naive_bayes = NaiveBayes::train(h, obstacle, gaussian);
  model.novelty = NoveltyModel::fit(h);
  model.validate();
  return model;
}

class JudgeVsScalar : public ::testing::TestWithParam<Backend> {};

TEST_P(JudgeVsScalar, SameJudgementAsScalar) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const Model model = six_texton_model(false);
  const Image img = test::textured_image(160, 120, 11);
  JudgeParams p;
  p.grid_rows = 3;
  p.grid_cols = 3;
  p.seed = 9;
  p.height_m = 5.0;
  const FrameJudgement ref = judge_frame(model, img.view(), p);
  p.backend = b;
  const FrameJudgement got = judge_frame(model, img.view(), p);
  EXPECT_EQ(got.whole.histogram, ref.whole.histogram);
  EXPECT_EQ(got.whole.eps_hat, ref.whole.eps_hat);
  ASSERT_EQ(got.cells.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(got.cells[i].judgement.histogram, ref.cells[i].judgement.histogram) << "cell " << i;
  }
  EXPECT_EQ(got.landing->index, ref.landing->index);
}

// ---------------------------------------------------------------------------------------------
// Every position, on every segment port: the histograms of a texton run over every position of
// each group, bit for bit; the entropy and the novelty those of the model's K random positions.


class JudgeEveryPosition : public ::testing::TestWithParam<Backend> {};

TEST_P(JudgeEveryPosition, HistogramsOfEveryPositionEntropyOfK) {
  const Backend b = GetParam();
  if (test::skip_unless_available(b)) GTEST_SKIP() << backend_status(b).detail;
  const Model model = six_texton_model(true);
  const Image img = test::textured_image(161, 119, 3);
  JudgeParams p;
  p.every_position = true;
  p.grid_rows = 3;
  p.grid_cols = 3;
  p.seed = 4;
  p.segment_backend = b;
  const FrameJudgement got = judge_frame(model, img.view(), p);

  // The reference: one scalar texton run over every position of each group.
  const std::vector<CellRect> cells = grid_cells(161, 119, 3, 3);
  std::vector<CellRect> rects{{0, 0, 161, 119}};
  rects.insert(rects.end(), cells.begin(), cells.end());
  std::vector<PatchPosition> positions;
  std::vector<std::size_t> sizes;
  for (const CellRect& r : rects) {
    const std::size_t before = positions.size();
    for (int y = r.y; y + 6 <= r.y + r.height; ++y)
      for (int x = r.x; x + 6 <= r.x + r.width; ++x) positions.push_back({x, y});
    sizes.push_back(positions.size() - before);
  }
  TextonBatch batch(Backend::scalar);
  batch.configure(img.shape(), model.dictionary, static_cast<int>(positions.size()));
  std::vector<float> expected(rects.size() * 6);
  batch.run(img.view(), positions, sizes, expected);
  EXPECT_EQ(got.whole.patches, 156u * 114u);
  EXPECT_EQ(got.whole.histogram, std::vector<float>(expected.begin(), expected.begin() + 6));
  EXPECT_EQ(got.whole.eps_hat, model.regression.predict(got.whole.histogram));
  ASSERT_EQ(got.cells.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(got.cells[i].judgement.patches, sizes[1 + i]) << "cell " << i;
    EXPECT_EQ(got.cells[i].judgement.histogram,
              std::vector<float>(expected.begin() + (1 + i) * 6, expected.begin() + (2 + i) * 6))
        << "cell " << i;
  }

  // Entropy and novelty: those of judging the model's K = 100 random positions (same seed).
  JudgeParams k = p;
  k.every_position = false;
  const FrameJudgement sampled = judge_frame(model, img.view(), k);
  EXPECT_EQ(sampled.whole.patches, 100u);
  EXPECT_NE(sampled.whole.histogram, got.whole.histogram);
  EXPECT_EQ(got.whole.entropy, sampled.whole.entropy);
  // ... which the every-position histogram would not give.
  EXPECT_NE(got.whole.entropy, entropy(model.naive_bayes->posterior(got.whole.histogram)));
  EXPECT_NE(*got.whole.novelty, model.novelty->score(got.whole.histogram));
  ASSERT_TRUE(got.whole.novelty && sampled.whole.novelty);
  EXPECT_EQ(*got.whole.novelty, *sampled.whole.novelty);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(got.cells[i].judgement.entropy, sampled.cells[i].judgement.entropy) << "cell " << i;
  }
}

TEST(Judge, TheModelSaysHowItJudges) {
  Model model = black_white_model();
  const Image img = quarter_image();
  EXPECT_EQ(judge_frame(model, img.view(), {}).whole.patches, 40u);  // K random positions
  model.params.judge_every_position = true;
  EXPECT_EQ(judge_frame(model, img.view(), {}).whole.patches, 57u * 37u);
  JudgeParams k;
  k.patches = 40;  // the caller's K comes first
  EXPECT_EQ(judge_frame(model, img.view(), k).whole.patches, 40u);
}

INSTANTIATE_TEST_SUITE_P(Backends, JudgeEveryPosition, ::testing::ValuesIn(stage_backends("segment")),
                         test::BackendName());
INSTANTIATE_TEST_SUITE_P(Backends, JudgeBackends, ::testing::ValuesIn(stage_backends("texton")),
                         test::BackendName());
INSTANTIATE_TEST_SUITE_P(Backends, JudgeVsScalar, ::testing::ValuesIn(test::non_scalar_backends("texton")),
                         test::BackendName());

}  // namespace
}  // namespace landsight
