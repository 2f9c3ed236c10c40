// The model file (format in landsight/model.h).
//
// Why a binary container of our own rather than JSON/TOML: the core library must build for a
// board with only the standard library and Eigen, and doubles must come back bit for bit (a text
// round trip of 2160 floats is easy to get subtly wrong). Why sections with lengths and a
// mandatory bit: a later version can add data that old readers skip, or must refuse, knowingly.
// Why the size field in the header: a truncated file is then reported as truncated (with the
// section where the data stops), not just as a checksum mismatch.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/atomic_write.h"
#include "core/crc32.h"
#include "landsight/error.h"
#include "landsight/model.h"

namespace landsight {
namespace {

constexpr char kMagic[8] = {'L', 'S', 'M', 'O', 'D', 'E', 'L', '\0'};
constexpr std::size_t kHeaderSize = 24;
constexpr std::size_t kChecksumSize = 4;
constexpr std::size_t kSectionHeaderSize = 12;
constexpr std::uint32_t kFlagMandatory = 1u;

constexpr char kTagParams[4] = {'P', 'A', 'R', 'M'};
constexpr char kTagDictionary[4] = {'D', 'I', 'C', 'T'};
constexpr char kTagRegression[4] = {'L', 'R', 'E', 'G'};
constexpr char kTagNaiveBayes[4] = {'N', 'B', 'A', 'Y'};
constexpr char kTagNaiveBayesHistogram[4] = {'N', 'B', 'H', 'G'};
constexpr char kTagNovelty[4] = {'N', 'O', 'V', 'L'};
constexpr char kTagAppearanceThreshold[4] = {'A', 'T', 'H', 'R'};
constexpr char kTagReferenceHeight[4] = {'R', 'H', 'G', 'T'};
constexpr char kTagRegressionFeatures[4] = {'R', 'F', 'E', 'A'};
constexpr char kTagRegressionTarget[4] = {'R', 'T', 'G', 'T'};
constexpr char kTagJudge[4] = {'J', 'U', 'D', 'G'};
constexpr std::uint32_t kJudgeEveryPosition = 1;

// Codes written in the file: fixed here, independent of the enums' underlying values.
std::uint32_t format_code(PixelFormat f) {
  switch (f) {
    case PixelFormat::grey: return 0;
    case PixelFormat::bgr: return 1;
    case PixelFormat::yuv: return 2;
    case PixelFormat::uyvy: return 3;
  }
  throw Error("model: unknown pixel format value");
}
std::optional<PixelFormat> format_from_code(std::uint32_t c) {
  switch (c) {
    case 0: return PixelFormat::grey;
    case 1: return PixelFormat::bgr;
    case 2: return PixelFormat::yuv;
    case 3: return PixelFormat::uyvy;
    default: return std::nullopt;
  }
}
std::uint32_t schedule_code(LearningRateSchedule s) {
  switch (s) {
    case LearningRateSchedule::constant: return 0u;
    case LearningRateSchedule::decaying: return 1u;
    case LearningRateSchedule::running_mean: return 2u;
  }
  return 1u;
}
std::uint32_t init_code(DictionaryInit i) { return i == DictionaryInit::first_distinct ? 0u : 1u; }

std::string tag_text(const char* tag) {
  std::string out;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<unsigned char>(tag[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out.append(hex);
    }
  }
  return out;
}

std::string hex32(std::uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

// ---------------------------------------------------------------------------------------------
// Writing.

class Writer {
 public:
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void str(const std::string& s) {
    require(s.size() <= std::numeric_limits<std::uint32_t>::max(), "model: string too long");
    u32(static_cast<std::uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  // Appends a whole section whose payload `payload` wrote.
  void section(const char* tag, std::uint32_t flags, const std::string& payload) {
    require(payload.size() <= std::numeric_limits<std::uint32_t>::max(),
            "model: section " + tag_text(tag) + " is larger than 4 GiB");
    bytes(tag, 4);
    u32(flags);
    u32(static_cast<std::uint32_t>(payload.size()));
    out_.append(payload);
  }
  std::string& data() { return out_; }

 private:
  std::string out_;
};

std::string params_payload(const ModelParams& p) {
  Writer w;
  w.u32(format_code(p.format));
  w.u32(static_cast<std::uint32_t>(p.patches_per_image));
  w.u32(static_cast<std::uint32_t>(p.training_patches_per_image));
  w.u64(static_cast<std::uint64_t>(p.patch_budget));
  w.u32(schedule_code(p.schedule));
  w.f64(p.alpha);
  w.f64(p.half_life);
  w.u32(init_code(p.init));
  w.u64(p.seed);
  w.f64(p.ridge);
  w.u32(p.roughness_threshold ? 1u : 0u);
  w.f64(p.roughness_threshold.value_or(0.0));
  w.str(p.source);
  return std::move(w.data());
}

std::string dictionary_payload(const TextonDictionary& d) {
  Writer w;
  w.u32(format_code(d.format));
  w.u32(static_cast<std::uint32_t>(d.textons));
  w.u32(static_cast<std::uint32_t>(d.patch_size));
  for (float v : d.values) w.f32(v);
  return std::move(w.data());
}

std::string regression_payload(const LinearRegression& r) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(r.weights.size()));
  w.f64(r.intercept);
  for (double v : r.weights) w.f64(v);
  return std::move(w.data());
}

std::string naive_bayes_payload(const NaiveBayes& nb) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(nb.features()));
  if (nb.density() == NaiveBayesDensity::histogram) {
    w.u32(static_cast<std::uint32_t>(nb.bins()));
    for (int i = 0; i < nb.features(); ++i) {
      w.f64(nb.low()[static_cast<std::size_t>(i)]);
      w.f64(nb.width()[static_cast<std::size_t>(i)]);
    }
    for (int c = 0; c < 2; ++c) {
      w.f64(nb.prior(c));
      w.i64(static_cast<std::int64_t>(nb.count(c)));
      for (double v : nb.probability(c)) w.f64(v);
    }
    return std::move(w.data());
  }
  for (int c = 0; c < 2; ++c) {
    w.f64(nb.prior(c));
    w.i64(static_cast<std::int64_t>(nb.count(c)));
    for (double v : nb.mean(c)) w.f64(v);
    for (double v : nb.variance(c)) w.f64(v);
  }
  return std::move(w.data());
}

std::string novelty_payload(const NoveltyModel& nm) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(nm.features()));
  w.f64(nm.reference_distance());
  w.f64(nm.reference_quantile());
  w.i64(static_cast<std::int64_t>(nm.samples()));
  for (double v : nm.mean()) w.f64(v);
  for (double v : nm.precision()) w.f64(v);
  return std::move(w.data());
}

// ---------------------------------------------------------------------------------------------
// Reading. Every read checks the bytes left first, so no input reads out of bounds.

class Reader {
 public:
  Reader(std::string_view data, std::size_t begin, std::size_t end, std::string context)
      : data_(data), pos_(begin), end_(end), context_(std::move(context)) {}

  std::size_t left() const { return end_ - pos_; }
  std::size_t offset() const { return pos_; }
  bool at_end() const { return pos_ == end_; }

  [[noreturn]] void fail(const std::string& what) const { throw Error(context_ + ": " + what); }

  void need(std::size_t n, const char* what) const {
    if (left() < n) {
      fail(std::string("section ends at offset ") + std::to_string(end_) + " inside " + what +
           " (at offset " + std::to_string(pos_) + ", needs " + std::to_string(n) +
           " bytes, has " + std::to_string(left()) + ")");
    }
  }
  std::uint32_t u32(const char* what) {
    need(4, what);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
    pos_ += 4;
    return v;
  }
  std::uint64_t u64(const char* what) {
    need(8, what);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
    pos_ += 8;
    return v;
  }
  std::int64_t i64(const char* what) { return static_cast<std::int64_t>(u64(what)); }
  float f32(const char* what) { return std::bit_cast<float>(u32(what)); }
  double f64(const char* what) { return std::bit_cast<double>(u64(what)); }
  std::string str(const char* what) {
    const std::uint32_t n = u32(what);
    need(n, what);
    std::string s(data_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  void expect_end() const {
    if (!at_end()) fail(std::to_string(left()) + " unexpected bytes at the end of the section");
  }

 private:
  std::string_view data_;
  std::size_t pos_;
  std::size_t end_;
  std::string context_;
};

std::uint32_t le32(std::string_view data, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(data[at + i])) << (8 * i);
  return v;
}
std::uint64_t le64(std::string_view data, std::size_t at) {
  return std::uint64_t(le32(data, at)) | (std::uint64_t(le32(data, at + 4)) << 32);
}

int to_int(std::uint32_t v, const char* field, const Reader& r) {
  if (v > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    r.fail(std::string(field) + " " + std::to_string(v) + " is out of range");
  }
  return static_cast<int>(v);
}

ModelParams read_params(Reader& r) {
  ModelParams p;
  const std::uint32_t fc = r.u32("pixel format");
  const auto f = format_from_code(fc);
  if (!f) r.fail("unknown pixel format code " + std::to_string(fc) + " (0..3 are defined)");
  p.format = *f;
  p.patches_per_image = to_int(r.u32("patches per image"), "patches per image", r);
  p.training_patches_per_image =
      to_int(r.u32("training patches per image"), "training patches per image", r);
  const std::uint64_t budget = r.u64("patch budget");
  if (budget > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    r.fail("patch budget " + std::to_string(budget) + " is out of range");
  }
  p.patch_budget = static_cast<std::int64_t>(budget);
  const std::uint32_t sc = r.u32("schedule");
  if (sc > 2) r.fail("unknown learning-rate schedule code " + std::to_string(sc) + " (0..2 are defined)");
  p.schedule = sc == 0 ? LearningRateSchedule::constant
                       : (sc == 1 ? LearningRateSchedule::decaying : LearningRateSchedule::running_mean);
  p.alpha = r.f64("alpha");
  p.half_life = r.f64("half life");
  const std::uint32_t ic = r.u32("init");
  if (ic > 1) r.fail("unknown dictionary init code " + std::to_string(ic) + " (0, 1 are defined)");
  p.init = ic == 0 ? DictionaryInit::first_distinct : DictionaryInit::random_patches;
  p.seed = r.u64("seed");
  p.ridge = r.f64("ridge");
  const std::uint32_t has_threshold = r.u32("threshold flag");
  if (has_threshold > 1) r.fail("threshold flag " + std::to_string(has_threshold) + " (must be 0 or 1)");
  const double threshold = r.f64("roughness threshold");
  if (has_threshold == 1) p.roughness_threshold = threshold;
  p.source = r.str("source");
  r.expect_end();
  return p;
}

TextonDictionary read_dictionary(Reader& r) {
  TextonDictionary d;
  const std::uint32_t fc = r.u32("pixel format");
  const auto f = format_from_code(fc);
  if (!f) r.fail("unknown pixel format code " + std::to_string(fc) + " (0..3 are defined)");
  d.format = *f;
  d.textons = to_int(r.u32("texton count"), "texton count", r);
  d.patch_size = to_int(r.u32("patch size"), "patch size", r);
  // Compared by division, so that no product can overflow whatever the counts say.
  const std::uint64_t per_texton =
      std::uint64_t(d.patch_size) * std::uint64_t(d.patch_size) * std::uint64_t(d.channels());
  const std::uint64_t values_left = r.left() / 4;
  if (r.left() % 4 != 0 || per_texton == 0 || d.textons == 0 ||
      values_left / per_texton != std::uint64_t(d.textons) || values_left % per_texton != 0) {
    r.fail(std::to_string(d.textons) + " textons of " + std::to_string(d.patch_size) + "x" +
           std::to_string(d.patch_size) + "x" + std::to_string(d.channels()) +
           " values need " + std::to_string(std::uint64_t(d.textons) * per_texton * 4) +
           " bytes, the section holds " + std::to_string(r.left()));
  }
  d.values.resize(static_cast<std::size_t>(values_left));
  for (float& v : d.values) v = r.f32("texton values");
  r.expect_end();
  return d;
}

LinearRegression read_regression(Reader& r) {
  LinearRegression reg;
  const std::uint32_t n = r.u32("weight count");
  reg.intercept = r.f64("intercept");
  if (r.left() / 8 != n || r.left() % 8 != 0) {
    r.fail(std::to_string(n) + " weights need " + std::to_string(std::uint64_t(n) * 8) +
           " bytes, the section holds " + std::to_string(r.left()));
  }
  reg.weights.resize(n);
  for (double& v : reg.weights) v = r.f64("weights");
  return reg;
}

struct NaiveBayesParts {
  NaiveBayesDensity density = NaiveBayesDensity::gaussian;
  std::uint32_t features = 0;
  std::array<double, 2> prior{};
  std::array<long, 2> count{};
  std::array<std::vector<double>, 2> mean;
  std::array<std::vector<double>, 2> variance;
  int bins = 0;
  std::vector<double> low, width;
  std::array<std::vector<double>, 2> probability;
};

long read_class_count(Reader& r, int c) {
  const std::int64_t count = r.i64("count");
  if (count < 1 || count > std::numeric_limits<long>::max()) {
    r.fail("class " + std::to_string(c + 1) + " sample count " + std::to_string(count) +
           " (must be >= 1)");
  }
  return static_cast<long>(count);
}

NaiveBayesParts read_naive_bayes_histogram(Reader& r) {
  NaiveBayesParts parts;
  parts.density = NaiveBayesDensity::histogram;
  const std::uint32_t n = r.u32("feature count");
  const std::uint32_t bins = r.u32("bins per feature");
  if (n == 0 || bins < 2 || bins > static_cast<std::uint32_t>(kMaxNaiveBayesBins)) {
    r.fail(std::to_string(n) + " features of " + std::to_string(bins) + " bins (need >= 1 features of 2.." +
           std::to_string(kMaxNaiveBayesBins) + " bins)");
  }
  // n < 2^32 and bins <= kMaxNaiveBayesBins (1e4): no product below overflows 64 bits.
  const std::uint64_t need = 16 * std::uint64_t(n) + 2 * (16 + 8 * std::uint64_t(n) * bins);
  if (r.left() != need) {
    r.fail(std::to_string(n) + " features of " + std::to_string(bins) + " bins need " +
           std::to_string(need) + " bytes, the section holds " + std::to_string(r.left()));
  }
  parts.features = n;
  parts.bins = static_cast<int>(bins);
  parts.low.resize(n);
  parts.width.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    parts.low[i] = r.f64("range start");
    parts.width[i] = r.f64("range width");
  }
  for (int c = 0; c < 2; ++c) {
    parts.prior[c] = r.f64("prior");
    parts.count[c] = read_class_count(r, c);
    parts.probability[c].resize(std::size_t(n) * bins);
    for (double& v : parts.probability[c]) v = r.f64("bin probabilities");
  }
  r.expect_end();
  return parts;
}

NaiveBayesParts read_naive_bayes(Reader& r) {
  NaiveBayesParts parts;
  const std::uint32_t n = r.u32("feature count");
  parts.features = n;
  const std::uint64_t per_class = 16 + 16 * std::uint64_t(n);
  if (r.left() != 2 * per_class) {
    r.fail(std::to_string(n) + " features need " + std::to_string(2 * per_class) +
           " bytes, the section holds " + std::to_string(r.left()));
  }
  for (int c = 0; c < 2; ++c) {
    parts.prior[c] = r.f64("prior");
    parts.count[c] = read_class_count(r, c);
    parts.mean[c].resize(n);
    for (double& v : parts.mean[c]) v = r.f64("means");
    parts.variance[c].resize(n);
    for (double& v : parts.variance[c]) v = r.f64("variances");
  }
  r.expect_end();
  return parts;
}

NoveltyModel read_novelty(Reader& r) {
  const std::uint32_t n = r.u32("feature count");
  const double reference = r.f64("reference distance");
  const double quantile = r.f64("reference quantile");
  const std::int64_t samples = r.i64("sample count");
  if (samples < 1 || samples > std::numeric_limits<long>::max()) {
    r.fail("sample count " + std::to_string(samples) + " (must be >= 1)");
  }
  // By division, so that no product overflows whatever n says.
  const std::uint64_t values = r.left() / 8;
  if (r.left() % 8 != 0 || n == 0 || values / (std::uint64_t(n) + 1) != n ||
      values % (std::uint64_t(n) + 1) != 0) {
    r.fail(std::to_string(n) + " features need " + std::to_string(n) + " + " + std::to_string(n) +
           "^2 values, the section holds " + std::to_string(r.left()) + " bytes");
  }
  std::vector<double> mean(n), precision(std::size_t(n) * n);
  for (double& v : mean) v = r.f64("means");
  for (double& v : precision) v = r.f64("precision");
  r.expect_end();
  try {
    return NoveltyModel::from_parameters(std::move(mean), std::move(precision), reference,
                                         quantile, static_cast<long>(samples));
  } catch (const Error& e) {
    r.fail(std::string("inconsistent contents: ") + e.what());
  }
}

NaiveBayes rebuild_naive_bayes(const NaiveBayesParts& p, const std::string& context) {
  try {
    if (p.density == NaiveBayesDensity::histogram) {
      return NaiveBayes::from_histogram_parameters(p.prior, p.count, p.bins, p.low, p.width, p.probability);
    }
    return NaiveBayes::from_parameters(p.prior, p.count, p.mean, p.variance);
  } catch (const Error& e) {
    throw Error(context + ": inconsistent contents: " + e.what());
  }
}

void check_finite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw Error("model: " + what + " is not finite (" + std::to_string(v) + ")");
}

}  // namespace

// ---------------------------------------------------------------------------------------------

void Model::validate() const {
  dictionary.validate();
  require(params.format == dictionary.format,
          "model: params pixel format " + std::string(pixel_format_name(params.format)) +
              " differs from the dictionary's " +
              std::string(pixel_format_name(dictionary.format)));
  require(regression.weights.size() == static_cast<std::size_t>(dictionary.textons),
          "model: regression has " + std::to_string(regression.weights.size()) +
              " weights, the dictionary " + std::to_string(dictionary.textons) +
              " textons (must be equal)");
  check_finite(regression.intercept, "regression intercept");
  for (std::size_t k = 0; k < regression.weights.size(); ++k) {
    check_finite(regression.weights[k], "regression weight " + std::to_string(k));
  }
  check_regression_target(regression);
  if (naive_bayes) {
    const NaiveBayes& nb = *naive_bayes;
    require(nb.features() == dictionary.textons,
            "model: Naive Bayes has " + std::to_string(nb.features()) + " features, the dictionary " +
                std::to_string(dictionary.textons) + " textons (must be equal)");
    for (int c = 0; c < 2; ++c) {
      const std::string cls = "Naive Bayes class " + std::to_string(c + 1) + " ";
      require(std::isfinite(nb.prior(c)) && nb.prior(c) > 0 && nb.prior(c) < 1,
              "model: " + cls + "prior " + std::to_string(nb.prior(c)) + " (must be in (0, 1))");
      require(nb.count(c) >= 1, "model: " + cls + "has no samples");
      if (nb.density() == NaiveBayesDensity::histogram) {
        for (double v : nb.probability(c)) {
          require(std::isfinite(v) && v > 0 && v < 1, "model: " + cls + "has a bin probability outside (0, 1)");
        }
        continue;
      }
      for (int i = 0; i < nb.features(); ++i) {
        check_finite(nb.mean(c)[i], cls + "mean " + std::to_string(i));
        const double v = nb.variance(c)[i];
        require(std::isfinite(v) && v > 0,
                "model: " + cls + "variance " + std::to_string(i) + " = " + std::to_string(v) +
                    " (must be finite and > 0)");
      }
    }
  }
  if (novelty) {
    require(novelty->features() == dictionary.textons,
            "model: novelty has " + std::to_string(novelty->features()) + " features, the dictionary " +
                std::to_string(dictionary.textons) + " textons (must be equal)");
  }
  require(params.patches_per_image >= 1,
          "model: params.patches_per_image " + std::to_string(params.patches_per_image) +
              " (must be >= 1)");
  require(params.training_patches_per_image >= 1,
          "model: params.training_patches_per_image " +
              std::to_string(params.training_patches_per_image) + " (must be >= 1)");
  require(params.patch_budget >= 0,
          "model: params.patch_budget " + std::to_string(params.patch_budget) + " (must be >= 0)");
  require(std::isfinite(params.alpha) && params.alpha > 0 && params.alpha <= 1,
          "model: params.alpha " + std::to_string(params.alpha) + " (must be in (0, 1])");
  require(std::isfinite(params.half_life) && params.half_life > 0,
          "model: params.half_life " + std::to_string(params.half_life) + " (must be finite and > 0)");
  require(std::isfinite(params.ridge) && params.ridge >= 0,
          "model: params.ridge " + std::to_string(params.ridge) + " (must be finite and >= 0)");
  if (params.roughness_threshold) {
    check_finite(*params.roughness_threshold, "params.roughness_threshold");
  }
  if (params.appearance_threshold) {
    check_finite(*params.appearance_threshold, "params.appearance_threshold");
  }
  if (params.reference_height_m) {
    require(std::isfinite(*params.reference_height_m) && *params.reference_height_m > 0,
            "model: params.reference_height_m " + std::to_string(*params.reference_height_m) +
                " (must be finite and > 0 m)");
  }
}

std::string serialize_model(const Model& model) {
  model.validate();
  Writer w;
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kModelFormatVersion);
  w.u32(0);
  w.u64(0);  // file size, patched below
  w.section(kTagParams, kFlagMandatory, params_payload(model.params));
  w.section(kTagDictionary, kFlagMandatory, dictionary_payload(model.dictionary));
  w.section(kTagRegression, kFlagMandatory, regression_payload(model.regression));
  if (model.naive_bayes) {
    w.section(model.naive_bayes->density() == NaiveBayesDensity::histogram ? kTagNaiveBayesHistogram : kTagNaiveBayes,
              kFlagMandatory, naive_bayes_payload(*model.naive_bayes));
  }
  if (model.novelty) w.section(kTagNovelty, kFlagMandatory, novelty_payload(*model.novelty));
  if (model.params.appearance_threshold) {
    Writer t;
    t.f64(*model.params.appearance_threshold);
    w.section(kTagAppearanceThreshold, kFlagMandatory, t.data());
  }
  if (model.params.reference_height_m) {
    Writer t;
    t.f64(*model.params.reference_height_m);
    w.section(kTagReferenceHeight, kFlagMandatory, t.data());
  }
  if (model.regression.features != RegressionFeatures::histogram) {
    Writer t;
    t.u32(1);  // sqrt, the one code written (histogram: no section)
    w.section(kTagRegressionFeatures, kFlagMandatory, t.data());
  }
  if (model.regression.target != RegressionTarget::linear) {
    Writer t;
    t.u32(1);  // log, the one code written (linear: no section)
    t.f64(model.regression.target_offset);
    t.f64(model.regression.learnt_max);
    w.section(kTagRegressionTarget, kFlagMandatory, t.data());
  }
  if (model.params.judge_every_position) {
    // Not mandatory: a reader that skips it judges with the model's K, still a valid judgement.
    Writer t;
    t.u32(kJudgeEveryPosition);
    w.section(kTagJudge, 0, t.data());
  }
  std::string& out = w.data();
  const std::uint64_t size = out.size() + kChecksumSize;
  for (int i = 0; i < 8; ++i) out[16 + i] = static_cast<char>((size >> (8 * i)) & 0xFFu);
  const std::uint32_t crc = crc32(std::span(reinterpret_cast<const std::uint8_t*>(out.data()), out.size()));
  w.u32(crc);
  return std::move(out);
}

Model deserialize_model(std::string_view data, const std::string& name) {
  const std::string file = "model '" + name + "'";
  const std::size_t size = data.size();

  if (size == 0) throw Error(file + ": empty file (not a landsight model)");
  const std::size_t magic_have = std::min(size, sizeof kMagic);
  if (std::memcmp(data.data(), kMagic, magic_have) != 0) {
    throw Error(file + ": not a landsight model (bad magic bytes; expected \"LSMODEL\\0\")");
  }
  if (size < 12) {
    throw Error(file + ": truncated: " + std::to_string(size) +
                " bytes, ends inside the header (the version is at offset 8)");
  }
  const std::uint32_t version = le32(data, 8);
  if (version < kModelOldestFormatVersion || version > kModelFormatVersion) {
    throw Error(file + ": unsupported format version " + std::to_string(version) +
                " (this build reads versions " + std::to_string(kModelOldestFormatVersion) +
                " to " + std::to_string(kModelFormatVersion) + ")");
  }
  if (size < kHeaderSize + kChecksumSize) {
    throw Error(file + ": truncated: " + std::to_string(size) + " bytes, shorter than the " +
                std::to_string(kHeaderSize + kChecksumSize) + "-byte header and checksum");
  }
  const std::uint64_t declared = le64(data, 16);
  if (declared > size) {
    // Say where the data stops: walk the section headers that are still complete.
    std::string where = "in the header";
    std::size_t pos = kHeaderSize;
    while (true) {
      if (pos + kSectionHeaderSize > size) {
        where = "in the header of the section at offset " + std::to_string(pos);
        break;
      }
      const std::uint64_t len = le32(data, pos + 8);
      const std::uint64_t payload_end = pos + kSectionHeaderSize + len;
      if (payload_end > size) {
        where = "inside section '" + tag_text(data.data() + pos) + "' (payload at offset " +
                std::to_string(pos + kSectionHeaderSize) + ", " + std::to_string(len) + " bytes)";
        break;
      }
      pos = static_cast<std::size_t>(payload_end);
      if (pos + kChecksumSize >= declared) {
        where = "in the checksum at offset " + std::to_string(declared - kChecksumSize);
        break;
      }
    }
    throw Error(file + ": truncated: " + std::to_string(size) + " bytes of " +
                std::to_string(declared) + "; the data stops at offset " + std::to_string(size) +
                " " + where);
  }
  if (declared < size) {
    throw Error(file + ": " + std::to_string(size - declared) + " trailing bytes after the " +
                std::to_string(declared) + " the header declares (corrupt or not one model)");
  }
  const std::size_t body_end = size - kChecksumSize;
  const std::uint32_t stored = le32(data, body_end);
  const std::uint32_t computed =
      crc32(std::span(reinterpret_cast<const std::uint8_t*>(data.data()), body_end));
  if (stored != computed) {
    throw Error(file + ": corrupt: checksum mismatch (stored " + hex32(stored) + ", computed " +
                hex32(computed) + ")");
  }
  if (le32(data, 12) != 0) {
    throw Error(file + ": reserved header field is " + hex32(le32(data, 12)) + " (must be 0)");
  }

  Model model;
  bool have_params = false, have_dictionary = false, have_regression = false;
  std::optional<NaiveBayesParts> nb_parts;
  std::optional<double> appearance_threshold;  // ATHR: into the params once PARM is read
  std::optional<double> reference_height;      // RHGT: likewise
  bool judge_every_position = false;            // JUDG
  std::optional<RegressionFeatures> features;  // RFEA: into the regression once LREG is read
  std::optional<std::array<double, 2>> log_target;  // RTGT (offset, learnt maximum): likewise
  std::vector<std::string> seen;
  std::size_t pos = kHeaderSize;
  while (pos < body_end) {
    if (body_end - pos < kSectionHeaderSize) {
      throw Error(file + ": truncated: section header at offset " + std::to_string(pos) +
                  " needs 12 bytes, " + std::to_string(body_end - pos) + " left");
    }
    const char* tag = data.data() + pos;
    const std::string tag_name = tag_text(tag);
    const std::uint32_t flags = le32(data, pos + 4);
    const std::uint32_t len = le32(data, pos + 8);
    const std::size_t begin = pos + kSectionHeaderSize;
    if (len > body_end - begin) {
      throw Error(file + ": truncated: section '" + tag_name + "' at offset " + std::to_string(pos) +
                  " says " + std::to_string(len) + " bytes, " + std::to_string(body_end - begin) +
                  " left");
    }
    if ((flags & ~kFlagMandatory) != 0) {
      throw Error(file + ": section '" + tag_name + "' has unknown flags " + hex32(flags));
    }
    if (std::find(seen.begin(), seen.end(), tag_name) != seen.end()) {
      throw Error(file + ": section '" + tag_name + "' appears twice");
    }
    seen.push_back(tag_name);
    Reader r(data, begin, begin + len,
             file + ": section '" + tag_name + "' at offset " + std::to_string(pos));
    if (std::memcmp(tag, kTagParams, 4) == 0) {
      model.params = read_params(r);
      have_params = true;
    } else if (std::memcmp(tag, kTagDictionary, 4) == 0) {
      model.dictionary = read_dictionary(r);
      have_dictionary = true;
    } else if (std::memcmp(tag, kTagRegression, 4) == 0) {
      model.regression = read_regression(r);
      have_regression = true;
    } else if (std::memcmp(tag, kTagNaiveBayes, 4) == 0 ||
               (std::memcmp(tag, kTagNaiveBayesHistogram, 4) == 0 && version >= 7)) {
      if (nb_parts) throw Error(file + ": sections 'NBAY' and 'NBHG' both hold a Naive Bayes (at most one may)");
      nb_parts = std::memcmp(tag, kTagNaiveBayes, 4) == 0 ? read_naive_bayes(r) : read_naive_bayes_histogram(r);
    } else if (std::memcmp(tag, kTagNovelty, 4) == 0 && version >= 2) {
      model.novelty = read_novelty(r);
    } else if (std::memcmp(tag, kTagAppearanceThreshold, 4) == 0 && version >= 3) {
      appearance_threshold = r.f64("appearance threshold");
      r.expect_end();
    } else if (std::memcmp(tag, kTagReferenceHeight, 4) == 0 && version >= 4) {
      reference_height = r.f64("reference height");
      r.expect_end();
    } else if (std::memcmp(tag, kTagRegressionFeatures, 4) == 0 && version >= 5) {
      const std::uint32_t code = r.u32("regression features");
      if (code != static_cast<std::uint32_t>(RegressionFeatures::sqrt)) {
        r.fail("regression features code " + std::to_string(code) +
               " (must be 1, sqrt; histogram features are written as no section)");
      }
      features = RegressionFeatures::sqrt;
      r.expect_end();
    } else if (std::memcmp(tag, kTagRegressionTarget, 4) == 0 && version >= 6) {
      const std::uint32_t code = r.u32("regression target");
      if (code != static_cast<std::uint32_t>(RegressionTarget::log)) {
        r.fail("regression target code " + std::to_string(code) +
               " (must be 1, log; a linear target is written as no section)");
      }
      const double offset = r.f64("log target offset");
      log_target = std::array<double, 2>{offset, r.f64("log target's learnt maximum")};
      r.expect_end();
    } else if (std::memcmp(tag, kTagJudge, 4) == 0) {
      const std::uint32_t code = r.u32("judging");
      if (code != kJudgeEveryPosition) {
        r.fail("judging code " + std::to_string(code) +
               " (must be 1, every position; K random positions are written as no section)");
      }
      judge_every_position = true;
      r.expect_end();
    } else if ((flags & kFlagMandatory) != 0) {
      throw Error(file + ": unknown mandatory section '" + tag_name + "' at offset " +
                  std::to_string(pos) + " (written by a newer landsight?)");
    }
    pos = begin + len;
  }
  if (!have_params) throw Error(file + ": section 'PARM' (model parameters) is missing");
  if (!have_dictionary) throw Error(file + ": section 'DICT' (texton dictionary) is missing");
  if (!have_regression) throw Error(file + ": section 'LREG' (regression) is missing");
  model.params.appearance_threshold = appearance_threshold;
  model.params.reference_height_m = reference_height;
  model.params.judge_every_position = judge_every_position;
  if (features) model.regression.features = *features;
  if (log_target) {
    model.regression.target = RegressionTarget::log;
    model.regression.target_offset = (*log_target)[0];
    model.regression.learnt_max = (*log_target)[1];
  }
  if (nb_parts) {
    if (nb_parts->features != static_cast<std::uint32_t>(model.dictionary.textons)) {
      throw Error(file + ": inconsistent contents: Naive Bayes has " +
                  std::to_string(nb_parts->features) + " features, the dictionary " +
                  std::to_string(model.dictionary.textons) + " textons (must be equal)");
    }
    model.naive_bayes = rebuild_naive_bayes(*nb_parts, file);
  }
  try {
    model.validate();
  } catch (const Error& e) {
    throw Error(file + ": inconsistent contents: " + e.what());
  }
  return model;
}

void save_model(const Model& model, const std::filesystem::path& path) {
  std::string bytes;
  try {
    bytes = serialize_model(model);
  } catch (const Error& e) {
    throw Error("cannot save model '" + path.string() + "': " + e.what());
  }
  write_file_atomic(path, bytes);
}

Model load_model(const std::filesystem::path& path) {
  const std::string shown = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw Error("model '" + shown + "': no such file");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("model '" + shown + "': is a folder, not a model file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("model '" + shown + "': cannot open for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("model '" + shown + "': read error");
  return deserialize_model(bytes, shown);
}

std::string describe_model(const Model& model) {
  std::ostringstream out;
  out.precision(9);
  const TextonDictionary& d = model.dictionary;
  const ModelParams& p = model.params;
  out << "format: landsight model (LSMODEL version " << kModelFormatVersion << ")\n";
  out << "textons: " << d.textons << "\n";
  out << "patch size: " << d.patch_size << "x" << d.patch_size << " px, " << d.channels()
      << " value(s) per pixel (" << d.texton_length() << " per texton)\n";
  out << "pixel format: " << pixel_format_name(d.format) << "\n";
  if (!d.values.empty()) {
    const auto [lo, hi] = std::minmax_element(d.values.begin(), d.values.end());
    const bool integral = std::all_of(d.values.begin(), d.values.end(),
                                      [](float v) { return v == std::nearbyint(v); });
    out << "texton values: " << *lo << " .. " << *hi
        << (integral ? " (integers: exact int16 matching)" : " (non-integer: 16-bit fixed-point matching)")
        << "\n";
  }
  out << "regression: intercept " << model.regression.intercept;
  if (!model.regression.weights.empty()) {
    const auto [lo, hi] =
        std::minmax_element(model.regression.weights.begin(), model.regression.weights.end());
    out << ", " << model.regression.weights.size() << " weights in [" << *lo << ", " << *hi << "]";
  }
  out << ", linear in " << (model.regression.features == RegressionFeatures::sqrt ? "sqrt(q)" : "q")
      << " (features " << regression_features_name(model.regression.features) << ")";
  if (model.regression.target == RegressionTarget::log) {
    const LinearRegression& g = model.regression;
    out << ", learnt on log(eps* + " << g.target_offset << ") (target log; eps-hat = exp(f(q)) - "
        << g.target_offset << ", f capped at the learnt maximum " << g.learnt_max << ")";
  } else {
    out << ", learnt on eps* (target linear)";
  }
  out << "\n";
  if (model.naive_bayes) {
    const NaiveBayes& nb = *model.naive_bayes;
    out << "naive bayes: yes, " << nb.features() << " features, "
        << (nb.density() == NaiveBayesDensity::histogram
                ? "histogram densities (" + std::to_string(nb.bins()) + " bins per feature)"
                : std::string("Gaussian densities"))
        << "; obstacle (C1) prior " << nb.prior(0)
        << " (" << nb.count(0) << " samples), not obstacle (C2) prior " << nb.prior(1) << " ("
        << nb.count(1) << " samples)\n";
  } else {
    out << "naive bayes: no\n";
  }
  if (model.novelty) {
    out << "novelty: yes, " << model.novelty->features() << " features, " << model.novelty->samples()
        << " training histograms; 1 = distance " << model.novelty->reference_distance() << " (the "
        << model.novelty->reference_quantile() << " quantile of held-out training frames)\n";
  } else {
    out << "novelty: no\n";
  }
  out << "roughness threshold: ";
  if (p.roughness_threshold) {
    out << *p.roughness_threshold << "\n";
  } else {
    out << "none\n";
  }
  out << "appearance threshold: ";
  if (p.appearance_threshold) {
    out << *p.appearance_threshold << " (eps-hat > it: obstacle; chosen on the training samples)\n";
  } else {
    out << "none (judging uses the roughness threshold)\n";
  }
  out << "reference height: ";
  if (p.reference_height_m) {
    out << *p.reference_height_m << " m (frames from other heights are resampled to its ground scale)\n";
  } else {
    out << "none (frames are judged at their own scale)\n";
  }
  if (p.judge_every_position) {
    out << "prediction: every patch position (entropy and novelty from " << p.patches_per_image
        << " random patches per image)\n";
  } else {
    out << "prediction: " << p.patches_per_image << " patches per image (histogram / "
        << p.patches_per_image << ")\n";
  }
  out << "learning: " << learning_rate_schedule_name(p.schedule) << " rate, alpha " << p.alpha;
  if (p.schedule == LearningRateSchedule::decaying) out << ", half life " << p.half_life;
  out << "; init " << dictionary_init_name(p.init) << "; " << p.training_patches_per_image
      << " patches per training image; budget " << p.patch_budget << "; seed " << p.seed
      << "; ridge " << p.ridge << "\n";
  out << "source: " << (p.source.empty() ? std::string("(none)") : p.source) << "\n";
  return out.str();
}

}  // namespace landsight
