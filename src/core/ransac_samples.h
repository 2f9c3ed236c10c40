// Minimal samples for the RANSAC flow-field fit (fit.h), drawn on the host.
//
// Every fit backend calls this one function, so all of them score exactly the same hypotheses
// for a given (seed, point count) and their inlier sets can be compared one to one.
#pragma once

#include <cstdint>
#include <span>

#include "landsight/fit.h"

namespace landsight {

// The most terms a flow model has (quadratic: [1, x, y, x^2, xy]).
inline constexpr int kMaxFitTerms = 5;

// Terms per flow component, which is also the minimal sample size.
constexpr int fit_terms(FlowModel model) { return model == FlowModel::quadratic ? 5 : 3; }

// Fills samples[h * sample_size + j] (h < hypotheses, j < sample_size) with point indices in
// [0, points), distinct within each sample. The draw is fixed so that other backends (and
// other languages) can reproduce it: one Rng(seed) for the whole set; hypothesis by
// hypothesis, slot by slot, index = rng.below(points), redrawn while it equals an index
// already in the same sample. The same sample is used for the u and the v component.
// Throws Error unless 1 <= sample_size <= points, hypotheses >= 0 and samples is large enough.
void draw_ransac_samples(std::uint64_t seed, int points, int sample_size, int hypotheses,
                         std::span<std::int32_t> samples);

}  // namespace landsight
