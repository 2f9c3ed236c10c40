// The defaults experiment's parts with known answers: its settings hold, in every family, the
// landsight preset's value once and the paper preset's value once (read from the preset files);
// a flight rendered once and recorded under several variants gives each variant exactly what
// recording it alone gives; the noise-floor rows change nothing but the dictionary's sample.
#include <gtest/gtest.h>

#include <array>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "eval/defaults_eval.h"
#include "eval/scene_record.h"
#include "io/preset_file.h"
#include "landsight/error.h"
#include "synth/builtin_scenes.h"

namespace landsight::eval {
namespace {

// The fields the settings change, as one comparable tuple.
std::array<int, 10> swept_fields(const io::Preset& p) {
  return {p.select.max_corners, p.select.grid_cols,          p.select.grid_rows,
          p.ssl.texton_patches, p.ssl.dictionary.textons,    p.ssl.dictionary.patch_size,
          p.segment.window,     p.segment.stride,            static_cast<int>(p.ssl.regression.features),
          static_cast<int>(p.ssl.regression.target)};
}

// Per setting family, how many of its rows applied to `start` give the fields of `target`.
std::map<std::string, int> rows_matching(const io::Preset& start, const io::Preset& target,
                                         bool paper_only) {
  std::map<std::string, int> out;
  for (const DefaultsSetting& s : defaults_settings()) {
    if (s.dictionary_offset != 0) continue;  // the noise floor, not a setting
    out.try_emplace(s.setting, 0);
    if (paper_only && !s.paper) continue;
    io::Preset p = start;
    for (const std::string& o : s.overrides) io::apply_override(p, o);
    out[s.setting] += swept_fields(p) == swept_fields(target);
  }
  return out;
}

TEST(EvalDefaults, EveryFamilyHoldsTheDefaultOnce) {
  const io::Preset landsight = io::load_preset("landsight");
  const std::map<std::string, int> n = rows_matching(landsight, landsight, false);
  EXPECT_EQ(n.size(), 8u) << "corners, patches, textons, features, target, patch size, window, stride";
  for (const auto& [family, count] : n) EXPECT_EQ(count, 1) << family;
}

TEST(EvalDefaults, EveryFamilyMarksThePapersValue) {
  // The paper preset's value of each family, set on the landsight preset one family at a time.
  const io::Preset landsight = io::load_preset("landsight");
  const io::Preset paper = io::load_preset("paper");
  for (const DefaultsSetting& s : defaults_settings()) {
    if (!s.paper) continue;
    io::Preset p = landsight;
    for (const std::string& o : s.overrides) io::apply_override(p, o);
    const std::array<int, 10> got = swept_fields(p), want = swept_fields(paper), base = swept_fields(landsight);
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (got[i] != base[i]) {
        EXPECT_EQ(got[i], want[i]) << s.setting << " " << s.value << " field " << i;
      }
    }
  }
  std::set<std::string> marked;
  for (const DefaultsSetting& s : defaults_settings())
    if (s.paper) {
      EXPECT_TRUE(marked.insert(s.setting).second) << s.setting << " marks two paper values";
    }
  EXPECT_EQ(marked.size(), 8u);
}

TEST(EvalDefaults, TheNoiseFloorRowsChangeOnlyTheDictionarySample) {
  std::set<int> offsets;
  for (const DefaultsSetting& s : defaults_settings()) {
    if (s.dictionary_offset == 0) continue;
    EXPECT_TRUE(s.overrides.empty()) << s.value;
    EXPECT_FALSE(s.paper);
    EXPECT_TRUE(offsets.insert(s.dictionary_offset).second) << "two rows with one sample";
  }
  EXPECT_GE(offsets.size(), 2u);
}

TEST(EvalDefaults, EverySettingIsAValidPreset) {
  const io::Preset landsight = io::load_preset("landsight");
  for (const DefaultsSetting& s : defaults_settings()) {
    io::Preset p = landsight;
    for (const std::string& o : s.overrides) io::apply_override(p, o);
    EXPECT_NO_THROW(p.validate()) << s.setting << " " << s.value;
  }
}

TEST(EvalDefaults, VariantsOfOneRenderingEqualSeparateRecordings) {
  synth::Scene scene = synth::builtin_scene("meadow-cars").scene;
  RecordOptions a;
  a.preset = io::load_preset("landsight");
  a.frames = 6;
  a.keyframes = 2;
  a.appearance_patches = 20;
  RecordOptions b = a;
  b.preset = io::load_preset("paper");  // 25 strongest corners: other eps*
  b.appearance_patches = 7;
  io::apply_override(b.preset, "ssl.patch_size=8");
  const synth::TextureSearch textures = synth::default_texture_search();
  const std::vector<RecordOptions> both = {a, b};
  const std::vector<SceneRecord> v = record_scene_variants(scene, "meadow-cars", textures, both);
  ASSERT_EQ(v.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const SceneRecord alone = record_scene(scene, "meadow-cars", textures, both[k]);
    ASSERT_EQ(v[k].frames.size(), alone.frames.size());
    for (std::size_t f = 0; f < alone.frames.size(); ++f) {
      EXPECT_EQ(v[k].frames[f].eps_star, alone.frames[f].eps_star) << k << " frame " << f;
      EXPECT_EQ(v[k].frames[f].corners, alone.frames[f].corners);
      EXPECT_EQ(v[k].frames[f].obstacle_fraction, alone.frames[f].obstacle_fraction);
    }
    EXPECT_EQ(v[k].patch_size, alone.patch_size);
    EXPECT_EQ(v[k].patches_per_frame, alone.patches_per_frame);
    ASSERT_EQ(v[k].atlas.shape(), alone.atlas.shape());
    EXPECT_TRUE(std::equal(v[k].atlas.data(), v[k].atlas.data() + v[k].atlas.stride() * v[k].atlas.height(),
                           alone.atlas.data()));
    ASSERT_EQ(v[k].keyframes.size(), alone.keyframes.size());
    EXPECT_EQ(v[k].endpoint_errors, alone.endpoint_errors);
  }
  EXPECT_EQ(v[1].patch_size, 8);
  EXPECT_EQ(v[1].patches_per_frame, 7);

  RecordOptions other_frames = a;
  other_frames.frames = 5;
  const std::vector<RecordOptions> mismatched = {a, other_frames};
  EXPECT_THROW(record_scene_variants(scene, "meadow-cars", textures, mismatched), Error);
}

}  // namespace
}  // namespace landsight::eval
