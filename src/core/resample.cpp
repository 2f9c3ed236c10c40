// Separable resampling with per-axis tap tables (see resample.h).
#include "core/resample.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "landsight/error.h"

namespace landsight {
namespace {

struct Taps {
  std::vector<int> first;      // per output index: the first tap's offset into index/weight
  std::vector<int> index;      // source indices
  std::vector<float> weight;   // their weights (sum 1 per output index)
};

// The taps mapping `in` source samples onto `out` output samples along one axis.
Taps axis_taps(int in, int out) {
  Taps t;
  t.first.reserve(static_cast<std::size_t>(out) + 1);
  const double scale = static_cast<double>(out) / in;
  for (int o = 0; o < out; ++o) {
    t.first.push_back(static_cast<int>(t.index.size()));
    if (scale >= 1.0) {
      // Linear between the two nearest source centres.
      const double x = std::clamp((o + 0.5) / scale - 0.5, 0.0, static_cast<double>(in - 1));
      const int x0 = static_cast<int>(std::floor(x));
      const int x1 = std::min(x0 + 1, in - 1);
      const double f = x - x0;
      t.index.push_back(x0);
      t.weight.push_back(static_cast<float>(1.0 - f));
      if (x1 != x0 && f > 0) {
        t.index.push_back(x1);
        t.weight.push_back(static_cast<float>(f));
      }
    } else {
      // The source interval [o / s, (o + 1) / s), each pixel weighted by its overlap.
      const double lo = o / scale, hi = (o + 1) / scale;
      const int i0 = static_cast<int>(std::floor(lo));
      const int i1 = std::min(in - 1, static_cast<int>(std::ceil(hi)) - 1);
      const double width = hi - lo;
      for (int i = i0; i <= i1; ++i) {
        const double overlap = std::min<double>(hi, i + 1) - std::max<double>(lo, i);
        if (overlap <= 0) continue;
        t.index.push_back(i);
        t.weight.push_back(static_cast<float>(overlap / width));
      }
    }
  }
  t.first.push_back(static_cast<int>(t.index.size()));
  return t;
}

}  // namespace

Shape scaled_shape(Shape shape, double scale) {
  require(std::isfinite(scale) && scale > 0, "resample: the scale must be finite and > 0");
  return {std::max(1, static_cast<int>(std::lround(shape.width * scale))),
          std::max(1, static_cast<int>(std::lround(shape.height * scale)))};
}

Image resample_image(const ImageView& source, Shape size) {
  require(source.width >= 1 && source.height >= 1 && source.data != nullptr,
          "resample: the source image is empty");
  require(size.width >= 1 && size.height >= 1, [&] {
    return "resample: the target size " + std::to_string(size.width) + "x" +
           std::to_string(size.height) + " is empty";
  });
  const int c = source.channels;
  const Taps tx = axis_taps(source.width, size.width);
  const Taps ty = axis_taps(source.height, size.height);
  // Horizontal pass into float rows of the source's height, then vertical into the output.
  std::vector<float> mid(static_cast<std::size_t>(source.height) * size.width * c);
  for (int y = 0; y < source.height; ++y) {
    const std::uint8_t* in = source.row(y);
    float* m = mid.data() + static_cast<std::size_t>(y) * size.width * c;
    for (int x = 0; x < size.width; ++x) {
      for (int ch = 0; ch < c; ++ch) {
        float acc = 0.0f;
        for (int k = tx.first[x]; k < tx.first[x + 1]; ++k)
          acc += tx.weight[k] * in[tx.index[k] * c + ch];
        m[x * c + ch] = acc;
      }
    }
  }
  Image out(size.width, size.height, c);
  const std::size_t row = static_cast<std::size_t>(size.width) * c;
  std::vector<float> acc(row);
  for (int y = 0; y < size.height; ++y) {
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (int k = ty.first[y]; k < ty.first[y + 1]; ++k) {
      const float w = ty.weight[k];
      const float* m = mid.data() + static_cast<std::size_t>(ty.index[k]) * row;
      for (std::size_t i = 0; i < row; ++i) acc[i] += w * m[i];
    }
    std::uint8_t* o = out.row(y);
    for (std::size_t i = 0; i < row; ++i)
      o[i] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[i]), 0L, 255L));
  }
  return out;
}

}  // namespace landsight
