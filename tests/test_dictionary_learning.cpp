// Dictionary learning: winner-take-all clustering recovers well-separated centres, is
// deterministic for a seed, respects the budget, and rounds to integers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "landsight/dictionary_learning.h"
#include "landsight/error.h"

namespace landsight {
namespace {

constexpr int kPatch = 4;

// Images of one centre each (a uniform grey level plus uniform noise in [-noise, noise]), the
// centres in turn (round robin), so the first training patches cover every centre: winner-take-all
// without neighbourhood cannot move textons that never win, so it needs such a start.
std::vector<Image> clustered_images(const std::vector<int>& centres, int count, int noise,
                                    std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Image> out;
  for (int i = 0; i < count; ++i) {
    const int c = centres[static_cast<std::size_t>(i) % centres.size()];
    Image image(24, 24, 1);
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) {
        const int v = c + static_cast<int>(rng.below(static_cast<std::uint32_t>(2 * noise + 1))) - noise;
        image.at(x, y) = static_cast<std::uint8_t>(v);
      }
    out.push_back(std::move(image));
  }
  return out;
}

std::vector<ImageView> views(const std::vector<Image>& images) {
  std::vector<ImageView> v;
  for (const Image& i : images) v.push_back(i.view());
  return v;
}

DictionaryLearningParams grey_params(int textons) {
  DictionaryLearningParams p;
  p.format = PixelFormat::grey;
  p.textons = textons;
  p.patch_size = kPatch;
  p.patches_per_image = 20;
  p.patch_budget = 20000;
  p.seed = 7;
  return p;
}

TEST(DictionaryLearning, RecoversWellSeparatedCentres) {
  const std::vector<int> centres = {20, 70, 125, 180, 235};
  const auto images = clustered_images(centres, 800, 6, 3);
  const auto v = views(images);
  for (LearningRateSchedule schedule : {LearningRateSchedule::constant, LearningRateSchedule::decaying}) {
    DictionaryLearningParams p = grey_params(5);
    p.patches_per_image = 1;
    p.patch_budget = 4000;
    p.schedule = schedule;
    p.alpha = schedule == LearningRateSchedule::constant ? 0.05 : 0.5;
    p.half_life = 100.0;  // a short run: decay within it
    const TextonDictionary d = learn_dictionary(v, p);
    ASSERT_EQ(d.values.size(), 5u * kPatch * kPatch);
    std::vector<int> found(centres.size(), 0);
    double worst = 0.0;
    for (int k = 0; k < 5; ++k) {
      // Every value of the texton, not just its mean, must be near one centre.
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_c = 0;
      for (std::size_t c = 0; c < centres.size(); ++c) {
        double dev = 0.0;
        for (int i = 0; i < kPatch * kPatch; ++i)
          dev = std::max(dev, std::fabs(double(d.values[static_cast<std::size_t>(k * kPatch * kPatch + i)]) - centres[c]));
        if (dev < best) {
          best = dev;
          best_c = c;
        }
      }
      worst = std::max(worst, best);
      EXPECT_LE(best, 3.0) << "texton " << k << " " << learning_rate_schedule_name(schedule);
      ++found[best_c];
    }
    std::printf("%s: worst |texton value - centre| = %.1f\n",
                std::string(learning_rate_schedule_name(schedule)).c_str(), worst);
    for (std::size_t c = 0; c < centres.size(); ++c)
      EXPECT_EQ(found[c], 1) << "centre " << centres[c] << " " << learning_rate_schedule_name(schedule);
  }
}

TEST(DictionaryLearning, RunningMeanMakesEachTextonTheMeanOfItsPatches) {
  // Two textons, initialised (first_distinct) from patches of 10 and 200; then patches of the
  // grey levels below, each nearest to one of them. running_mean makes each texton the exact
  // mean of its initial patch and every patch it won: (10 + 20 + 30 + 60) / 4 = 30 and
  // (200 + 220 + 180) / 3 = 200, every value alike.
  DictionaryLearningParams p = grey_params(2);
  p.schedule = LearningRateSchedule::running_mean;
  DictionaryLearner learner(p);
  Image atlas(kPatch * 7, kPatch, 1);
  const int levels[] = {10, 200, 20, 220, 30, 180, 60};
  std::vector<PatchPosition> positions;
  for (int i = 0; i < 7; ++i) {
    for (int y = 0; y < kPatch; ++y)
      for (int x = 0; x < kPatch; ++x) atlas.at(i * kPatch + x, y) = static_cast<std::uint8_t>(levels[i]);
    positions.push_back({i * kPatch, 0});
  }
  learner.add_patches(atlas.view(), positions);
  const std::vector<double>& v = learner.values();
  for (int i = 0; i < kPatch * kPatch; ++i) {
    EXPECT_DOUBLE_EQ(v[static_cast<std::size_t>(i)], 30.0) << i;
    EXPECT_DOUBLE_EQ(v[static_cast<std::size_t>(kPatch * kPatch + i)], 200.0) << i;
  }
  EXPECT_EQ(parse_learning_rate_schedule("running_mean"), LearningRateSchedule::running_mean);
  EXPECT_EQ(learning_rate_schedule_name(LearningRateSchedule::running_mean), "running_mean");
}

TEST(DictionaryLearning, DeterministicForASeedAndIntegerValued) {
  const auto images = clustered_images({30, 100, 200}, 200, 20, 5);
  const auto v = views(images);
  DictionaryLearningParams p = grey_params(8);
  const TextonDictionary a = learn_dictionary(v, p);
  const TextonDictionary b = learn_dictionary(v, p);
  EXPECT_EQ(a.values, b.values);
  for (float x : a.values) {
    EXPECT_EQ(x, std::nearbyint(x));
    EXPECT_GE(x, 0.0f);
    EXPECT_LE(x, 255.0f);
  }
  p.seed = 8;
  const TextonDictionary c = learn_dictionary(v, p);
  EXPECT_NE(a.values, c.values);
  p.init = DictionaryInit::random_patches;
  EXPECT_EQ(learn_dictionary(v, p).values, learn_dictionary(v, p).values);
  EXPECT_NO_THROW(a.validate());
}

TEST(DictionaryLearning, BudgetStopsLearning) {
  const auto images = clustered_images({30, 100, 200}, 100, 20, 5);
  DictionaryLearningParams p = grey_params(4);
  p.patch_budget = 250;
  DictionaryLearner learner(p);
  int used_images = 0;
  for (const Image& image : images) {
    if (learner.done()) break;
    learner.add_image(image.view());
    ++used_images;
  }
  EXPECT_TRUE(learner.done());
  EXPECT_EQ(learner.patches_used(), 250);
  EXPECT_EQ(used_images, 13);  // 20 patches per image
  const auto before = learner.values();
  learner.add_image(images[50].view());
  EXPECT_EQ(learner.values(), before);
}

TEST(DictionaryLearning, QuantisationErrorFallsWithLearning) {
  const auto images = clustered_images({20, 70, 125, 180, 235}, 400, 6, 9);
  const auto v = views(images);
  DictionaryLearningParams p = grey_params(5);
  p.patch_budget = 5;  // init only
  const double untrained = quantisation_error(learn_dictionary(v, p), v, 10, 1);
  p.patch_budget = 8000;
  const double trained = quantisation_error(learn_dictionary(v, p), v, 10, 1);
  EXPECT_LT(trained, untrained);
  // Noise uniform in [-6, 6] has variance 14 per value: 16 values -> about 224 per patch.
  EXPECT_LT(trained, 16 * 14.0 * 1.3);
}

TEST(DictionaryLearning, ColourFormatsAndErrors) {
  DictionaryLearningParams p;
  p.format = PixelFormat::uyvy;
  p.textons = 3;
  p.patch_size = 2;
  DictionaryLearner learner(p);
  Image grey(16, 16, 1);
  EXPECT_THROW(learner.add_image(grey.view()), Error);  // wrong channel count
  Image tiny(1, 1, 2);
  EXPECT_THROW(learner.add_image(tiny.view()), Error);  // patch does not fit
  Image flat(16, 16, 2, 9);
  learner.add_image(flat.view());
  EXPECT_FALSE(learner.initialised());  // only one distinct patch
  EXPECT_THROW(learner.dictionary(), Error);

  DictionaryLearningParams bad;
  bad.alpha = 0.0;
  EXPECT_THROW(bad.validate(), Error);
  bad = {};
  bad.half_life = -1.0;
  EXPECT_THROW(bad.validate(), Error);
  bad = {};
  bad.patch_budget = 10;
  EXPECT_THROW(bad.validate(), Error);
  bad = {};
  bad.textons = 0;
  EXPECT_THROW(bad.validate(), Error);
  EXPECT_EQ(parse_learning_rate_schedule("decaying"), LearningRateSchedule::decaying);
  EXPECT_EQ(parse_dictionary_init("random_patches"), DictionaryInit::random_patches);
  EXPECT_THROW(parse_learning_rate_schedule("linear"), Error);
  EXPECT_THROW(parse_dictionary_init("kmeans++"), Error);
}

}  // namespace
}  // namespace landsight
