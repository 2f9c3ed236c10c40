#include "bench_appearance_data.h"

#include <map>
#include <tuple>
#include <utility>

#include "bench_frames.h"
#include "landsight/dictionary_learning.h"

namespace landsight::bench {
namespace {

AppearanceData make_data(int width, int height, int textons) {
  const FramePair& a = frame_pair(width, height);
  AppearanceData d;
  d.colour = Image(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      d.colour.at(x, y, 0) = a.first.at(x, y);
      d.colour.at(x, y, 1) = a.second.at(x, y);
      d.colour.at(x, y, 2) = a.first.at(width - 1 - x, y);
    }
  DictionaryLearningParams params;
  params.format = PixelFormat::bgr;
  params.patches_per_image = 2000;
  params.patch_budget = 20000;
  params.textons = textons;
  DictionaryLearner learner(params);
  while (!learner.done()) learner.add_image(d.colour.view());
  d.dictionary = learner.dictionary();
  for (int k = 0; k < d.dictionary.textons; ++k) d.regression.weights.push_back(0.01 * k);
  d.regression.intercept = 0.1;
  return d;
}

}  // namespace

const AppearanceData& appearance_data(int width, int height, int textons) {
  static std::map<std::tuple<int, int, int>, AppearanceData> cache;
  const auto key = std::make_tuple(width, height, textons);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, make_data(width, height, textons)).first;
  return it->second;
}

}  // namespace landsight::bench
