// The on-board (Paparazzi SSL) model files: import of the real flown pair, export and re-import,
// bad files, and the key check: an imported model predicts what the on-board formula gives,
// against an independent double-precision computation straight from the .dat text.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "landsight/error.h"
#include "landsight/model.h"
#include "landsight/texton.h"
#include "learn/paparazzi_format.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

using test::TempDir;

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

void write_lines(const fs::path& p, const std::vector<std::string>& lines) {
  std::ofstream out(p);
  for (const auto& l : lines) out << l << "\n";
}

struct RealPair {
  fs::path dictionary;
  fs::path linear_map;
};
// Empty paths when the shared data is absent.
RealPair real_pair() {
  const std::string dir = test::shared_data("paparazzi-ssl");
  if (dir.empty()) return {};
  RealPair pair{fs::path(dir) / "Dictionary_00000.dat", fs::path(dir) / "LinearMap_00000.dat"};
  if (!fs::exists(pair.dictionary) || !fs::exists(pair.linear_map)) return {};
  return pair;
}
#define SKIP_WITHOUT_REAL_PAIR(pair)                                                         \
  if ((pair).dictionary.empty())                                                             \
  GTEST_SKIP() << "shared data paparazzi-ssl (Dictionary_00000.dat, LinearMap_00000.dat) " \
                  "not found; set LANDSIGHT_SHARED_DATA"

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "did not throw landsight::Error";
  return {};
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(Paparazzi, ImportsTheFlownPair) {
  const RealPair pair = real_pair();
  SKIP_WITHOUT_REAL_PAIR(pair);
  const Model m = import_paparazzi(pair.dictionary, pair.linear_map);
  EXPECT_EQ(m.dictionary.format, PixelFormat::uyvy);
  EXPECT_EQ(m.dictionary.textons, 30);
  EXPECT_EQ(m.dictionary.patch_size, 6);
  EXPECT_EQ(m.params.patches_per_image, 50);
  EXPECT_EQ(m.params.schedule, LearningRateSchedule::constant);
  EXPECT_EQ(m.params.alpha, 0.5);
  EXPECT_FALSE(m.naive_bayes.has_value());

  const auto lines = read_lines(pair.dictionary);
  ASSERT_EQ(lines.size(), 2160u);
  ASSERT_EQ(m.dictionary.values.size(), 2160u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    // strtof: the C library's nearest float, independent of the importer's from_chars.
    ASSERT_EQ(m.dictionary.values[i], std::strtof(lines[i].c_str(), nullptr)) << "line " << i + 1;
  }
  const auto map = read_lines(pair.linear_map);
  ASSERT_EQ(map.size(), 31u);
  EXPECT_EQ(m.regression.intercept, 2294.5);
  ASSERT_EQ(m.regression.weights.size(), 30u);
  for (std::size_t k = 0; k < 30; ++k) {
    EXPECT_EQ(m.regression.weights[k], std::strtod(map[k + 1].c_str(), nullptr)) << "line " << k + 2;
  }
  // The imported model survives the landsight file too.
  TempDir dir;
  save_model(m, dir.path() / "flown.lsm");
  const Model back = load_model(dir.path() / "flown.lsm");
  EXPECT_EQ(back.dictionary.values, m.dictionary.values);
  EXPECT_EQ(back.regression.weights, m.regression.weights);
  std::cout << describe_model(m);
}

TEST(Paparazzi, ExportThenImportIsTheIdentity) {
  TempDir dir;
  // A model with awkward floats (not from any short decimal) as well as the real one.
  Model synthetic;
  synthetic.dictionary.format = PixelFormat::uyvy;
  synthetic.dictionary.textons = 4;
  synthetic.dictionary.patch_size = 3;
  std::mt19937 rng(5);
  for (int i = 0; i < 4 * 3 * 3 * 2; ++i) {
    synthetic.dictionary.values.push_back(std::uniform_real_distribution<float>(0.f, 255.f)(rng));
  }
  synthetic.regression.intercept = 1.0 / 3.0;
  for (int k = 0; k < 4; ++k) synthetic.regression.weights.push_back(std::exp(k * 0.7) - 2.0);
  synthetic.params.format = PixelFormat::uyvy;

  std::vector<std::pair<Model, PaparazziImportParams>> cases;
  cases.push_back({synthetic, PaparazziImportParams{4, 3, 50}});
  const RealPair pair = real_pair();
  if (!pair.dictionary.empty()) cases.push_back({import_paparazzi(pair.dictionary, pair.linear_map), {}});
  for (const auto& [m, params] : cases) {
    const fs::path d = dir.path() / "Dictionary_00001.dat";
    const fs::path l = dir.path() / "LinearMap_00001.dat";
    export_paparazzi(m, d, l);
    EXPECT_EQ(read_lines(d).size(), m.dictionary.values.size());
    EXPECT_EQ(read_lines(l).size(), m.regression.weights.size() + 1);
    const Model back = import_paparazzi(d, l, params);
    EXPECT_EQ(back.dictionary.values, m.dictionary.values);  // float ==, every value
    EXPECT_EQ(back.regression.intercept, m.regression.intercept);
    EXPECT_EQ(back.regression.weights, m.regression.weights);
    std::size_t entries = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
    EXPECT_EQ(entries, 2u);  // no temporaries left
  }
  Model grey = synthetic;
  grey.dictionary.format = grey.params.format = PixelFormat::grey;
  grey.dictionary.values.resize(4 * 3 * 3);
  EXPECT_TRUE(contains(error_of([&] { export_paparazzi(grey, dir.path() / "d", dir.path() / "l"); }),
                       "uyvy"));
  // The on-board code is linear in the histogram: a model in sqrt(q) cannot go there, and
  // nothing is written.
  Model roots = synthetic;
  roots.regression.features = RegressionFeatures::sqrt;
  EXPECT_TRUE(contains(error_of([&] { export_paparazzi(roots, dir.path() / "d2", dir.path() / "l2"); }),
                       "linear in sqrt(q)"));
  EXPECT_FALSE(fs::exists(dir.path() / "d2"));
  EXPECT_FALSE(fs::exists(dir.path() / "l2"));
  // Nor a model that learnt log(eps* + c): the on-board code takes the linear map as eps-hat.
  Model logs = synthetic;
  logs.regression.target = RegressionTarget::log;
  logs.regression.target_offset = 0.01;
  logs.regression.learnt_max = 1.0;
  EXPECT_TRUE(contains(error_of([&] { export_paparazzi(logs, dir.path() / "d3", dir.path() / "l3"); }),
                       "target log"));
  EXPECT_FALSE(fs::exists(dir.path() / "d3"));
  EXPECT_FALSE(fs::exists(dir.path() / "l3"));
}

TEST(Paparazzi, BadFilesNameFileAndLine) {
  TempDir dir;
  std::vector<std::string> dictionary(2160, "128.5");
  std::vector<std::string> map(31, "1.25");
  const fs::path d = dir.path() / "Dictionary_00000.dat";
  const fs::path l = dir.path() / "LinearMap_00000.dat";
  write_lines(l, map);

  auto import_error = [&](const std::vector<std::string>& dict_lines) {
    write_lines(d, dict_lines);
    return error_of([&] { (void)import_paparazzi(d, l); });
  };
  {
    write_lines(d, dictionary);
    EXPECT_NO_THROW((void)import_paparazzi(d, l));
  }
  {
    auto lines = dictionary;
    lines.pop_back();
    const std::string msg = import_error(lines);
    EXPECT_TRUE(contains(msg, d.string()) && contains(msg, "2159 lines") && contains(msg, "2160"))
        << msg;
  }
  {
    auto lines = dictionary;
    lines[16] = "abc";
    const std::string msg = import_error(lines);
    EXPECT_TRUE(contains(msg, d.string()) && contains(msg, "line 17") && contains(msg, "abc") &&
                contains(msg, "not a number"))
        << msg;
  }
  for (const std::string bad : {"nan", "NaN", "inf", "-inf"}) {
    auto lines = dictionary;
    lines[99] = bad;
    const std::string msg = import_error(lines);
    EXPECT_TRUE(contains(msg, "line 100") && contains(msg, "not finite")) << msg;
  }
  for (const std::string bad : {"", "1.5 2.5", "12x", "0x1p3", "1e999"}) {
    auto lines = dictionary;
    lines[5] = bad;
    const std::string msg = import_error(lines);
    EXPECT_TRUE(contains(msg, "line 6")) << "'" << bad << "': " << msg;
  }
  {  // tolerated: spaces, '\r', a leading '+'
    auto lines = dictionary;
    lines[0] = "  +12.5\r";
    write_lines(d, lines);
    EXPECT_EQ(import_paparazzi(d, l).dictionary.values[0], 12.5f);
  }
  // Linear map: 30 lines, a bad value.
  write_lines(d, dictionary);
  {
    auto lines = map;
    lines.pop_back();
    write_lines(l, lines);
    const std::string msg = error_of([&] { (void)import_paparazzi(d, l); });
    EXPECT_TRUE(contains(msg, l.string()) && contains(msg, "30 lines") && contains(msg, "31")) << msg;
    lines = map;
    lines[0] = "nan";
    write_lines(l, lines);
    const std::string msg2 = error_of([&] { (void)import_paparazzi(d, l); });
    EXPECT_TRUE(contains(msg2, "line 1") && contains(msg2, "not finite")) << msg2;
  }
  // Other sizes are a parameter: 10 textons of 4x4 need 320 lines.
  write_lines(d, std::vector<std::string>(320, "7"));
  write_lines(l, std::vector<std::string>(11, "1"));
  const Model small = import_paparazzi(d, l, {10, 4, 25});
  EXPECT_EQ(small.dictionary.textons, 10);
  EXPECT_EQ(small.params.patches_per_image, 25);
  EXPECT_TRUE(contains(error_of([&] { (void)import_paparazzi(dir.path() / "none.dat", l); }),
                       "no such file"));
}

TEST(Paparazzi, ImportsFromTextAsTheFileReaderDoes) {
  // 1 texton of 1x1 px: 2 dictionary values (chroma, luma), intercept and 1 weight.
  const Model m = import_paparazzi_text("128.5\n16", " +0.5\r\n-1.25\n", {1, 1, 10},
                                        "dir/Dictionary_1.dat", "dir/LinearMap_1.dat");
  EXPECT_EQ(m.dictionary.format, PixelFormat::uyvy);
  ASSERT_EQ(m.dictionary.values.size(), 2u);
  EXPECT_EQ(m.dictionary.values[0], 128.5f);
  EXPECT_EQ(m.dictionary.values[1], 16.0f);
  EXPECT_EQ(m.regression.intercept, 0.5);
  ASSERT_EQ(m.regression.weights.size(), 1u);
  EXPECT_EQ(m.regression.weights[0], -1.25);
  EXPECT_EQ(m.params.patches_per_image, 10);
  EXPECT_TRUE(contains(m.params.source, "Dictionary_1.dat and LinearMap_1.dat")) << m.params.source;
  const std::string msg = error_of([] {
    (void)import_paparazzi_text("1\n\n", "0\n1\n", {1, 1, 10}, "d.dat", "m.dat");
  });
  EXPECT_TRUE(contains(msg, "paparazzi dictionary 'd.dat', line 2: empty line")) << msg;
}

// The on-board formula, computed independently: nearest texton by squared Euclidean distance in
// double precision from the .dat text (ties to the lowest index), histogram = counts / K,
// roughness = intercept + sum_k weight_k * histogram_k.
TEST(Paparazzi, ImportedModelPredictsWhatTheOnBoardFormulaGives) {
  const RealPair pair = real_pair();
  SKIP_WITHOUT_REAL_PAIR(pair);
  const Model model = import_paparazzi(pair.dictionary, pair.linear_map);

  std::vector<double> textons;
  for (const auto& l : read_lines(pair.dictionary)) textons.push_back(std::strtod(l.c_str(), nullptr));
  std::vector<double> map;
  for (const auto& l : read_lines(pair.linear_map)) map.push_back(std::strtod(l.c_str(), nullptr));
  ASSERT_EQ(textons.size(), 2160u);
  ASSERT_EQ(map.size(), 31u);
  constexpr int kW = 320, kH = 240, kP = 6, kT = 30, kLen = kP * kP * 2;
  const int k_patches = model.params.patches_per_image;  // 50, as flown

  auto stage = make_texton(Backend::scalar);
  stage->configure({kW, kH}, model.dictionary, k_patches);

  // Images: uniform random bytes (far from every texton), and frames like the ground the drone
  // saw (chroma near 128, textured luma), where distances between textons are close.
  std::vector<Image> images;
  std::mt19937 rng(2024);
  for (int i = 0; i < 20; ++i) {
    Image img(kW, kH, 2);
    if (i % 4 == 0) {
      for (int y = 0; y < kH; ++y)
        for (int j = 0; j < kW * 2; ++j) img.row(y)[j] = static_cast<std::uint8_t>(rng());
    } else {
      const Image luma = test::textured_image(kW, kH, 100 + i);
      std::normal_distribution<double> chroma(128.0, 4.0 * (i % 4));
      for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
          img.at(x, y, 0) = static_cast<std::uint8_t>(std::clamp(std::lround(chroma(rng)), 0L, 255L));
          img.at(x, y, 1) = static_cast<std::uint8_t>(luma.at(x, y) / (1 + i % 3));  // darker too
        }
      }
    }
    images.push_back(std::move(img));
  }

  int mismatches = 0, near_ties = 0, patches = 0;
  double min_gap = std::numeric_limits<double>::infinity();
  double max_rel = 0.0;
  double max_rel_float = 0.0;
  std::vector<PatchPosition> positions(static_cast<std::size_t>(k_patches));
  std::vector<std::uint16_t> labels(positions.size());
  std::vector<float> histogram(kT);
  for (std::size_t i = 0; i < images.size(); ++i) {
    draw_patch_positions(0, 0, kW, kH, kP, 1000 + i, positions);
    stage->run(images[i].view(), positions, labels, histogram);
    const double predicted = model.regression.predict(histogram);

    std::vector<int> counts(kT, 0);
    for (std::size_t n = 0; n < positions.size(); ++n) {
      double patch[kLen];
      for (int r = 0; r < kP; ++r)
        for (int c = 0; c < kP * 2; ++c)
          patch[r * kP * 2 + c] = images[i].row(positions[n].y + r)[positions[n].x * 2 + c];
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity(), second_d = best_d;
      for (int t = 0; t < kT; ++t) {
        double d = 0;
        for (int v = 0; v < kLen; ++v) {
          const double diff = patch[v] - textons[static_cast<std::size_t>(t) * kLen + v];
          d += diff * diff;
        }
        if (d < best_d) {
          second_d = best_d;
          best_d = d;
          best = t;
        } else if (d < second_d) {
          second_d = d;
        }
      }
      ++counts[best];
      ++patches;
      min_gap = std::min(min_gap, second_d - best_d);
      // The fixed-point matcher can disagree only within ~length * max|diff| * 2^-16 (< 0.6 here).
      if (second_d - best_d < 1.0) ++near_ties;
      if (labels[n] != best) ++mismatches;
    }
    // The stage's histogram is float (its contract: counts / K rounded to float); the on-board
    // code's is float too. Checked bit for bit, then the regression on it, then the whole
    // prediction against the formula in exact-histogram double precision, where the only
    // difference allowed is that float rounding of the bins (<= 2^-24 relative per bin).
    double on_float = map[0];
    double expected = map[0];
    double bound = 0.0;
    for (int t = 0; t < kT; ++t) {
      const float bin = static_cast<float>(counts[t]) / static_cast<float>(k_patches);
      EXPECT_EQ(histogram[t], bin) << "image " << i << " bin " << t;
      on_float += map[t + 1] * static_cast<double>(bin);
      const double exact_bin = static_cast<double>(counts[t]) / k_patches;
      expected += map[t + 1] * exact_bin;
      bound += std::fabs(map[t + 1]) * exact_bin * std::ldexp(1.0, -24);
    }
    const double scale = std::max(std::fabs(expected), 1.0);
    const double rel_float = std::fabs(predicted - on_float) / scale;
    const double rel = std::fabs(predicted - expected) / scale;
    max_rel_float = std::max(max_rel_float, rel_float);
    max_rel = std::max(max_rel, rel);
    EXPECT_LE(rel_float, 1e-12) << "image " << i << ": model " << predicted << ", formula " << on_float;
    EXPECT_LE(std::fabs(predicted - expected), bound * 1.01 + 1e-12 * scale)
        << "image " << i << ": model " << predicted << ", exact formula " << expected;
  }
  // Labels alone on many more patches (4096 per image, every image): the fixed-point matcher
  // against the double computation, with the near-ties counted.
  auto dense = make_texton(Backend::scalar);
  constexpr int kDense = 4096;
  dense->configure({kW, kH}, model.dictionary, kDense);
  std::vector<PatchPosition> dense_positions(kDense);
  std::vector<std::uint16_t> dense_labels(kDense);
  for (std::size_t i = 0; i < images.size(); ++i) {
    draw_patch_positions(0, 0, kW, kH, kP, 5000 + i, dense_positions);
    dense->run(images[i].view(), dense_positions, dense_labels, histogram);
    for (std::size_t n = 0; n < dense_positions.size(); ++n) {
      const PatchPosition pos = dense_positions[n];
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity(), second_d = best_d;
      for (int t = 0; t < kT; ++t) {
        double d = 0;
        for (int r = 0; r < kP; ++r) {
          for (int c = 0; c < kP * 2; ++c) {
            const double diff = images[i].row(pos.y + r)[pos.x * 2 + c] -
                                textons[static_cast<std::size_t>(t) * kLen + r * kP * 2 + c];
            d += diff * diff;
          }
        }
        if (d < best_d) {
          second_d = best_d;
          best_d = d;
          best = t;
        } else if (d < second_d) {
          second_d = d;
        }
      }
      ++patches;
      min_gap = std::min(min_gap, second_d - best_d);
      if (second_d - best_d < 1.0) ++near_ties;
      if (dense_labels[n] != best) ++mismatches;
    }
  }
  std::cout << "[ INFO ] " << patches << " patches: " << mismatches << " label mismatches, "
            << near_ties << " near-ties (distance gap < 1), smallest gap " << min_gap
            << "; worst relative prediction difference " << max_rel_float
            << " against the formula on the float histogram, " << max_rel
            << " against exact counts / K (float bins)\n";
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace landsight
