// The evaluation's building blocks on hand-built records with known answers: the folds partition
// the frames as the paper's experiments do, and an appearance model trained on frames whose
// obstacle frames show a texture the clear frames never show ranks them perfectly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "eval/appearance_eval.h"
#include "eval/eval_parts.h"
#include "eval/experiments.h"
#include "eval/report.h"
#include "io/preset_file.h"
#include "landsight/error.h"
#include "synth/scene.h"
#include "eval_records.h"
#include "test_support.h"

namespace landsight::eval {
namespace {

TEST(EvalSplits, KFoldBlocksTestEveryFrameExactlyOnce) {
  std::vector<SceneRecord> records = {synthetic_record("a", 95, 0.5, 1),
                                      synthetic_record("b", 40, 0.5, 2)};
  const std::vector<Fold> folds = kfold_blocks(records, {0, 1}, 9);
  ASSERT_EQ(folds.size(), 9u);
  std::set<std::pair<int, int>> tested;
  for (const Fold& fold : folds) {
    std::set<std::pair<int, int>> train;
    for (const FrameRef& r : fold.train) train.insert({r.scene, r.frame});
    for (const FrameRef& r : fold.test) {
      EXPECT_EQ(train.count({r.scene, r.frame}), 0u) << fold.name;
      EXPECT_TRUE(tested.insert({r.scene, r.frame}).second) << "tested twice";
    }
    EXPECT_EQ(fold.train.size() + fold.test.size(), 135u);
    // Contiguous blocks: block i of a 95-frame scene is frames [95 i / 9, 95 (i + 1) / 9).
    int lo = 1000, hi = -1;
    for (const FrameRef& r : fold.test) {
      if (r.scene != 0) continue;
      lo = std::min(lo, r.frame);
      hi = std::max(hi, r.frame);
    }
    const int i = static_cast<int>(&fold - folds.data());
    EXPECT_EQ(lo, (95 * i + 8) / 9);
    EXPECT_EQ(hi, (95 * (i + 1) + 8) / 9 - 1);
  }
  EXPECT_EQ(tested.size(), 135u);
}

TEST(EvalSplits, KFoldRandomDealsEveryFrameToOneFoldEvenly) {
  std::vector<SceneRecord> records = {synthetic_record("a", 95, 0.5, 1),
                                      synthetic_record("b", 40, 0.5, 2)};
  const std::vector<Fold> folds = kfold_random(records, {0, 1}, 9, 1);
  ASSERT_EQ(folds.size(), 9u);
  std::set<std::pair<int, int>> tested;
  bool any_gap = false;
  for (const Fold& fold : folds) {
    std::set<std::pair<int, int>> train;
    for (const FrameRef& r : fold.train) train.insert({r.scene, r.frame});
    int in_a = 0, in_b = 0, last_a = -1;
    for (const FrameRef& r : fold.test) {
      EXPECT_EQ(train.count({r.scene, r.frame}), 0u) << fold.name;
      EXPECT_TRUE(tested.insert({r.scene, r.frame}).second) << "tested twice";
      if (r.scene == 0) {
        if (last_a >= 0 && r.frame != last_a + 1) any_gap = true;
        last_a = r.frame;
        ++in_a;
      } else {
        ++in_b;
      }
    }
    EXPECT_EQ(fold.train.size() + fold.test.size(), 135u);
    // Each scene's share: 95 / 9 and 40 / 9 frames, rounded either way.
    EXPECT_GE(in_a, 10);
    EXPECT_LE(in_a, 11);
    EXPECT_GE(in_b, 4);
    EXPECT_LE(in_b, 5);
  }
  EXPECT_EQ(tested.size(), 135u);
  EXPECT_TRUE(any_gap) << "random folds came out as contiguous blocks";
  // Deterministic for a seed, different for another.
  const std::vector<Fold> again = kfold_random(records, {0, 1}, 9, 1);
  const std::vector<Fold> other = kfold_random(records, {0, 1}, 9, 2);
  bool differs = false;
  for (std::size_t i = 0; i < folds.size(); ++i) {
    ASSERT_EQ(again[i].test.size(), folds[i].test.size());
    for (std::size_t j = 0; j < folds[i].test.size(); ++j) {
      EXPECT_EQ(again[i].test[j].frame, folds[i].test[j].frame);
      EXPECT_EQ(again[i].test[j].scene, folds[i].test[j].scene);
    }
    if (other[i].test.size() != folds[i].test.size()) {
      differs = true;
    } else {
      for (std::size_t j = 0; j < folds[i].test.size(); ++j) {
        if (other[i].test[j].frame != folds[i].test[j].frame) differs = true;
      }
    }
  }
  EXPECT_TRUE(differs);
}

TEST(EvalSplits, LeaveOneSceneOutAndTimeSplit) {
  std::vector<SceneRecord> records = {synthetic_record("a", 30, 0.5, 1),
                                      synthetic_record("b", 20, 0.5, 2),
                                      synthetic_record("c", 10, 0.5, 3)};
  const std::vector<Fold> folds = leave_one_scene_out(records, {0, 1, 2});
  ASSERT_EQ(folds.size(), 3u);
  for (int held = 0; held < 3; ++held) {
    const Fold& f = folds[static_cast<std::size_t>(held)];
    EXPECT_EQ(f.name, records[static_cast<std::size_t>(held)].name);
    for (const FrameRef& r : f.test) EXPECT_EQ(r.scene, held);
    for (const FrameRef& r : f.train) EXPECT_NE(r.scene, held);
    EXPECT_EQ(f.test.size(), records[static_cast<std::size_t>(held)].frames.size());
    EXPECT_EQ(f.train.size() + f.test.size(), 60u);
  }
  const Fold t = time_split(records, {0}, 0.8, "a");
  ASSERT_EQ(t.train.size(), 24u);
  ASSERT_EQ(t.test.size(), 6u);
  EXPECT_EQ(t.train.back().frame, 23);
  EXPECT_EQ(t.test.front().frame, 24);
}

TEST(EvalAppearance, SeparableTexturesRankPerfectly) {
  std::vector<SceneRecord> records = {synthetic_record("a", 90, 0.5, 1),
                                      synthetic_record("b", 90, 0.5, 7)};
  const AppearanceModel model =
      train_appearance(records, all_frames(records, 0), grey_options());
  EXPECT_EQ(model.samples, 90);
  EXPECT_DOUBLE_EQ(model.threshold, 0.5);
  ASSERT_TRUE(model.naive_bayes.has_value());
  const AppearanceResult r = test_appearance(model, records, all_frames(records, 1));
  EXPECT_EQ(r.frames, 90);
  EXPECT_EQ(r.positives, 30);
  EXPECT_DOUBLE_EQ(r.auc, 1.0);
  EXPECT_DOUBLE_EQ(r.auc_vs_eps, 1.0);  // eps* > threshold is the truth here
  // eps* is an affine function of the checkerboard share, which the histogram measures exactly.
  EXPECT_LT(r.nrmse, 1e-6);
  EXPECT_EQ(r.confusion.tp, 30);
  EXPECT_EQ(r.confusion.fp, 0);
  EXPECT_DOUBLE_EQ(r.naive_bayes_error, 0.0);
  EXPECT_GE(r.mean_entropy, 0.0);
  EXPECT_LE(r.mean_entropy, 1.0);
}

TEST(EvalAppearance, OneClassTestSetHasNoAuc) {
  std::vector<SceneRecord> records = {synthetic_record("a", 90, 0.5, 1),
                                      synthetic_record("b", 9, 0.5, 2)};  // frames 0-8: clear
  const AppearanceModel model =
      train_appearance(records, all_frames(records, 0), grey_options());
  const AppearanceResult r = test_appearance(model, records, all_frames(records, 1));
  EXPECT_EQ(r.positives, 0);
  EXPECT_TRUE(std::isnan(r.auc));
  EXPECT_TRUE(std::isnan(r.auc_vs_eps));
  EXPECT_TRUE(r.roc.empty());
}

TEST(EvalAppearance, TooFewTrainingSamplesIsAnError) {
  std::vector<SceneRecord> records = {synthetic_record("a", 40, 0.5, 1)};
  for (FrameRecord& f : records[0].frames) f.moving = false;  // hovering: no eps* samples
  EXPECT_THROW(train_appearance(records, all_frames(records, 0), grey_options()), Error);
}

}  // namespace
}  // namespace landsight::eval

// The whole evaluation on two short rendered scenes: every output is written, and the JSON holds
// the numbers of the results.
namespace landsight::eval {
namespace {

constexpr const char* kTinyScene = R"(
name = "%NAME%"
environment = "%ENV%"
seed = 3
[ground]
texture = "grass"
texel = 0.03
[[obstacle]]
shape = "box"
x = 0.0
y = 0.0
size = [3.0, 3.0]
height = 3.0
top = "granite"
[flight]
start = [-8.0, 0.0, 10.0]
[[flight.segment]]
kind = "pass"
to = [8.0, 0.0]
speed = 8.0
)";

synth::Scene tiny(const std::string& name, const std::string& env) {
  std::string text = kTinyScene;
  text.replace(text.find("%NAME%"), 6, name);
  text.replace(text.find("%ENV%"), 5, env);
  return synth::parse_scene(text, name);
}

TEST(EvalReport, WritesMarkdownJsonAndPlots) {
  EvalOptions o;
  o.record.preset = io::load_preset("paper");
  const SslParams ssl = o.record.preset.ssl_params();
  o.appearance.dictionary = ssl.dictionary;
  o.record.appearance_patches = 200;
  o.textures.procedural_only = true;
  o.kfold = 2;
  o.jobs = 2;
  const std::vector<SceneInput> scenes = {{tiny("a", "outdoor"), "a"}, {tiny("b", "outdoor"), "b"},
                                          {tiny("c", "indoor"), "c"}};
  const EvalResults r = run_evaluation(scenes, o, {});
  ASSERT_EQ(r.records.size(), 3u);
  EXPECT_EQ(r.records[0].frames.size(), 61u);  // 2 s at 30 fps, plus t = 0
  EXPECT_EQ(r.kfold1.size(), 2u);
  EXPECT_EQ(r.kfold1_blocks.size(), 2u);
  EXPECT_EQ(r.kfold2.size(), 1u);  // only outdoor has two scenes
  EXPECT_FALSE(r.real.available);
  // The corner-coverage diagnostic of Table II, recomputed from the per-frame records.
  for (const DetectionRow& d : r.detection) {
    long on = 0, tracked = 0;
    for (const FrameRecord& f : r.records[static_cast<std::size_t>(d.scene)].frames) {
      EXPECT_LE(f.tracked_on_obstacles, f.tracked);
      if (!(f.moving && f.flow_valid && f.obstacle)) continue;
      on += f.tracked_on_obstacles;
      tracked += f.tracked;
    }
    if (tracked > 0) {
      EXPECT_DOUBLE_EQ(d.obstacle_corner_share, static_cast<double>(on) / tracked);
    }
  }

  test::TempDir dir;
  ReportContext ctx;
  ctx.command = "landsight eval (test)";
  ctx.preset = "paper";
  ctx.appearance_patches = 200;
  ctx.kfold = 2;
  write_report(dir.path(), r, o, ctx);
  const std::string md = test::read_text(dir.path() / "paper-experiments.md");
  EXPECT_NE(md.find("paper Table II"), std::string::npos);
  EXPECT_NE(md.find("| a | outdoor |"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(test::read_text(dir.path() / "paper-experiments.json"));
  ASSERT_EQ(j["scenes"].size(), 3u);
  EXPECT_EQ(j["scenes"][0]["name"], "a");
  EXPECT_EQ(j["scenes"][0]["detection"]["confusion"]["tp"].get<long>(), r.detection[0].confusion.tp);
  EXPECT_EQ(j["scenes"][2]["frames"].size(), r.records[2].frames.size());
  ASSERT_EQ(j["kfold1"].size(), 2u);
  ASSERT_EQ(j["kfold1_blocks"].size(), 2u);
  EXPECT_EQ(j["kfold1_blocks"][0]["name"].get<std::string>().rfind("kfold1-blocks/", 0), 0u);
  EXPECT_NE(md.find("K-fold 1 in blocks of time"), std::string::npos);
  for (const char* f : {"trace_outdoor_a.png", "segment_indoor_c.png", "roc_outdoor_kfold1.png",
                        "roc_outdoor_kfold1-blocks.png", "roc_outdoor_kfold2.png"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path() / "paper-experiments" / f)) << f;
  }

  // The same results from records that went through a part file (what `eval --merge` reads),
  // with any number of jobs: the report is byte-identical.
  Part part;
  part.header.shard = 1;
  part.header.of = 1;
  part.header.scenes = 3;
  part.header.units = {0, 1, 2};
  part.header.settings = {{"test", true}};
  for (std::size_t i = 0; i < r.records.size(); ++i) part.records.emplace_back(static_cast<int>(i), r.records[i]);
  part.real = r.real;
  write_part(dir.path() / "parts", part);
  const Part back = read_part(dir.path() / "parts" / "eval-part-1-of-1.lsev");
  ASSERT_EQ(back.records.size(), 3u);
  std::vector<SceneRecord> records;
  for (const auto& [index, rec] : back.records) {
    const SceneRecord& orig = r.records[static_cast<std::size_t>(index)];
    EXPECT_EQ(scene_bytes(rec.scene), scene_bytes(orig.scene));
    EXPECT_TRUE(std::equal(rec.atlas.data(), rec.atlas.data() + rec.atlas.stride() * rec.atlas.height(),
                           orig.atlas.data(), orig.atlas.data() + orig.atlas.stride() * orig.atlas.height()));
    EXPECT_EQ(rec.endpoint_errors, orig.endpoint_errors);
    EXPECT_EQ(rec.texture_sources, orig.texture_sources);
    records.push_back(rec);
  }
  o.jobs = 1;
  const EvalResults again = analyse(records, *back.real, o, {});
  write_report(dir.path() / "again", again, o, ctx);
  for (const char* f : {"paper-experiments.md", "paper-experiments.json",
                        "paper-experiments/trace_indoor_c.png", "paper-experiments/roc_outdoor_kfold2.png"}) {
    EXPECT_TRUE(test::read_text(dir.path() / f) == test::read_text(dir.path() / "again" / f)) << f;
  }
  EXPECT_EQ(md.find("Everything ran in"), std::string::npos) << "times belong in the timing file";
  EXPECT_NE(test::read_text(dir.path() / "paper-experiments-timing.md").find("Everything ran in"),
            std::string::npos);
}

TEST(EvalParts, ShardsSplitTheUnitsRoundRobin) {
  EXPECT_EQ(shard_units(7, 1, 3), (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(shard_units(7, 3, 3), (std::vector<int>{2, 5}));
  EXPECT_EQ(shard_units(2, 3, 3), (std::vector<int>{}));
  std::vector<int> all;
  for (int i = 1; i <= 4; ++i)
    for (int u : shard_units(19, i, 4)) all.push_back(u);
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), 19u);
  for (int u = 0; u < 19; ++u) EXPECT_EQ(all[static_cast<std::size_t>(u)], u);
  EXPECT_EQ(parse_shard("2/5", "--shard"), std::make_pair(2, 5));
  for (const char* bad : {"0/2", "3/2", "1/0", "", "/", "1/", "a/b", "1/2/3", " 1/2", "-1/2"})
    EXPECT_THROW(parse_shard(bad, "--shard"), Error) << bad;
}

}  // namespace
}  // namespace landsight::eval
