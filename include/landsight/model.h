// landsight's model: everything appearance-based prediction needs (texton dictionary, regression,
// optionally the Naive Bayes classifier) and the parameters it was learned with, in one file.
//
// ---------------------------------------------------------------------------------------------
// File format ("LSMODEL", version 7; versions 1 to 6 are read too). All integers little-endian, unsigned unless noted; floats
// and doubles are their IEEE 754 bit patterns (binary32 / binary64) stored as uint32 / uint64, so
// a value reads back bit for bit on any machine.
//
//   offset  size  field
//   0       8     magic "LSMODEL\0"
//   8       4     format version (uint32): 7 (written), 1 to 7 (read)
//   12      4     reserved, 0
//   16      8     file size in bytes (uint64), the checksum included: detects truncation
//   24      ...   sections, back to back, until file size - 4
//   size-4  4     CRC-32 (IEEE, as zlib/PNG) of every byte before it
//
// A section: tag (4 ASCII bytes), flags (uint32; bit 0 = mandatory: a reader that does not know
// the tag must refuse the file; an unknown section without the bit is skipped; other bits are 0),
// payload length (uint32), payload. Strings inside payloads: uint32 byte count, then UTF-8 bytes.
// Sections (each at most once; PARM, DICT and LREG required, all but JUDG written mandatory; version 1
// has all but NOVL, ATHR, RHGT, RFEA, RTGT and NBHG, version 2 adds NOVL, version 3 ATHR,
// version 4 RHGT, version 5 RFEA, version 6 RTGT, version 7 NBHG; at most one of NBAY and NBHG):
//
//   PARM  model parameters (ModelParams below), in this order:
//           uint32 pixel format code (0 grey, 1 bgr, 2 yuv, 3 uyvy; equals the dictionary's)
//           uint32 patches per image K at prediction        uint32 training patches per image
//           uint64 patch budget                             uint32 schedule (0 constant, 1 decaying, 2 running_mean)
//           f64 alpha   f64 half life                        uint32 init (0 first_distinct, 1 random_patches)
//           uint64 seed f64 ridge
//           uint32 has roughness threshold (0/1)   f64 roughness threshold (0 when absent)
//           string source
//   DICT  texton dictionary: uint32 pixel format code, uint32 textons, uint32 patch size,
//         then textons * patch^2 * channels f32 values (texton, row, column, channel)
//   LREG  linear regression: uint32 n (= textons), f64 intercept, n f64 weights
//   NBAY  Naive Bayes: uint32 features (= textons), then per class (C1 = obstacle, C2):
//         f64 prior, int64 count, features f64 means, features f64 variances (floor included);
//         the Gaussian densities (NaiveBayesDensity::gaussian)
//   NBHG  Naive Bayes with histogram densities: uint32 features (= textons), uint32 bins per
//         feature, per feature f64 range start and f64 range width, then per class (C1, C2):
//         f64 prior, int64 count, features * bins f64 bin probabilities (feature-major)
//   NOVL  novelty (landsight/novelty.h): uint32 features (= textons), f64 reference distance,
//         f64 reference quantile, int64 samples, features f64 means, then
//         features * features f64 precision values (row-major)
//   ATHR  appearance threshold: f64, the obstacle threshold on eps-hat (ModelParams below)
//   RHGT  reference height: f64, m (ModelParams::reference_height_m below)
//   RFEA  regression features: uint32 (0 histogram, 1 sqrt; LinearRegression::features);
//         written only for sqrt, absent = histogram (as in every file before version 5)
//   RTGT  regression target: uint32 (0 linear, 1 log; LinearRegression::target), f64 the log
//         target's offset c (> 0), f64 learnt_max (the cap of the linear part); written only
//         for log, absent = linear (as in every file before version 6)
//   JUDG  judging: uint32 (1 = every patch position; ModelParams::judge_every_position);
//         written only then, and not mandatory (any version): a reader that skips it judges
//         with K random positions, as the model did before
//
// Loading checks, in this order, and throws landsight::Error naming the file: missing/unreadable
// file; too short or wrong magic ("not a landsight model"); unsupported version (says which, and
// which are supported); file size field != actual size ("truncated", naming the section and
// offset where the data stops, or "trailing bytes"); checksum ("corrupt: checksum ..."); then each
// section's bounds (never reads past the end), unknown mandatory or duplicate or missing sections,
// and consistency (sizes agree with the dictionary, every value finite and in range).
// Arbitrary bytes never crash the loader.
// ---------------------------------------------------------------------------------------------
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "landsight/dictionary_learning.h"
#include "landsight/naive_bayes.h"
#include "landsight/novelty.h"
#include "landsight/regression.h"
#include "landsight/texton.h"

namespace landsight {

inline constexpr std::uint32_t kModelFormatVersion = 7;  // the version save_model writes
inline constexpr std::uint32_t kModelOldestFormatVersion = 1;  // the oldest load_model reads

// How the model was learned, and what prediction needs besides the dictionary and weights.
struct ModelParams {
  // Pixel format of the images the model predicts on; always equal to dictionary.format.
  PixelFormat format = PixelFormat::bgr;
  // K: patch positions drawn per image at prediction; the histogram is counts / K. Also the
  // normalisation the regression was trained with, so predicting with another K is biased.
  int patches_per_image = 25;
  // Judging (JudgeParams, the loop's appearance phase): every patch position of the image and
  // of each cell instead of K random ones; the histograms the model learnt from stay K-patch
  // ones. Written as an optional section: a reader that does not know it judges with K.
  bool judge_every_position = false;
  // Dictionary learning (DictionaryLearningParams): patches drawn per training image, the patch
  // budget, learning-rate schedule with its alpha (constant rate or alpha_0) and half life
  // (decaying only, in updates), initialisation, seed.
  int training_patches_per_image = 50;
  std::int64_t patch_budget = 200000;
  LearningRateSchedule schedule = LearningRateSchedule::decaying;
  double alpha = 0.5;
  double half_life = 10000.0;
  DictionaryInit init = DictionaryInit::first_distinct;
  std::uint64_t seed = 1;
  double ridge = 0.0;  // RegressionParams::ridge the regression was fitted with
  // Roughness threshold (eps*, px per frame) that split the Naive Bayes training samples into
  // obstacle (above) and not obstacle; absent when there is no classifier.
  std::optional<double> roughness_threshold;
  // Obstacle threshold on eps-hat (eps-hat > it: obstacle), chosen on the training samples: the
  // one at which their fitted eps-hat flags as many of them as their labels eps* > roughness
  // threshold do (rate_matching_threshold, landsight/metrics.h). The regression's eps-hat
  // spreads less than eps* (it is pulled towards the mean), so the roughness threshold itself
  // flags most clear ground, or none. Absent in files before version 3, in imported models,
  // without a classifier and when the loop's calibrate_threshold is off (the paper's rule);
  // judging then uses roughness_threshold (obstacle_threshold below).
  std::optional<double> appearance_threshold;
  // The median height above the ground, m, of the frames the model learnt from (when the
  // learning knew the heights). The ground's texture shrinks in the image as the camera climbs;
  // judging a frame from another height resamples it to this ground scale first (JudgeParams::
  // ground_scale, SslParams::ground_scale). Absent before version 4 and when the heights were
  // unknown: frames are judged as they are.
  std::optional<double> reference_height_m;
  // Free text: where the model came from (data, command, import source). Any bytes.
  std::string source;
};

struct Model {
  TextonDictionary dictionary;
  LinearRegression regression;           // weights.size() == dictionary.textons
  std::optional<NaiveBayes> naive_bayes;  // features() == dictionary.textons when present
  // Novelty of a histogram against the training histograms (absent in version 1 files and in
  // models imported from the flown code); features() == dictionary.textons when present.
  std::optional<NoveltyModel> novelty;
  ModelParams params;

  // Throws Error (naming the field) unless the parts are consistent: the dictionary validates,
  // regression and classifier sizes equal the texton count, params.format equals the
  // dictionary's, every number is finite and in range.
  void validate() const;
};

// The obstacle threshold on eps-hat a model implies: its appearance threshold, else its
// roughness threshold (older and imported models), else none.
inline std::optional<double> obstacle_threshold(const Model& model) {
  return model.params.appearance_threshold ? model.params.appearance_threshold
                                           : model.params.roughness_threshold;
}

// Writes `model` (validated first) to `path` atomically: a temporary file in the same folder,
// renamed over `path` only when complete. Throws Error naming the path on failure; an existing
// file is then left as it was.
void save_model(const Model& model, const std::filesystem::path& path);

// Reads a model written by save_model. Throws Error naming the file and the problem (see the
// format comment above).
Model load_model(const std::filesystem::path& path);

// The file's bytes, and the model from bytes (`name` is used in error messages): what
// save_model / load_model do without the file system.
std::string serialize_model(const Model& model);
Model deserialize_model(std::string_view bytes, const std::string& name);

// Several human-readable lines for `landsight model info`: format, textons, patch size, pixel
// format, regression intercept and weight range, Naive Bayes presence, parameters.
std::string describe_model(const Model& model);

}  // namespace landsight
