// The model file: bit-exact round trip, every kind of corruption (each must be an Error, never a
// crash), atomic writing, describe_model.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/atomic_write.h"
#include "core/crc32.h"
#include "landsight/error.h"
#include "landsight/model.h"
#include "test_support.h"

namespace landsight {
namespace {

namespace fs = std::filesystem;

using test::TempDir;

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Bitwise CRC-32, written independently of the table-driven one in the library.
std::uint32_t reference_crc(const std::string& bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
void put64(std::string& s, std::size_t at, std::uint64_t v) {
  put32(s, at, static_cast<std::uint32_t>(v));
  put32(s, at + 4, static_cast<std::uint32_t>(v >> 32));
}
std::uint32_t get32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
std::uint64_t get64(const std::string& s, std::size_t at) {
  return std::uint64_t(get32(s, at)) | (std::uint64_t(get32(s, at + 4)) << 32);
}

// The file layout as the header documents it, rebuilt by the test: header, sections, CRC.
struct Section {
  std::string tag;
  std::uint32_t flags = 1;
  std::string payload;
};
std::vector<Section> split_sections(const std::string& file) {
  std::vector<Section> out;
  std::size_t pos = 24;
  const std::size_t end = file.size() - 4;
  while (pos < end) {
    Section s;
    s.tag = file.substr(pos, 4);
    s.flags = get32(file, pos + 4);
    const std::uint32_t len = get32(file, pos + 8);
    s.payload = file.substr(pos + 12, len);
    out.push_back(s);
    pos += 12 + len;
  }
  return out;
}
std::string join_sections(const std::vector<Section>& sections, std::uint32_t version = 7) {
  std::string out("LSMODEL\0", 8);
  out.append(16, '\0');
  put32(out, 8, version);
  for (const Section& s : sections) {
    std::string head(12, '\0');
    head.replace(0, 4, s.tag);
    put32(head, 4, s.flags);
    put32(head, 8, static_cast<std::uint32_t>(s.payload.size()));
    out += head + s.payload;
  }
  put64(out, 16, out.size() + 4);
  const std::uint32_t crc = reference_crc(out);
  out.append(4, '\0');
  put32(out, out.size() - 4, crc);
  return out;
}
// Recomputes the checksum after the test edited bytes before it.
void reseal(std::string& file) { put32(file, file.size() - 4, reference_crc(file.substr(0, file.size() - 4))); }

std::vector<std::vector<float>> some_histograms(int textons, int rows, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::vector<float>> out;
  for (int r = 0; r < rows; ++r) {
    std::vector<float> h(static_cast<std::size_t>(textons));
    float sum = 0;
    for (float& v : h) sum += (v = static_cast<float>(rng() % 1000) + 1.0f);
    for (float& v : h) v /= sum;
    out.push_back(h);
  }
  return out;
}

// A model whose every field has a value that a sloppy writer would lose (non-integer floats,
// negative zero, a subnormal, huge and tiny doubles, bytes above 0x7f in the source).
Model make_model(int textons, int patch, PixelFormat format, bool with_nb) {
  Model m;
  m.dictionary.format = format;
  m.dictionary.textons = textons;
  m.dictionary.patch_size = patch;
  m.dictionary.values.resize(m.dictionary.texton_length() * static_cast<std::size_t>(textons));
  std::mt19937 rng(7);
  for (std::size_t i = 0; i < m.dictionary.values.size(); ++i) {
    m.dictionary.values[i] = static_cast<float>(rng() % 25500) / 100.0f + 1.0f / 3.0f;
  }
  m.dictionary.values[0] = -0.0f;
  if (m.dictionary.values.size() > 1) m.dictionary.values[1] = std::numeric_limits<float>::denorm_min();
  m.regression.intercept = 2294.5 + 1e-12;
  for (int k = 0; k < textons; ++k) m.regression.weights.push_back(std::sin(k + 1.0) * 1e3 / 7.0);
  if (textons > 1) m.regression.weights[1] = 1e-300;
  m.params.format = format;
  m.params.patches_per_image = 50;
  m.params.training_patches_per_image = 33;
  m.params.patch_budget = 123456789012LL;
  m.params.schedule = LearningRateSchedule::decaying;
  m.params.alpha = 0.1 + 0.2;
  m.params.half_life = 1e4 / 3.0;
  m.params.init = DictionaryInit::random_patches;
  m.params.seed = 0xFEDCBA9876543210ull;
  m.params.ridge = 1e-7;
  m.params.source = std::string("test \xc3\xa9 model\nline 2\0end", 24);
  if (with_nb) {
    const auto h = some_histograms(textons, 40, 3);
    std::vector<bool> obstacle;
    for (int i = 0; i < 40; ++i) obstacle.push_back(i % 3 == 0);
    // Gaussian densities (NBAY), as every release before version 7 wrote: the files of the
    // older versions below are built from these sections.
    NaiveBayesParams gaussian;
    gaussian.density = NaiveBayesDensity::gaussian;
    m.naive_bayes = NaiveBayes::train(h, obstacle, gaussian);
    m.novelty = NoveltyModel::fit(h);
    m.params.roughness_threshold = 0.7 / 3.0;
    m.params.appearance_threshold = -0.1 / 3.0;  // eps-hat units: may be below 0
  }
  return m;
}

template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}
template <class T>
void expect_same_bits(const std::vector<T>& a, const std::vector<T>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(same_bits(a[i], b[i])) << what << "[" << i << "]: " << a[i] << " vs " << b[i];
  }
}

void expect_models_equal(const Model& a, const Model& b) {
  EXPECT_EQ(a.dictionary.format, b.dictionary.format);
  EXPECT_EQ(a.dictionary.textons, b.dictionary.textons);
  EXPECT_EQ(a.dictionary.patch_size, b.dictionary.patch_size);
  expect_same_bits(a.dictionary.values, b.dictionary.values, "dictionary");
  EXPECT_TRUE(same_bits(a.regression.intercept, b.regression.intercept));
  expect_same_bits(a.regression.weights, b.regression.weights, "weights");
  EXPECT_EQ(a.regression.features, b.regression.features);
  EXPECT_EQ(a.regression.target, b.regression.target);
  EXPECT_TRUE(same_bits(a.regression.target_offset, b.regression.target_offset));
  EXPECT_TRUE(same_bits(a.regression.learnt_max, b.regression.learnt_max));
  const ModelParams& p = a.params;
  const ModelParams& q = b.params;
  EXPECT_EQ(p.format, q.format);
  EXPECT_EQ(p.patches_per_image, q.patches_per_image);
  EXPECT_EQ(p.training_patches_per_image, q.training_patches_per_image);
  EXPECT_EQ(p.patch_budget, q.patch_budget);
  EXPECT_EQ(p.schedule, q.schedule);
  EXPECT_TRUE(same_bits(p.alpha, q.alpha));
  EXPECT_TRUE(same_bits(p.half_life, q.half_life));
  EXPECT_EQ(p.init, q.init);
  EXPECT_EQ(p.seed, q.seed);
  EXPECT_TRUE(same_bits(p.ridge, q.ridge));
  ASSERT_EQ(p.roughness_threshold.has_value(), q.roughness_threshold.has_value());
  ASSERT_EQ(p.appearance_threshold.has_value(), q.appearance_threshold.has_value());
  EXPECT_EQ(p.judge_every_position, q.judge_every_position);
  ASSERT_EQ(p.reference_height_m.has_value(), q.reference_height_m.has_value());
  if (p.reference_height_m) {
    EXPECT_TRUE(same_bits(*p.reference_height_m, *q.reference_height_m));
  }
  if (p.appearance_threshold) {
    EXPECT_TRUE(same_bits(*p.appearance_threshold, *q.appearance_threshold));
  }
  if (p.roughness_threshold) {
    EXPECT_TRUE(same_bits(*p.roughness_threshold, *q.roughness_threshold));
  }
  EXPECT_EQ(p.source, q.source);
  ASSERT_EQ(a.naive_bayes.has_value(), b.naive_bayes.has_value());
  if (a.naive_bayes) {
    const NaiveBayes& x = *a.naive_bayes;
    const NaiveBayes& y = *b.naive_bayes;
    ASSERT_EQ(x.features(), y.features());
    ASSERT_EQ(x.density(), y.density());
    EXPECT_EQ(x.bins(), y.bins());
    expect_same_bits(x.low(), y.low(), "nb range start");
    expect_same_bits(x.width(), y.width(), "nb range width");
    for (int c = 0; c < 2; ++c) {
      EXPECT_TRUE(same_bits(x.prior(c), y.prior(c)));
      EXPECT_EQ(x.count(c), y.count(c));
      expect_same_bits(x.mean(c), y.mean(c), "nb mean");
      expect_same_bits(x.variance(c), y.variance(c), "nb variance");
      expect_same_bits(x.probability(c), y.probability(c), "nb bin probabilities");
    }
    for (const auto& h : some_histograms(x.features(), 20, 11)) {
      const double lx = x.log_odds(h);
      const double ly = y.log_odds(h);
      EXPECT_TRUE(same_bits(lx, ly)) << lx << " vs " << ly;
    }
  }
  ASSERT_EQ(a.novelty.has_value(), b.novelty.has_value());
  if (a.novelty) {
    const NoveltyModel& x = *a.novelty;
    const NoveltyModel& y = *b.novelty;
    ASSERT_EQ(x.features(), y.features());
    EXPECT_EQ(x.samples(), y.samples());
    EXPECT_TRUE(same_bits(x.reference_distance(), y.reference_distance()));
    EXPECT_TRUE(same_bits(x.reference_quantile(), y.reference_quantile()));
    expect_same_bits(x.mean(), y.mean(), "novelty mean");
    expect_same_bits(x.precision(), y.precision(), "novelty precision");
    for (const auto& h : some_histograms(x.features(), 20, 12)) {
      EXPECT_TRUE(same_bits(x.score(h), y.score(h)));
    }
  }
}

// Runs `f`, which must throw landsight::Error; returns its message.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-landsight exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(ModelFileCrc, KnownValueAndTableMatchesBitwise) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
            0xCBF43926u);
  std::mt19937 rng(1);
  std::string data(1000, '\0');
  for (char& c : data) c = static_cast<char>(rng());
  const auto* p = reinterpret_cast<const std::uint8_t*>(data.data());
  EXPECT_EQ(crc32(std::span(p, data.size())), reference_crc(data));
  EXPECT_EQ(crc32(std::span(p + 300, 700), crc32(std::span(p, 300))), reference_crc(data));
}

TEST(ModelFile, RoundTripEveryFieldBitForBit) {
  TempDir dir;
  const fs::path path = dir.path() / "model.lsm";
  for (bool with_nb : {false, true}) {
    for (PixelFormat f : {PixelFormat::grey, PixelFormat::bgr, PixelFormat::yuv, PixelFormat::uyvy}) {
      SCOPED_TRACE(std::string(pixel_format_name(f)) + (with_nb ? " with nb" : ""));
      const Model m = make_model(30, 6, f, with_nb);
      save_model(m, path);
      const Model back = load_model(path);
      expect_models_equal(m, back);
      // The bytes are a function of the model: saving what was loaded gives the same file.
      EXPECT_EQ(serialize_model(back), read_bytes(path));
    }
  }
}

TEST(ModelFile, EveryScheduleRoundTrips) {
  TempDir dir;
  const fs::path path = dir.path() / "model.lsm";
  for (LearningRateSchedule sc : {LearningRateSchedule::constant, LearningRateSchedule::decaying,
                                  LearningRateSchedule::running_mean}) {
    Model m = make_model(4, 3, PixelFormat::grey, false);
    m.params.schedule = sc;
    save_model(m, path);
    EXPECT_EQ(load_model(path).params.schedule, sc) << learning_rate_schedule_name(sc);
  }
}

TEST(ModelFile, LayoutIsAsDocumented) {
  const Model m = make_model(2, 2, PixelFormat::grey, false);
  const std::string b = serialize_model(m);
  EXPECT_EQ(b.substr(0, 8), std::string("LSMODEL\0", 8));
  EXPECT_EQ(get32(b, 8), 7u);
  EXPECT_EQ(get32(b, 12), 0u);
  EXPECT_EQ(get32(b, 16), b.size());
  EXPECT_EQ(get32(b, b.size() - 4), reference_crc(b.substr(0, b.size() - 4)));
  const auto sections = split_sections(b);
  ASSERT_EQ(sections.size(), 3u);
  EXPECT_EQ(sections[0].tag, "PARM");
  EXPECT_EQ(sections[1].tag, "DICT");
  EXPECT_EQ(sections[2].tag, "LREG");
  EXPECT_EQ(sections[1].payload.size(), 12u + 2 * 4 * 4);
  EXPECT_EQ(sections[2].payload.size(), 4u + 8 + 2 * 8);
  // The test's own writer of the documented layout gives the library's bytes.
  EXPECT_EQ(join_sections(sections), b);
  // With the classifier and the novelty: NBAY, then NOVL = features, reference distance,
  // quantile, samples, m means, m * m precision values, then ATHR = one f64.
  const Model full = make_model(3, 2, PixelFormat::grey, true);
  const auto s2 = split_sections(serialize_model(full));
  ASSERT_EQ(s2.size(), 6u);
  EXPECT_EQ(s2[5].tag, "ATHR");
  EXPECT_EQ(s2[5].flags, 1u);
  ASSERT_EQ(s2[5].payload.size(), 8u);
  EXPECT_EQ(std::bit_cast<double>(get64(s2[5].payload, 0)), *full.params.appearance_threshold);
  EXPECT_EQ(s2[3].tag, "NBAY");
  EXPECT_EQ(s2[4].tag, "NOVL");
  EXPECT_EQ(s2[4].flags, 1u);
  EXPECT_EQ(s2[4].payload.size(), 4u + 8 + 8 + 8 + 3 * 8 + 9 * 8);
  EXPECT_EQ(get32(s2[4].payload, 0), 3u);
  EXPECT_EQ(std::bit_cast<double>(get64(s2[4].payload, 4)), full.novelty->reference_distance());
  EXPECT_EQ(std::bit_cast<double>(get64(s2[4].payload, 12)), full.novelty->reference_quantile());
  EXPECT_EQ(get64(s2[4].payload, 20), 40u);
  EXPECT_EQ(std::bit_cast<double>(get64(s2[4].payload, 28)), full.novelty->mean()[0]);
  EXPECT_EQ(std::bit_cast<double>(get64(s2[4].payload, 28 + 3 * 8 + 8)), full.novelty->precision()[1]);
}

TEST(ModelFile, HistogramNaiveBayesRoundTripsAsNbhgAndIsCheckedOnLoad) {
  Model m = make_model(3, 2, PixelFormat::grey, true);
  const auto h = some_histograms(3, 40, 3);
  std::vector<bool> obstacle;
  for (int i = 0; i < 40; ++i) obstacle.push_back(i % 3 == 0);
  NaiveBayesParams params;  // histogram densities
  params.histogram_bins = 5;
  m.naive_bayes = NaiveBayes::train(h, obstacle, params);
  const std::string bytes = serialize_model(m);
  expect_models_equal(m, deserialize_model(bytes, "nbhg.lsm"));
  auto sections = split_sections(bytes);
  const auto at = std::find_if(sections.begin(), sections.end(), [](const Section& s) { return s.tag == "NBHG"; });
  ASSERT_NE(at, sections.end());
  EXPECT_TRUE(std::none_of(sections.begin(), sections.end(), [](const Section& s) { return s.tag == "NBAY"; }));
  EXPECT_EQ(at->flags, 1u);
  // features, bins, 3 x (start, width), per class prior, count and 3 x 5 probabilities.
  ASSERT_EQ(at->payload.size(), 4u + 4 + 3 * 16 + 2 * (8 + 8 + 15 * 8));
  EXPECT_EQ(get32(at->payload, 0), 3u);
  EXPECT_EQ(get32(at->payload, 4), 5u);
  EXPECT_EQ(std::bit_cast<double>(get64(at->payload, 8)), m.naive_bayes->low()[0]);
  EXPECT_EQ(std::bit_cast<double>(get64(at->payload, 16)), m.naive_bayes->width()[0]);
  EXPECT_EQ(std::bit_cast<double>(get64(at->payload, 56)), m.naive_bayes->prior(0));
  EXPECT_EQ(std::bit_cast<double>(get64(at->payload, 72)), m.naive_bayes->probability(0)[0]);
  EXPECT_TRUE(contains(describe_model(m), "histogram densities (5 bins per feature)")) << describe_model(m);
  // NBHG is no section of version 6: refused as an unknown mandatory one.
  const std::string v6 = error_of([&] { (void)deserialize_model(join_sections(sections, 6), "v6.lsm"); });
  EXPECT_TRUE(contains(v6, "unknown mandatory section 'NBHG'")) << v6;
  {  // A bin probability outside (0, 1), or bins that no longer sum to 1.
    auto s = sections;
    auto& p = std::find_if(s.begin(), s.end(), [](const Section& x) { return x.tag == "NBHG"; })->payload;
    put64(p, 72, std::bit_cast<std::uint64_t>(1.5));
    const std::string e = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(e, "inconsistent contents")) << e;
    put64(p, 72, std::bit_cast<std::uint64_t>(0.5 * m.naive_bayes->probability(0)[0]));
    const std::string f = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(f, "sum to")) << f;
  }
  {  // One bin too few for its length, or 1 bin per feature: refused, naming the section.
    auto s = sections;
    auto& p = std::find_if(s.begin(), s.end(), [](const Section& x) { return x.tag == "NBHG"; })->payload;
    put32(p, 4, 4);
    EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); }), "NBHG"));
    put32(p, 4, 1);
    EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); }), "bins"));
  }
  {  // Both kinds of classifier in one file.
    auto s = sections;
    const auto gaussian = split_sections(serialize_model(make_model(3, 2, PixelFormat::grey, true)));
    s.push_back(*std::find_if(gaussian.begin(), gaussian.end(), [](const Section& x) { return x.tag == "NBAY"; }));
    EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(s), "both.lsm"); }), "at most one"));
  }
}

TEST(ModelFile, ReferenceHeightRoundTripsAndVersion3FilesStillLoad) {
  Model m = make_model(3, 2, PixelFormat::grey, true);
  m.params.reference_height_m = 12.0 / 7.0;
  const std::string bytes = serialize_model(m);
  expect_models_equal(m, deserialize_model(bytes, "h.lsm"));
  auto sections = split_sections(bytes);
  ASSERT_EQ(sections.back().tag, "RHGT");
  EXPECT_EQ(std::bit_cast<double>(get64(sections.back().payload, 0)), *m.params.reference_height_m);
  // A version 3 file (no RHGT) as the previous release wrote it loads without a reference
  // height: its frames are judged at their own scale.
  sections.pop_back();
  const Model old = deserialize_model(join_sections(sections, 3), "v3.lsm");
  Model expected = m;
  expected.params.reference_height_m.reset();
  expect_models_equal(expected, old);
  // RHGT is no section of version 3: refused as an unknown mandatory one.
  const std::string msg = error_of([&] { (void)deserialize_model(join_sections(split_sections(bytes), 3), "v3a.lsm"); });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'RHGT'")) << msg;
  // A reference height that is no height is refused, on saving and on loading.
  for (double bad : {0.0, -2.0, std::numeric_limits<double>::quiet_NaN()}) {
    Model b = m;
    b.params.reference_height_m = bad;
    EXPECT_TRUE(contains(error_of([&] { (void)serialize_model(b); }), "reference_height_m")) << bad;
    auto s = split_sections(bytes);
    put64(s.back().payload, 0, std::bit_cast<std::uint64_t>(bad));
    EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); }), "reference_height_m")) << bad;
  }
  EXPECT_TRUE(contains(describe_model(m), "reference height: 1.71428571"));
  EXPECT_TRUE(contains(describe_model(expected), "reference height: none"));
}

TEST(ModelFile, JudgingEveryPositionRoundTripsAsAnOptionalSection) {
  Model m = make_model(3, 2, PixelFormat::grey, true);
  m.params.judge_every_position = true;
  const std::string bytes = serialize_model(m);
  expect_models_equal(m, deserialize_model(bytes, "j.lsm"));
  auto sections = split_sections(bytes);
  ASSERT_EQ(sections.back().tag, "JUDG");
  EXPECT_EQ(sections.back().flags, 0u);  // not mandatory: older readers judge with K
  EXPECT_EQ(get32(sections.back().payload, 0), 1u);
  // Without the section the model judges K random positions, as before.
  Model k = m;
  k.params.judge_every_position = false;
  EXPECT_EQ(split_sections(serialize_model(k)).back().tag == "JUDG", false);
  sections.pop_back();
  expect_models_equal(k, deserialize_model(join_sections(sections), "k.lsm"));
  // An unknown judging code is refused.
  auto bad = split_sections(bytes);
  put32(bad.back().payload, 0, 2);
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(bad), "bad.lsm"); }), "judging code 2"));
  EXPECT_TRUE(contains(describe_model(m), "prediction: every patch position"));
  EXPECT_TRUE(contains(describe_model(k), "prediction: 50 patches per image"));
}

TEST(ModelFile, SqrtFeaturesRoundTripAndVersion4FilesStillLoad) {
  Model m = make_model(3, 2, PixelFormat::grey, true);
  m.params.reference_height_m = 2.5;
  // A histogram model has no RFEA section (the layout test above: PARM, DICT, LREG only).
  for (const Section& s : split_sections(serialize_model(m))) EXPECT_NE(s.tag, "RFEA");
  const std::string v4 = join_sections(split_sections(serialize_model(m)), 4);
  m.regression.features = RegressionFeatures::sqrt;
  const std::string bytes = serialize_model(m);
  const Model back = deserialize_model(bytes, "sqrt.lsm");
  expect_models_equal(m, back);
  EXPECT_EQ(back.regression.features, RegressionFeatures::sqrt);
  auto sections = split_sections(bytes);
  ASSERT_EQ(sections.back().tag, "RFEA");
  EXPECT_EQ(sections.back().flags, 1u);
  ASSERT_EQ(sections.back().payload.size(), 4u);
  EXPECT_EQ(get32(sections.back().payload, 0), 1u);
  // A version 4 file as the previous release wrote it: a regression in q.
  const Model old = deserialize_model(v4, "v4.lsm");
  EXPECT_EQ(old.regression.features, RegressionFeatures::histogram);
  // RFEA is no section of version 4: refused as an unknown mandatory one.
  const std::string msg = error_of([&] { (void)deserialize_model(join_sections(sections, 4), "v4a.lsm"); });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'RFEA'")) << msg;
  // Codes other than sqrt are refused, naming the code.
  for (std::uint32_t bad : {0u, 2u, 0xffffffffu}) {
    auto s = sections;
    put32(s.back().payload, 0, bad);
    const std::string e = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(e, "regression features code " + std::to_string(bad))) << e;
  }
  EXPECT_TRUE(contains(describe_model(m), "linear in sqrt(q) (features sqrt)")) << describe_model(m);
  EXPECT_TRUE(contains(describe_model(old), "linear in q (features histogram)"));
}

TEST(ModelFile, LogTargetRoundTripsAndVersion5FilesStillLoad) {
  Model m = make_model(3, 2, PixelFormat::grey, true);
  // A linear-target model has no RTGT section.
  for (const Section& s : split_sections(serialize_model(m))) EXPECT_NE(s.tag, "RTGT");
  const std::string v5 = join_sections(split_sections(serialize_model(m)), 5);
  m.regression.target = RegressionTarget::log;
  m.regression.target_offset = 0.0123;
  m.regression.learnt_max = 1.75;
  const std::string bytes = serialize_model(m);
  const Model back = deserialize_model(bytes, "log.lsm");
  expect_models_equal(m, back);
  auto sections = split_sections(bytes);
  ASSERT_EQ(sections.back().tag, "RTGT");
  EXPECT_EQ(sections.back().flags, 1u);
  ASSERT_EQ(sections.back().payload.size(), 20u);
  EXPECT_EQ(get32(sections.back().payload, 0), 1u);
  EXPECT_EQ(get64(sections.back().payload, 4), std::bit_cast<std::uint64_t>(0.0123));
  EXPECT_EQ(get64(sections.back().payload, 12), std::bit_cast<std::uint64_t>(1.75));
  // A version 5 file as the previous release wrote it: a linear target.
  const Model old = deserialize_model(v5, "v5.lsm");
  EXPECT_EQ(old.regression.target, RegressionTarget::linear);
  EXPECT_EQ(old.regression.target_offset, 0.0);
  // RTGT is no section of version 5: refused as an unknown mandatory one.
  const std::string msg = error_of([&] { (void)deserialize_model(join_sections(sections, 5), "v5a.lsm"); });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'RTGT'")) << msg;
  // Codes other than log, a bad offset or maximum, a short payload: refused, naming the problem.
  for (std::uint32_t bad : {0u, 2u}) {
    auto s = sections;
    put32(s.back().payload, 0, bad);
    const std::string e = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(e, "regression target code " + std::to_string(bad))) << e;
  }
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    auto s = sections;
    put64(s.back().payload, 4, std::bit_cast<std::uint64_t>(bad));
    const std::string e = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(e, "log target's offset")) << e;
  }
  {
    auto s = sections;
    put64(s.back().payload, 12, std::bit_cast<std::uint64_t>(std::numeric_limits<double>::infinity()));
    const std::string e = error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
    EXPECT_TRUE(contains(e, "learnt maximum is not finite")) << e;
    s.back().payload.resize(12);
    const std::string t = error_of([&] { (void)deserialize_model(join_sections(s), "short.lsm"); });
    EXPECT_TRUE(contains(t, "RTGT")) << t;
  }
  // A linear target carrying an offset is inconsistent.
  Model stray = make_model(3, 2, PixelFormat::grey, true);
  stray.regression.target_offset = 0.5;
  EXPECT_TRUE(contains(error_of([&] { (void)serialize_model(stray); }), "linear target")) ;
  EXPECT_TRUE(contains(describe_model(m), "learnt on log(eps* + 0.0123) (target log")) << describe_model(m);
  EXPECT_TRUE(contains(describe_model(old), "learnt on eps* (target linear)")) << describe_model(old);
}

TEST(ModelFile, Version2FilesStillLoad) {
  // A version 2 file (no ATHR section) as the previous release wrote it: same sections, version
  // 2. Judging then falls back to the roughness threshold (obstacle_threshold).
  const Model m = make_model(3, 2, PixelFormat::grey, true);
  auto sections = split_sections(serialize_model(m));
  ASSERT_EQ(sections.back().tag, "ATHR");
  sections.pop_back();
  const Model old = deserialize_model(join_sections(sections, 2), "v2.lsm");
  EXPECT_FALSE(old.params.appearance_threshold.has_value());
  Model expected = m;
  expected.params.appearance_threshold.reset();
  expect_models_equal(expected, old);
  EXPECT_EQ(obstacle_threshold(old), m.params.roughness_threshold);
  EXPECT_EQ(obstacle_threshold(m), m.params.appearance_threshold);
  // ATHR is no section of version 2: refused as an unknown mandatory one.
  const std::string msg = error_of([&] {
    (void)deserialize_model(join_sections(split_sections(serialize_model(m)), 2), "v2a.lsm");
  });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'ATHR'")) << msg;
  // A wrong payload size is refused, naming the section.
  auto bad = split_sections(serialize_model(m));
  bad.back().payload += std::string(4, '\0');
  const std::string size_msg = error_of([&] { (void)deserialize_model(join_sections(bad), "athr.lsm"); });
  EXPECT_TRUE(contains(size_msg, "ATHR") && contains(size_msg, "unexpected bytes")) << size_msg;
}

TEST(ModelFile, Version1FilesStillLoad) {
  // A version 1 file (no NOVL section) as the previous release wrote it: same sections, version 1.
  const Model m = make_model(3, 2, PixelFormat::grey, true);
  auto sections = split_sections(serialize_model(m));
  ASSERT_EQ(sections.back().tag, "ATHR");
  sections.pop_back();
  ASSERT_EQ(sections.back().tag, "NOVL");
  sections.pop_back();
  const Model old = deserialize_model(join_sections(sections, 1), "v1.lsm");
  EXPECT_FALSE(old.novelty.has_value());
  ASSERT_TRUE(old.naive_bayes.has_value());
  Model expected = m;
  expected.novelty.reset();
  expected.params.appearance_threshold.reset();
  expect_models_equal(expected, old);
  // NOVL is no section of version 1: refused as an unknown mandatory one.
  auto with_novelty = split_sections(serialize_model(m));
  with_novelty.pop_back();  // ATHR
  const std::string msg = error_of([&] {
    (void)deserialize_model(join_sections(with_novelty, 1), "v1n.lsm");
  });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'NOVL'")) << msg;
}

TEST(ModelFile, InconsistentNoveltyIsRefused) {
  const Model m = make_model(3, 2, PixelFormat::grey, true);
  const auto sections = split_sections(serialize_model(m));
  auto load = [&](const std::vector<Section>& s) {
    return error_of([&] { (void)deserialize_model(join_sections(s), "nov.lsm"); });
  };
  {  // feature count disagreeing with the length
    auto s = sections;
    put32(s[4].payload, 0, 4);
    const std::string msg = load(s);
    EXPECT_TRUE(contains(msg, "NOVL") && contains(msg, "4 features")) << msg;
  }
  {  // a consistent NOVL of 2 features in a 3-texton model
    auto s = sections;
    std::string p = s[4].payload.substr(0, 28);
    put32(p, 0, 2);
    for (int i = 0; i < 2 + 4; ++i) {
      std::string v(8, '\0');
      put64(v, 0, std::bit_cast<std::uint64_t>(i == 2 || i == 5 ? 1.0 : (i < 2 ? 0.5 : 0.0)));
      p += v;
    }
    s[4].payload = p;
    const std::string msg = load(s);
    EXPECT_TRUE(contains(msg, "inconsistent contents") && contains(msg, "novelty has 2 features")) << msg;
  }
  {  // asymmetric precision
    auto s = sections;
    put64(s[4].payload, 28 + 3 * 8 + 8, std::bit_cast<std::uint64_t>(12345.0));
    const std::string msg = load(s);
    EXPECT_TRUE(contains(msg, "NOVL") && contains(msg, "symmetric")) << msg;
  }
  {  // reference distance 0, sample count 0, quantile 1, NaN mean
    for (auto [offset, value] : std::vector<std::pair<std::size_t, double>>{{4, 0.0}, {12, 1.0}, {28, NAN}}) {
      auto s = sections;
      put64(s[4].payload, offset, std::bit_cast<std::uint64_t>(value));
      EXPECT_TRUE(contains(load(s), "NOVL")) << load(s);
    }
    auto s = sections;
    put64(s[4].payload, 20, 0);
    EXPECT_TRUE(contains(load(s), "sample count")) << load(s);
  }
}

TEST(ModelFile, TruncationAtEveryOffsetIsAnError) {
  const std::string b = serialize_model(make_model(2, 2, PixelFormat::grey, true));
  int named_section = 0;
  for (std::size_t n = 0; n < b.size(); ++n) {
    const std::string msg = error_of([&] { (void)deserialize_model(b.substr(0, n), "m.lsm"); });
    ASSERT_TRUE(contains(msg, "m.lsm")) << n << ": " << msg;
    if (n == 0) {
      EXPECT_TRUE(contains(msg, "empty")) << msg;
    } else {
      ASSERT_TRUE(contains(msg, "truncated")) << n << ": " << msg;
    }
    if (contains(msg, "section '")) ++named_section;
  }
  std::cout << "[ INFO ] " << b.size() << " truncations, " << named_section
            << " name the section where the data stops\n";
  EXPECT_GT(named_section, static_cast<int>(b.size()) / 2);
}

TEST(ModelFile, TruncatedFileOnDiskNamesFileAndSection) {
  TempDir dir;
  const fs::path path = dir.path() / "cut.lsm";
  const std::string b = serialize_model(make_model(30, 6, PixelFormat::bgr, false));
  write_bytes(path, b.substr(0, 1000));
  const std::string msg = error_of([&] { (void)load_model(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "truncated")) << msg;
  EXPECT_TRUE(contains(msg, "DICT")) << msg;
  EXPECT_TRUE(contains(msg, "offset 1000")) << msg;
  std::cout << "[ INFO ] " << msg << "\n";
}

TEST(ModelFile, EverySingleFlippedByteIsAnError) {
  const std::string b = serialize_model(make_model(3, 2, PixelFormat::bgr, true));
  std::map<std::string, int> kinds;
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (unsigned char mask : {0x01, 0x80, 0xFF}) {
      std::string c = b;
      c[i] = static_cast<char>(c[i] ^ mask);
      const std::string msg = error_of([&] { (void)deserialize_model(c, "flip.lsm"); });
      ASSERT_FALSE(msg.empty()) << "byte " << i << " mask " << int(mask);
      const char* kind = contains(msg, "checksum")             ? "checksum"
                         : contains(msg, "not a landsight")    ? "magic"
                         : contains(msg, "version")            ? "version"
                         : contains(msg, "truncated")          ? "truncated"
                         : contains(msg, "trailing")           ? "trailing"
                                                               : "other";
      ++kinds[kind];
      if (i >= 24) {
        EXPECT_STREQ(kind, "checksum") << i << ": " << msg;
      }
    }
  }
  std::cout << "[ INFO ] " << b.size() * 3 << " flipped bytes:";
  for (const auto& [k, n] : kinds) std::cout << " " << k << " " << n;
  std::cout << "\n";
}

TEST(ModelFile, WrongMagicAndForeignFiles) {
  std::string b = serialize_model(make_model(2, 2, PixelFormat::grey, false));
  b[0] = 'X';
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(b, "x"); }), "not a landsight model"));
  for (const std::string& foreign :
       {std::string("\x89PNG\r\n\x1a\n rest of a png", 22), std::string("{\"json\": true}"),
        std::string("LSMODE"), std::string(1, '\0')}) {
    const std::string msg = error_of([&] { (void)deserialize_model(foreign, "foreign"); });
    EXPECT_TRUE(contains(msg, "foreign")) << msg;
  }
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model("", "e"); }), "empty"));
}

TEST(ModelFile, FutureVersionIsRefusedByTheVersionCheck) {
  std::string b = serialize_model(make_model(2, 2, PixelFormat::grey, false));
  put32(b, 8, 8);
  reseal(b);  // a well-formed version-8 file: only the version check can refuse it
  const std::string msg = error_of([&] { (void)deserialize_model(b, "future.lsm"); });
  EXPECT_TRUE(contains(msg, "unsupported format version 8")) << msg;
  EXPECT_TRUE(contains(msg, "versions 1 to 7")) << msg;
  put32(b, 8, 0);
  reseal(b);
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(b, "zero.lsm"); }), "unsupported format version 0"));
  EXPECT_FALSE(contains(msg, "checksum")) << msg;
}

TEST(ModelFile, MissingFileAndFolder) {
  TempDir dir;
  const fs::path path = dir.path() / "absent.lsm";
  const std::string msg = error_of([&] { (void)load_model(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "no such file")) << msg;
  EXPECT_TRUE(contains(error_of([&] { (void)load_model(dir.path()); }), "folder"));
}

TEST(ModelFile, UnknownSections) {
  const std::string b = serialize_model(make_model(2, 2, PixelFormat::grey, false));
  auto sections = split_sections(b);
  // An unknown optional section is skipped...
  auto with_optional = sections;
  with_optional.push_back({"xTRA", 0, "future data"});
  const Model m = deserialize_model(join_sections(with_optional), "opt");
  EXPECT_EQ(m.dictionary.textons, 2);
  // ...an unknown mandatory one is refused, by name.
  auto with_mandatory = sections;
  with_mandatory.insert(with_mandatory.begin() + 1, {"WARP", 1, "must understand"});
  const std::string msg = error_of([&] { (void)deserialize_model(join_sections(with_mandatory), "man"); });
  EXPECT_TRUE(contains(msg, "unknown mandatory section 'WARP'")) << msg;
  // Unknown flag bits, duplicates and missing required sections.
  auto bad_flags = sections;
  bad_flags[0].flags = 3;
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(bad_flags), "f"); }), "flags"));
  auto duplicate = sections;
  duplicate.push_back(sections[2]);
  EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(join_sections(duplicate), "d"); }), "twice"));
  for (std::size_t drop = 0; drop < sections.size(); ++drop) {
    auto missing = sections;
    missing.erase(missing.begin() + static_cast<std::ptrdiff_t>(drop));
    const std::string m2 = error_of([&] { (void)deserialize_model(join_sections(missing), "miss"); });
    EXPECT_TRUE(contains(m2, "'" + sections[drop].tag + "'") && contains(m2, "missing")) << m2;
  }
}

TEST(ModelFile, InconsistentContentsAreRefused) {
  const Model good = make_model(3, 2, PixelFormat::grey, false);
  const auto sections = split_sections(serialize_model(good));
  auto load = [&](const std::vector<Section>& s) {
    return error_of([&] { (void)deserialize_model(join_sections(s), "bad.lsm"); });
  };
  {  // regression with one weight fewer than textons (a consistent LREG on its own)
    auto s = sections;
    s[2].payload.resize(s[2].payload.size() - 8);
    put32(s[2].payload, 0, 2);
    const std::string msg = load(s);
    EXPECT_TRUE(contains(msg, "inconsistent contents") && contains(msg, "2 weights")) << msg;
  }
  {  // LREG whose count disagrees with its length
    auto s = sections;
    put32(s[2].payload, 0, 0xFFFFFFFFu);
    EXPECT_TRUE(contains(load(s), "LREG")) << load(s);
  }
  {  // NaN texton value
    auto s = sections;
    put32(s[1].payload, 12, std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN()));
    const std::string msg = load(s);
    EXPECT_TRUE(contains(msg, "inconsistent contents")) << msg;
  }
  {  // infinite intercept
    auto s = sections;
    put64(s[2].payload, 4, std::bit_cast<std::uint64_t>(std::numeric_limits<double>::infinity()));
    EXPECT_TRUE(contains(load(s), "intercept")) << load(s);
  }
  {  // texton counts whose product overflows: a size error, no huge allocation
    auto s = sections;
    put32(s[1].payload, 4, 0xFFFFFFFFu);
    put32(s[1].payload, 8, 0xFFFFFFFFu);
    EXPECT_TRUE(contains(load(s), "DICT")) << load(s);
  }
  {  // pixel format of params and dictionary disagree
    auto s = sections;
    put32(s[0].payload, 0, 3);
    EXPECT_TRUE(contains(load(s), "pixel format")) << load(s);
  }
  {  // a string length past the section's end
    auto s = sections;
    put32(s[0].payload, s[0].payload.size() - good.params.source.size() - 4, 0x7FFFFFFFu);
    EXPECT_TRUE(contains(load(s), "PARM")) << load(s);
  }
  {  // a section length past the end of the file
    std::string b = join_sections(sections);
    put32(b, 24 + 8, 0xFFFFFF00u);
    reseal(b);
    EXPECT_TRUE(contains(error_of([&] { (void)deserialize_model(b, "len"); }), "PARM"));
  }
  // Saving refuses an inconsistent model too.
  Model bad = good;
  bad.regression.weights.pop_back();
  EXPECT_TRUE(contains(error_of([&] { (void)serialize_model(bad); }), "weights"));
}

// Valid header and checksum around random changes to the body: the structural checks alone
// must catch every problem (Error, or a model that validates), never read out of bounds.
TEST(ModelFile, RandomBodiesWithValidChecksumNeverCrash) {
  const std::string b = serialize_model(make_model(3, 2, PixelFormat::bgr, true));
  std::mt19937 rng(42);
  int errors = 0, loaded = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string c = b;
    const int changes = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < changes; ++k) {
      const std::size_t at = 24 + rng() % (c.size() - 28);
      c[at] = static_cast<char>(rng());
    }
    reseal(c);
    try {
      const Model m = deserialize_model(c, "fuzz");
      m.validate();
      ++loaded;
    } catch (const Error&) {
      ++errors;
    }
  }
  std::cout << "[ INFO ] 20000 mutated bodies: " << errors << " Errors, " << loaded
            << " loaded (changed values that are still valid)\n";
  // Pure garbage, any length.
  for (int iter = 0; iter < 2000; ++iter) {
    std::string g(rng() % 200, '\0');
    for (char& ch : g) ch = static_cast<char>(rng());
    if (iter % 2 == 0 && g.size() >= 24) {
      g.replace(0, 8, std::string("LSMODEL\0", 8));
      put32(g, 8, 1);
      put64(g, 16, g.size());
      reseal(g);
    }
    EXPECT_THROW((void)deserialize_model(g, "garbage"), Error);
  }
}

TEST(ModelFile, AtomicWriteLeavesNoTemporaryAndReplacesOnlyOnSuccess) {
  TempDir dir;
  const fs::path path = dir.path() / "model.lsm";
  const Model first = make_model(4, 3, PixelFormat::grey, false);
  save_model(first, path);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"model.lsm"});

  Model second = make_model(5, 3, PixelFormat::grey, false);
  save_model(second, path);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"model.lsm"});
  EXPECT_EQ(load_model(path).dictionary.textons, 5);

  // A failing save (invalid model) leaves the old file as it was, and no temporary.
  const std::string before = read_bytes(path);
  Model bad = second;
  bad.regression.intercept = std::nan("");
  const std::string msg = error_of([&] { save_model(bad, path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"model.lsm"});

  // A missing target folder: Error naming it, nothing created.
  const fs::path nowhere = dir.path() / "no-such-folder" / "model.lsm";
  const std::string msg2 = error_of([&] { save_model(second, nowhere); });
  EXPECT_TRUE(contains(msg2, "does not exist")) << msg2;
  EXPECT_FALSE(fs::exists(nowhere.parent_path()));
  // A folder as the target.
  EXPECT_TRUE(contains(error_of([&] { save_model(second, dir.path()); }), "folder"));
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"model.lsm"});

  const fs::path tmp = temporary_path_for(path);
  EXPECT_EQ(tmp.parent_path(), path.parent_path());
  EXPECT_EQ(tmp.filename().string().rfind(temporary_prefix_for(path), 0), 0u);
  EXPECT_NE(temporary_path_for(path), temporary_path_for(path));
}

TEST(ModelFile, AtomicWriteEmptyContentAndOverwrite) {
  TempDir dir;
  const fs::path path = dir.path() / "out.bin";
  write_file_atomic(path, "first");
  EXPECT_EQ(read_bytes(path), "first");
  write_file_atomic(path, std::string_view());
  EXPECT_EQ(read_bytes(path), "");
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"out.bin"});
}

TEST(ModelFile, DescribeModel) {
  Model m = make_model(30, 6, PixelFormat::uyvy, true);
  m.params.source = "unit test";
  const std::string text = describe_model(m);
  for (const char* part : {"LSMODEL version 7", "novelty: yes", "textons: 30", "patch size: 6x6", "pixel format: uyvy",
                           "intercept 2294.5", "30 weights in [", "linear in q (features histogram)", "naive bayes: ", "50 patches per image",
                           "decaying", "source: unit test", "appearance threshold: -0.0333333333 (eps-hat > it"}) {
    EXPECT_TRUE(contains(text, part)) << part << "\n" << text;
  }
  m.params.appearance_threshold.reset();
  EXPECT_TRUE(contains(describe_model(m), "appearance threshold: none (judging uses the roughness threshold)"));
  EXPECT_GE(std::count(text.begin(), text.end(), '\n'), 8);
  std::cout << text;
}

}  // namespace
}  // namespace landsight
