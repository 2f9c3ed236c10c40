// Separable resampling with per-axis tap tables (see resample.h).
#include "landsight/resample.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "landsight/error.h"

namespace landsight {

// The taps mapping `in` source samples onto `out` output samples along one axis.
Resampler::Taps Resampler::axis_taps(int in, int out) {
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

Shape scaled_shape(Shape shape, double scale) {
  require(std::isfinite(scale) && scale > 0, "resample: the scale must be finite and > 0");
  return {std::max(1, static_cast<int>(std::lround(shape.width * scale))),
          std::max(1, static_cast<int>(std::lround(shape.height * scale)))};
}

void Resampler::run(const ImageView& source, Shape size, Image& out) {
  require(source.width >= 1 && source.height >= 1 && source.data != nullptr,
          "resample: the source image is empty");
  require(size.width >= 1 && size.height >= 1, [&] {
    return "resample: the target size " + std::to_string(size.width) + "x" +
           std::to_string(size.height) + " is empty";
  });
  const int c = source.channels;
  if (source.shape() != from_ || size != to_) {
    tx_ = axis_taps(source.width, size.width);
    ty_ = axis_taps(source.height, size.height);
    from_ = source.shape();
    to_ = size;
  }
  if (out.width() != size.width || out.height() != size.height || out.channels() != c) {
    out = Image(size.width, size.height, c);
  }
  // Horizontal pass into float rows of the source's height, then vertical into the output.
  const std::size_t row = static_cast<std::size_t>(size.width) * c;
  mid_.resize(static_cast<std::size_t>(source.height) * row);
  acc_.resize(row);
  for (int y = 0; y < source.height; ++y) {
    const std::uint8_t* in = source.row(y);
    float* m = mid_.data() + static_cast<std::size_t>(y) * row;
    for (int x = 0; x < size.width; ++x) {
      for (int ch = 0; ch < c; ++ch) {
        float acc = 0.0f;
        for (int k = tx_.first[x]; k < tx_.first[x + 1]; ++k)
          acc += tx_.weight[k] * in[tx_.index[k] * c + ch];
        m[x * c + ch] = acc;
      }
    }
  }
  for (int y = 0; y < size.height; ++y) {
    std::fill(acc_.begin(), acc_.end(), 0.0f);
    for (int k = ty_.first[y]; k < ty_.first[y + 1]; ++k) {
      const float w = ty_.weight[k];
      const float* m = mid_.data() + static_cast<std::size_t>(ty_.index[k]) * row;
      for (std::size_t i = 0; i < row; ++i) acc_[i] += w * m[i];
    }
    std::uint8_t* o = out.row(y);
    for (std::size_t i = 0; i < row; ++i)
      o[i] = static_cast<std::uint8_t>(std::clamp(std::lround(acc_[i]), 0L, 255L));
  }
}

Image resample_image(const ImageView& source, Shape size) {
  Resampler resampler;
  Image out;
  resampler.run(source, size, out);
  return out;
}

}  // namespace landsight
