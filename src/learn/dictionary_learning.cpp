// Kohonen / winner-take-all texton learning (landsight/dictionary_learning.h).
//
// Values are kept in double during learning: with alpha down to ~1e-4 late in a decaying
// schedule, float updates of 255-scale values would lose most of their bits. Patches are read
// into a double buffer once and compared with every texton; the nearest search here is not part
// of any cross-backend contract (only the learned, rounded dictionary is), so double is fine.
#include "landsight/dictionary_learning.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/rng.h"
#include "landsight/error.h"

namespace landsight {

namespace {
// Separates the random_patches init stream from the per-image stream of the same seed.
constexpr std::uint64_t kInitStreamSalt = 0x5EED1A17C0FFEE01ull;

void read_patch(const ImageView& image, int x, int y, int patch_size, double* out) {
  const int row_values = patch_size * image.channels;
  for (int r = 0; r < patch_size; ++r) {
    const std::uint8_t* src = image.row(y + r) + static_cast<std::ptrdiff_t>(x) * image.channels;
    for (int j = 0; j < row_values; ++j) *out++ = src[j];
  }
}

// Nearest texton by squared distance, ties to the lowest index; also returns the distance.
int nearest(const std::vector<double>& values, int textons, std::size_t length, const double* patch,
            double* distance) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < textons; ++k) {
    const double* c = values.data() + static_cast<std::size_t>(k) * length;
    double d = 0.0;
    for (std::size_t i = 0; i < length; ++i) {
      const double e = patch[i] - c[i];
      d += e * e;
    }
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  if (distance != nullptr) *distance = best_d;
  return best;
}

void require_image(const ImageView& image, int channels, int patch_size, const char* what) {
  require(!image.empty(), std::string(what) + ": empty image");
  require(image.channels == channels,
          std::string(what) + ": image has " + std::to_string(image.channels) +
              " channels, the pixel format needs " + std::to_string(channels));
  require(image.width >= patch_size && image.height >= patch_size,
          std::string(what) + ": a " + std::to_string(patch_size) + "x" +
              std::to_string(patch_size) + " patch does not fit in the " +
              std::to_string(image.width) + "x" + std::to_string(image.height) + " image");
}
}  // namespace

std::string_view learning_rate_schedule_name(LearningRateSchedule schedule) {
  switch (schedule) {
    case LearningRateSchedule::constant: return "constant";
    case LearningRateSchedule::decaying: return "decaying";
    case LearningRateSchedule::running_mean: return "running_mean";
  }
  return "decaying";
}

LearningRateSchedule parse_learning_rate_schedule(std::string_view name) {
  if (name == "constant") return LearningRateSchedule::constant;
  if (name == "decaying") return LearningRateSchedule::decaying;
  if (name == "running_mean") return LearningRateSchedule::running_mean;
  throw Error("unknown learning-rate schedule '" + std::string(name) +
              "' (valid: constant, decaying, running_mean)");
}

std::string_view dictionary_init_name(DictionaryInit init) {
  return init == DictionaryInit::first_distinct ? "first_distinct" : "random_patches";
}

DictionaryInit parse_dictionary_init(std::string_view name) {
  if (name == "first_distinct") return DictionaryInit::first_distinct;
  if (name == "random_patches") return DictionaryInit::random_patches;
  throw Error("unknown dictionary initialisation '" + std::string(name) +
              "' (valid: first_distinct, random_patches)");
}

void DictionaryLearningParams::validate() const {
  // The ranges of textons and patch_size, with the dictionary's messages. Only the shape: a
  // dictionary of that size is not allocated here (at the largest it is gigabytes, and any
  // value would be checked before the ranges are).
  TextonDictionary shape_check;
  shape_check.format = format;
  shape_check.textons = textons;
  shape_check.patch_size = patch_size;
  shape_check.validate_shape();
  require(patches_per_image >= 1, "dictionary learning: patches_per_image = " +
                                      std::to_string(patches_per_image) + " (must be >= 1)");
  require(patch_budget >= textons, "dictionary learning: patch_budget = " +
                                       std::to_string(patch_budget) + " (must be >= textons = " +
                                       std::to_string(textons) + ")");
  require(std::isfinite(alpha) && alpha > 0.0 && alpha <= 1.0,
          "dictionary learning: alpha = " + std::to_string(alpha) + " (allowed: (0, 1])");
  require(std::isfinite(half_life) && half_life > 0.0,
          "dictionary learning: half_life = " + std::to_string(half_life) + " (must be > 0)");
}

DictionaryLearner::DictionaryLearner(const DictionaryLearningParams& params) : params_(params) {
  params_.validate();
  length_ = static_cast<std::size_t>(params_.patch_size) * params_.patch_size *
            pixel_format_channels(params_.format);
  values_.assign(length_ * static_cast<std::size_t>(params_.textons), 0.0);
  patch_.assign(length_, 0.0);
  wins_.assign(static_cast<std::size_t>(params_.textons), 0);
  positions_.resize(static_cast<std::size_t>(params_.patches_per_image));
  rng_state_ = params_.seed;
}

void DictionaryLearner::add_image(const ImageView& image) {
  if (done()) return;
  const int ps = params_.patch_size;
  require_image(image, pixel_format_channels(params_.format), ps, "dictionary learning");
  if (chosen_ == 0 && params_.init == DictionaryInit::random_patches) {
    std::vector<PatchPosition> init(static_cast<std::size_t>(params_.textons));
    draw_patch_positions(0, 0, image.width, image.height, ps, params_.seed ^ kInitStreamSalt, init);
    for (int k = 0; k < params_.textons; ++k) {
      read_patch(image, init[static_cast<std::size_t>(k)].x, init[static_cast<std::size_t>(k)].y,
                 ps, values_.data() + static_cast<std::size_t>(k) * length_);
    }
    chosen_ = params_.textons;
  }
  Rng rng(rng_state_);
  const std::uint64_t image_seed = rng.next_u64();
  rng_state_ = rng.next_u64();
  draw_patch_positions(0, 0, image.width, image.height, ps, image_seed, positions_);
  for (const PatchPosition& p : positions_) {
    if (done()) break;
    take_patch(image, p.x, p.y);
  }
}

void DictionaryLearner::add_patches(const ImageView& image,
                                    std::span<const PatchPosition> positions) {
  if (done()) return;
  const int ps = params_.patch_size;
  require_image(image, pixel_format_channels(params_.format), ps, "dictionary learning");
  for (const PatchPosition& p : positions) {
    require(p.x >= 0 && p.y >= 0 && p.x + ps <= image.width && p.y + ps <= image.height, [&] {
      return "dictionary learning: patch at (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
             ") leaves the " + std::to_string(image.width) + "x" + std::to_string(image.height) +
             " image";
    });
  }
  std::size_t next = 0;
  if (chosen_ == 0 && params_.init == DictionaryInit::random_patches) {
    require(positions.size() >= static_cast<std::size_t>(params_.textons), [&] {
      return "dictionary learning: random_patches init needs at least " +
             std::to_string(params_.textons) + " patches in the first call, got " +
             std::to_string(positions.size());
    });
    for (int k = 0; k < params_.textons; ++k) {
      read_patch(image, positions[static_cast<std::size_t>(k)].x,
                 positions[static_cast<std::size_t>(k)].y, ps,
                 values_.data() + static_cast<std::size_t>(k) * length_);
    }
    chosen_ = params_.textons;
    next = static_cast<std::size_t>(params_.textons);
  }
  for (; next < positions.size() && !done(); ++next) {
    take_patch(image, positions[next].x, positions[next].y);
  }
}

void DictionaryLearner::take_patch(const ImageView& image, int x, int y) {
  read_patch(image, x, y, params_.patch_size, patch_.data());
  ++used_;
  if (chosen_ < params_.textons) {
    // first_distinct: a patch equal to a texton already chosen would leave a duplicate that
    // can never win (ties go to the lower index): a dead texton.
    for (int k = 0; k < chosen_; ++k) {
      if (std::equal(patch_.begin(), patch_.end(),
                     values_.begin() + static_cast<std::ptrdiff_t>(k * length_))) {
        return;
      }
    }
    std::copy(patch_.begin(), patch_.end(),
              values_.begin() + static_cast<std::ptrdiff_t>(chosen_ * length_));
    ++chosen_;
    return;
  }
  update(patch_.data());
}

void DictionaryLearner::update(const double* patch) {
  const int k = nearest(values_, params_.textons, length_, patch, nullptr);
  double alpha = params_.alpha;
  if (params_.schedule == LearningRateSchedule::decaying) {
    alpha = params_.alpha / (1.0 + static_cast<double>(updates_) / params_.half_life);
  } else if (params_.schedule == LearningRateSchedule::running_mean) {
    std::int64_t& m = wins_[static_cast<std::size_t>(k)];
    alpha = 1.0 / static_cast<double>(m + 2);  // the initial patch and m wins so far
    ++m;
  }
  double* c = values_.data() + static_cast<std::size_t>(k) * length_;
  for (std::size_t i = 0; i < length_; ++i) c[i] += alpha * (patch[i] - c[i]);
  ++updates_;
}

TextonDictionary DictionaryLearner::dictionary() const {
  if (!initialised()) {
    throw Error("dictionary learning: only " + std::to_string(chosen_) +
                " distinct patches seen, " + std::to_string(params_.textons) +
                " textons need as many (give more or more varied images)");
  }
  TextonDictionary d;
  d.format = params_.format;
  d.textons = params_.textons;
  d.patch_size = params_.patch_size;
  d.values.resize(values_.size());
  for (std::size_t i = 0; i < values_.size(); ++i) {
    d.values[i] = static_cast<float>(std::clamp(std::nearbyint(values_[i]), 0.0, 255.0));
  }
  return d;
}

TextonDictionary learn_dictionary(std::span<const ImageView> images,
                                  const DictionaryLearningParams& params) {
  DictionaryLearner learner(params);
  for (const ImageView& image : images) {
    if (learner.done()) break;
    learner.add_image(image);
  }
  return learner.dictionary();
}

double quantisation_error(const TextonDictionary& dictionary, std::span<const ImageView> images,
                          int patches_per_image, std::uint64_t seed) {
  dictionary.validate();
  require(patches_per_image >= 1, "quantisation error: patches_per_image = " +
                                      std::to_string(patches_per_image) + " (must be >= 1)");
  require(!images.empty(), "quantisation error: no images");
  const std::size_t length = dictionary.texton_length();
  const std::vector<double> values(dictionary.values.begin(), dictionary.values.end());
  std::vector<double> patch(length);
  std::vector<PatchPosition> positions(static_cast<std::size_t>(patches_per_image));
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    require_image(images[i], dictionary.channels(), dictionary.patch_size, "quantisation error");
    draw_patch_positions(0, 0, images[i].width, images[i].height, dictionary.patch_size, seed + i,
                         positions);
    for (const PatchPosition& p : positions) {
      read_patch(images[i], p.x, p.y, dictionary.patch_size, patch.data());
      double d = 0.0;
      nearest(values, dictionary.textons, length, patch.data(), &d);
      sum += d;
      ++count;
    }
  }
  return sum / static_cast<double>(count);
}

}  // namespace landsight
