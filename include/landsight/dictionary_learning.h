// Learning a texton dictionary: Kohonen / winner-take-all online clustering of image patches.
//
// Each training patch x (patch_size x patch_size x channels values, (row, column, channel), as
// the textons) moves only its nearest texton c (squared Euclidean distance, ties to the lowest
// index) towards it: c += alpha_n * (x - c). No neighbourhood (the flown code has none either),
// so this is online k-means with a learning-rate schedule:
//   constant:  alpha_n = alpha                       (the flown code: 0.5)
//   decaying:  alpha_n = alpha / (1 + n / half_life)  (n = updates so far; alpha halves after
//                                                      half_life updates)
//   running_mean: alpha = 1 / (m_c + 1), m_c the updates texton c has had (MacQueen's
//                 sequential k-means): every texton is the exact mean of its initial patch and
//                 of every patch it won, so it settles on its cluster's mean instead of
//                 following its last few dozen wins (alpha and half_life are not used)
// Initialisation (deterministic for a seed):
//   first_distinct  the first `textons` training patches that differ from every texton chosen
//                   so far become the textons (those patches are used up, no update);
//   random_patches  `textons` patches at random positions of the first image (their own RNG
//                   stream, derived from the seed); every training patch then updates.
// Training patches: patches_per_image positions per image, drawn uniformly (draw_patch_positions)
// with a seed taken from the learner's RNG, so a run is reproducible image by image. Learning
// stops for good once patch_budget patches were used (the flown code: 200 000).
//
// Output: after learning, dictionary() rounds every value to the nearest integer (and clamps to
// 0..255, which the updates never leave anyway: a texton stays in the convex hull of its init and
// the patches). Why integers: the matcher then runs in exact integer arithmetic with
// fraction_bits 0 (int16 values, int32 sums, the fast path of the texton stage), and a rounding
// of at most 0.5 per value is far below the spread of real patches (see the measurement below).
//
// Default schedule, measured (quantisation error = mean squared distance of held-out patches to
// their nearest texton, per patch; lower is better). 30 textons, 6x6 patches, 200 000 training
// patches (50 per frame), first_distinct init, integer-rounded dictionaries;
//   data: ris-downward frames (real, grey 320x240); train 600..1099 (cycled until the budget),
//   held out 1100..1199 (200 patches each). Colour made from them: B, G, R = frames t, t+7, t+14;
//   yuv and uyvy converted from that BGR (io/raw_frame.h, BT.601). Mean over seeds 1, 2, 3:
//                        grey     bgr      yuv     uyvy
//     constant 0.5      13684   144973    43779   28196   (the flown code's rate)
//     constant 0.05      9732   102560    30515   19884
//     constant 0.01     10344    98782    29618   19622
//     0.5/(1+n/100)     13673   101435    31058   20466
//     0.5/(1+n/1000)    12067    97687    29811   19728
//     0.5/(1+n/10000)    9504    98903    29773   19554   <- default
//   The decaying 0.5/(1+n/10000) is best on grey and uyvy and within 1.3 % of the best on bgr
//   and yuv; a constant 0.5 is 44-48 % worse everywhere (each update jumps half-way to one
//   noisy patch, so the textons never settle).
//   running_mean, on what the dictionary is for (landsight eval, the 18 rendered scenes, bgr,
//   landsight preset): eps-hat's AUC on unseen scenes (K-fold 2) fell from 0.87 / 0.74 (indoor /
//   outdoor, decaying) to 0.69 / 0.73, and in K-fold 1 from 0.84 / 0.81 to 0.71 / 0.80: textons
//   that settle on their clusters' means separate obstacle from ground worse here, so decaying
//   stays the default.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "landsight/image.h"
#include "landsight/texton.h"

namespace landsight {

enum class LearningRateSchedule { constant, decaying, running_mean };
std::string_view learning_rate_schedule_name(LearningRateSchedule schedule);
// "constant" | "decaying" | "running_mean"
LearningRateSchedule parse_learning_rate_schedule(std::string_view name);

enum class DictionaryInit { first_distinct, random_patches };
std::string_view dictionary_init_name(DictionaryInit init);
DictionaryInit parse_dictionary_init(std::string_view name);  // "first_distinct" | "random_patches"

struct DictionaryLearningParams {
  PixelFormat format = PixelFormat::bgr;  // of the training images (channels must match)
  int textons = 30;                       // >= 1
  int patch_size = 6;                     // px, >= 1
  int patches_per_image = 50;             // training patches drawn per image, >= 1
  std::int64_t patch_budget = 200000;     // patches after which learning stops, >= textons
  LearningRateSchedule schedule = LearningRateSchedule::decaying;
  double alpha = 0.5;                     // the constant rate, or alpha_0 of the decaying one; (0, 1]
  double half_life = 10000.0;             // decaying: updates after which alpha halves, > 0
  DictionaryInit init = DictionaryInit::first_distinct;
  std::uint64_t seed = 1;
  // Throws Error naming the field unless every value is in its range.
  void validate() const;
};

class DictionaryLearner {
 public:
  explicit DictionaryLearner(const DictionaryLearningParams& params);  // validates

  // Learns from one image (params.format's channel count; any stride; the patch must fit).
  // Does nothing once the budget is spent. Throws Error for a wrong channel count or size.
  void add_image(const ImageView& image);
  // Learns from the patches at `positions` of `image`, in order (e.g. patches collected from
  // many frames into one atlas image, where random positions would straddle two patches). With
  // random_patches init, the first `textons` positions initialise the dictionary. Does nothing
  // once the budget is spent. Throws Error for a wrong channel count or a patch outside.
  void add_patches(const ImageView& image, std::span<const PatchPosition> positions);

  bool done() const { return used_ >= params_.patch_budget; }
  std::int64_t patches_used() const { return used_; }  // init patches included
  bool initialised() const { return chosen_ == params_.textons; }

  // The learned dictionary, values rounded to integers (see above). Throws Error if fewer than
  // `textons` distinct patches have been seen yet (first_distinct init).
  TextonDictionary dictionary() const;
  // The unrounded values (texton-major), for inspection.
  const std::vector<double>& values() const { return values_; }

 private:
  void take_patch(const ImageView& image, int x, int y);
  void update(const double* patch);

  DictionaryLearningParams params_;
  std::size_t length_ = 0;
  std::vector<double> values_;  // textons x length, texton-major
  std::vector<double> patch_;
  std::vector<PatchPosition> positions_;
  int chosen_ = 0;         // textons initialised so far
  std::int64_t used_ = 0;  // patches used (init + updates)
  std::int64_t updates_ = 0;
  std::vector<std::int64_t> wins_;  // updates per texton (running_mean)
  std::uint64_t rng_state_ = 0;  // seeds of the per-image position draws
};

// Learns from `images` in order, once through (stopping at the budget); convenience for
// DictionaryLearner.
TextonDictionary learn_dictionary(std::span<const ImageView> images,
                                  const DictionaryLearningParams& params);

// Quantisation error: the mean, over `patches_per_image` uniformly drawn patches of each image
// (seed as draw_patch_positions, image i uses seed + i), of the squared Euclidean distance of the
// patch to its nearest texton (in grey levels squared, per patch, computed in double).
double quantisation_error(const TextonDictionary& dictionary, std::span<const ImageView> images,
                          int patches_per_image, std::uint64_t seed);

}  // namespace landsight
