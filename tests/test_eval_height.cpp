// The height experiment's parts with known answers: a scaled flight scales every height and
// keeps the path; eps* relative to eq. 8 is eps* / (V f dh / (h (h - dh)) / fps); a model that
// learns it carries over exactly to the same textures flown at another height, where one that
// learns eps* does not; the experiment has a row per environment and factor.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "eval/appearance_eval.h"
#include "eval/experiments.h"
#include "eval/height_eval.h"
#include "eval_records.h"
#include "io/preset_file.h"
#include "landsight/error.h"
#include "landsight/resample.h"
#include "synth/builtin_scenes.h"
#include "synth/scene.h"

namespace landsight::eval {
namespace {

synth::Scene flight_scene() {
  synth::Scene s;
  s.name = "hill";
  s.flight.start_z = 10.0;
  synth::FlightSegment pass;
  pass.kind = synth::SegmentKind::pass;
  pass.to_x = 20.0;
  synth::FlightSegment down;
  down.kind = synth::SegmentKind::vertical;
  down.to_z = 8.0;
  synth::FlightSegment move;
  move.kind = synth::SegmentKind::move;
  move.to_x = 30.0;
  move.to_y = 5.0;
  move.to_z = 12.0;
  s.flight.segments = {pass, down, move};
  synth::Obstacle tree;
  tree.height = 6.0;
  s.obstacles = {tree};
  return s;
}

TEST(EvalHeight, ScaledFlightScalesEveryHeightAndKeepsThePath) {
  const synth::Scene s = scale_flight_height(flight_scene(), 1.5);
  EXPECT_EQ(s.name, "hill@1.5x");
  EXPECT_DOUBLE_EQ(s.flight.start_z, 15.0);
  ASSERT_EQ(s.flight.segments.size(), 3u);
  EXPECT_DOUBLE_EQ(s.flight.segments[0].to_x, 20.0);
  EXPECT_DOUBLE_EQ(s.flight.segments[1].to_z, 12.0);
  EXPECT_DOUBLE_EQ(s.flight.segments[2].to_x, 30.0);
  EXPECT_DOUBLE_EQ(s.flight.segments[2].to_y, 5.0);
  EXPECT_DOUBLE_EQ(s.flight.segments[2].to_z, 18.0);
  EXPECT_DOUBLE_EQ(s.obstacles[0].height, 6.0) << "obstacles keep their size";
  EXPECT_EQ(scale_flight_height(flight_scene(), 2.0).name, "hill@2x");
}

TEST(EvalHeight, ScaledFlightIntoAnObstacleOrABadFactorIsAnError) {
  // Lowest point 8 m * 0.8 = 6.4 m, within 0.5 m of the 6 m tree.
  try {
    scale_flight_height(flight_scene(), 0.8);
    FAIL() << "a flight 0.4 m above its tallest obstacle was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scene 'hill'"), std::string::npos) << what;
    EXPECT_NE(what.find("6.40 m"), std::string::npos) << what;
    EXPECT_NE(what.find("tallest obstacle (6.00 m)"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(scale_flight_height(flight_scene(), 0.82));  // 6.56 m
  EXPECT_THROW(scale_flight_height(flight_scene(), 0.0), Error);
  EXPECT_THROW(scale_flight_height(flight_scene(), -1.0), Error);
  EXPECT_THROW(scale_flight_height(flight_scene(), std::numeric_limits<double>::quiet_NaN()), Error);
}

// synthetic_record's frames flown at `height` m and 2 m/s under a camera of f = 200 px at
// 20 fps with dh = 0.1 m: eps* and the threshold scaled from their values at 2 m by eq. 8, as
// the same obstacles seen from that height would give.
SceneRecord record_at(double height, std::uint32_t seed = 1) {
  SceneRecord r = synthetic_record("s", 90, 0.5, seed);
  r.scene.camera.fx = 200.0;
  r.scene.fps = 20.0;
  r.scene.detect.dh = 0.1;
  const double du = 2.0 * 200.0 * 0.1 / (height * (height - 0.1)) / 20.0;
  const double du_2m = 2.0 * 200.0 * 0.1 / (2.0 * 1.9) / 20.0;
  for (FrameRecord& f : r.frames) {
    f.height = height;
    f.speed = 2.0;
    f.eps_star *= du / du_2m;
    f.threshold *= du / du_2m;
  }
  return r;
}

TEST(EvalHeight, RelativeTargetIsEpsStarOverEq8) {
  const SceneRecord r = record_at(2.0);
  // du = 2 * 200 * 0.1 / (2 * 1.9) / 20 = 1 / 1.9 px/frame.
  EXPECT_NEAR(eq8_px_per_frame(r, r.frames[0]), 1.0 / 1.9, 1e-12);
  const FrameRecord& obstacle = r.frames[10];
  ASSERT_TRUE(obstacle.obstacle);
  EXPECT_NEAR(appearance_target(r, obstacle, true), 1.9, 1e-12);
  EXPECT_DOUBLE_EQ(appearance_target(r, obstacle, false), 1.0);
  FrameRecord hovering = obstacle;
  hovering.speed = 0.0;
  EXPECT_DOUBLE_EQ(eq8_px_per_frame(r, hovering), 0.0);
  EXPECT_THROW(appearance_target(r, hovering, true), Error);
}

TEST(EvalHeight, RelativeModelCarriesOverToAnotherHeight) {
  const std::vector<SceneRecord> records = {record_at(2.0), record_at(4.0)};
  AppearanceOptions plain = grey_options();
  AppearanceOptions relative = plain;
  relative.relative_target = true;
  const AppearanceModel m_plain = train_appearance(records, all_frames(records, 0), plain);
  const AppearanceModel m_rel = train_appearance(records, all_frames(records, 0), relative);
  EXPECT_NEAR(m_plain.threshold, 0.5, 1e-12);
  EXPECT_NEAR(m_rel.threshold, 0.5 * 1.9, 1e-12) << "the threshold in units of du";

  const AppearanceResult rel_low = test_appearance(m_rel, records, all_frames(records, 0));
  const AppearanceResult rel_high = test_appearance(m_rel, records, all_frames(records, 1));
  const AppearanceResult plain_low = test_appearance(m_plain, records, all_frames(records, 0));
  const AppearanceResult plain_high = test_appearance(m_plain, records, all_frames(records, 1));
  // Same textures: both models rank both flights perfectly and predict the same there.
  for (const AppearanceResult* r : {&rel_low, &rel_high, &plain_low, &plain_high}) {
    EXPECT_DOUBLE_EQ(r->auc, 1.0);
  }
  // In units of du the targets are the same at 4 m, so the error is too; in px/frame eps* at
  // 4 m is (2 * 1.9) / (4 * 3.9) = 0.24 of that at 2 m, and the plain model overshoots it.
  EXPECT_NEAR(rel_high.nrmse, rel_low.nrmse, 1e-9);
  EXPECT_LT(plain_low.nrmse, 0.2);
  EXPECT_GT(plain_high.nrmse, 1.0);
  EXPECT_DOUBLE_EQ(rel_high.confusion.tp_rate(), 1.0);
  EXPECT_DOUBLE_EQ(rel_high.confusion.fp_rate(), 0.0);
}

TEST(EvalHeight, ExperimentHasARowPerEnvironmentAndFactor) {
  std::vector<SceneRecord> records = {record_at(2.0, 1), record_at(2.0, 2), record_at(4.0, 1),
                                      record_at(4.0, 2)};
  records[1].environment = records[3].environment = "other";
  const std::vector<double> factor_of = {1.0, 1.0, 2.0, 2.0};
  EvalOptions options;
  options.appearance = grey_options();
  options.train_fraction = 0.5;
  options.jobs = 2;
  const std::vector<HeightRow> rows = height_experiment(records, records, factor_of, {2.0}, options);
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::pair<std::string, double>> expect = {
      {"other", 1.0}, {"other", 2.0}, {"test", 1.0}, {"test", 2.0}};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const HeightRow& r = rows[i];
    EXPECT_EQ(r.environment, expect[i].first) << i;
    EXPECT_DOUBLE_EQ(r.factor, expect[i].second) << i;
    EXPECT_DOUBLE_EQ(r.median_height, 2.0 * r.factor) << i;
    EXPECT_EQ(r.plain.frames, 45) << "the second half of the flight";
    EXPECT_DOUBLE_EQ(r.flow.tp_rate(), 1.0) << i;
    EXPECT_DOUBLE_EQ(r.flow.fp_rate(), 0.0) << i;
    EXPECT_DOUBLE_EQ(r.trained_here.auc, 1.0) << i;
    EXPECT_DOUBLE_EQ(r.plain.auc, 1.0) << i;
    EXPECT_DOUBLE_EQ(r.relative.auc, 1.0) << i;
    EXPECT_DOUBLE_EQ(r.rescaled.auc, 1.0) << i;
    // The flights at 2x show the very patches of those at 1x: the novelty cannot tell them
    // apart (every score tied, AUC 1/2); at 1x the frames are the held-out ones themselves.
    if (r.factor == 1.0) {
      EXPECT_TRUE(std::isnan(r.novelty_auc)) << i;
    } else {
      EXPECT_DOUBLE_EQ(r.novelty_auc, 0.5) << i;
    }
  }
  // A factor with no flights is an error naming it.
  EXPECT_THROW(height_experiment(records, records, factor_of, {3.0}, options), Error);
}

TEST(EvalHeight, AppearanceScaleCutsThePatchesFromTheResampledFrame) {
  const synth::Scene scene = synth::builtin_scene("meadow-cars").scene;
  RecordOptions a;
  a.preset = io::load_preset("landsight");
  a.frames = 4;
  a.keyframes = 1;
  a.appearance_patches = 9;
  RecordOptions b = a;
  b.appearance_scale = 2.0;
  const synth::TextureSearch textures = synth::default_texture_search();
  const std::vector<RecordOptions> both = {a, b};
  const std::vector<SceneRecord> v = record_scene_variants(scene, "meadow-cars", textures, both);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].appearance_image, scene.image);
  EXPECT_EQ(v[1].appearance_image, (Shape{2 * scene.image.width, 2 * scene.image.height}));
  // Same flow and truth; the keyframe's patches are those of the frame enlarged twice.
  ASSERT_EQ(v[1].keyframes.size(), 1u);
  const KeyFrame& key = v[1].keyframes[0];
  EXPECT_EQ(v[0].frames[static_cast<std::size_t>(key.index)].eps_star,
            v[1].frames[static_cast<std::size_t>(key.index)].eps_star);
  const Image big = resample_image(key.bgr.view(), v[1].appearance_image);
  std::vector<PatchPosition> at(9);
  atlas_positions(v[1], key.index, at);
  const ImageView row = atlas_row(v[1], key.index);
  const int ps = v[1].patch_size;
  for (int i = 0; i < 9; ++i) {
    ASSERT_LE(at[static_cast<std::size_t>(i)].x + ps, big.width());
    for (int y = 0; y < ps; ++y)
      for (int x = 0; x < ps * 3; ++x)
        ASSERT_EQ(row.row(y)[i * ps * 3 + x],
                  big.row(at[static_cast<std::size_t>(i)].y + y)[at[static_cast<std::size_t>(i)].x * 3 + x])
            << "patch " << i;
  }
  RecordOptions bad = a;
  bad.appearance_scale = 0.0;
  EXPECT_THROW(record_scene(scene, "meadow-cars", textures, bad), Error);
}

}  // namespace
}  // namespace landsight::eval
