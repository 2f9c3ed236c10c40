// Procedural textures: one generator per family, in integer arithmetic only.
//
// Why integers: the same (family, seed, size) must give the same bytes on every compiler and
// board (x86 and ARM, with or without FMA contraction), so nothing here uses floating point
// except std::sqrt of an integer (correctly rounded by IEEE 754, then truncated). Randomness is
// the project's SplitMix64 (landsight::Rng): sequential draws for scattered shapes (strands,
// leaves, scratches) and the SplitMix64 mix of (seed, x, y) as a lattice hash for noise.
//
// Building blocks, all periodic over the square tile so textures tile seamlessly:
//  - ValueNoise: smoothstep-interpolated lattice noise, nx x ny cells over the tile (anisotropic
//    cells give streaks: brushed metal, wood fibres, slate strata); Fbm sums octaves of it.
//  - Worley: one jittered feature point per cell, distances to the nearest two (pebbles, cells,
//    cracks, crystals, granules, bark plates), searched over 5x5 cells with wrap.
//  - Canvas: an int RGB buffer indexed with wrap, so strokes and shapes cross the border.
// Each family puts structure at the scale of 1-10 texels (FAST corners at 1 texel per pixel)
// and has its own colours and geometry, so families differ in texton statistics.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/rng.h"
#include "landsight/error.h"
#include "synth/texture.h"

namespace landsight::synth {
namespace {

using i64 = std::int64_t;
using u64 = std::uint64_t;

// ---------------------------------------------------------------------------------------------
// Integer helpers

inline int wrap(i64 a, int n) {
  i64 r = a % n;
  return static_cast<int>(r < 0 ? r + n : r);
}

inline u64 mix(u64 key) { return Rng(key).next_u64(); }
inline u64 hash3(u64 seed, i64 x, i64 y) {
  return mix(seed + static_cast<u64>(x) * 0xD6E8FEB86659FD93ull +
             static_cast<u64>(y) * 0xA0761D6478BD642Full);
}
// Uniform integer in [-amp, amp] from a hash.
inline int spread(u64 h, int amp) {
  return static_cast<int>(h % static_cast<u64>(2 * amp + 1)) - amp;
}
// Uniform integer in [lo, hi] from a hash.
inline int in_range(u64 h, int lo, int hi) {
  return lo + static_cast<int>(h % static_cast<u64>(hi - lo + 1));
}

inline i64 isqrt(i64 v) {
  if (v <= 0) return 0;
  i64 r = static_cast<i64>(std::sqrt(static_cast<double>(v)));
  while (r * r > v) --r;
  while ((r + 1) * (r + 1) <= v) ++r;
  return r;
}

struct Rgb {
  int r = 0, g = 0, b = 0;
};
inline Rgb operator+(Rgb c, int d) { return {c.r + d, c.g + d, c.b + d}; }
inline Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
// c * f / 256
inline Rgb scale(Rgb c, int f) { return {c.r * f / 256, c.g * f / 256, c.b * f / 256}; }
// a + (b - a) * t / 256
inline Rgb lerp(Rgb a, Rgb b, int t) {
  return {a.r + (b.r - a.r) * t / 256, a.g + (b.g - a.g) * t / 256, a.b + (b.b - a.b) * t / 256};
}

class Canvas {
 public:
  explicit Canvas(int size) : n_(size), px_(static_cast<std::size_t>(size) * size) {}
  int size() const { return n_; }
  Rgb& at(i64 x, i64 y) {
    return px_[static_cast<std::size_t>(wrap(y, n_)) * n_ + static_cast<std::size_t>(wrap(x, n_))];
  }
  template <typename F>
  void fill(F&& f) {
    for (int y = 0; y < n_; ++y)
      for (int x = 0; x < n_; ++x) px_[static_cast<std::size_t>(y) * n_ + x] = f(x, y);
  }
  Image to_image() const {
    Image out(n_, n_, 3);
    auto c8 = [](int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); };
    for (int y = 0; y < n_; ++y) {
      std::uint8_t* row = out.row(y);
      for (int x = 0; x < n_; ++x) {
        const Rgb& c = px_[static_cast<std::size_t>(y) * n_ + x];
        row[3 * x + 0] = c8(c.b);
        row[3 * x + 1] = c8(c.g);
        row[3 * x + 2] = c8(c.r);
      }
    }
    return out;
  }

 private:
  int n_;
  std::vector<Rgb> px_;
};

// Periodic value noise in [0, 65535]: nx x ny lattice cells over a size x size tile.
class ValueNoise {
 public:
  ValueNoise(u64 seed, int size, int nx, int ny)
      : size_(size), nx_(std::clamp(nx, 1, size)), ny_(std::clamp(ny, 1, size)),
        lattice_(static_cast<std::size_t>(nx_) * ny_) {
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i)
        lattice_[static_cast<std::size_t>(j) * nx_ + i] = static_cast<int>(hash3(seed, i, j) >> 48);
  }
  // At (x, y) in 1/256 texel.
  int at256(i64 x, i64 y) const {
    const i64 period = static_cast<i64>(size_) * 256;
    x %= period;
    if (x < 0) x += period;
    y %= period;
    if (y < 0) y += period;
    const i64 fx = x * nx_ * 256 / size_;  // cell units, 16-bit fraction
    const i64 fy = y * ny_ * 256 / size_;
    const int ix = static_cast<int>(fx >> 16), iy = static_cast<int>(fy >> 16);
    const int ix1 = ix + 1 == nx_ ? 0 : ix + 1, iy1 = iy + 1 == ny_ ? 0 : iy + 1;
    const i64 sx = smooth(fx & 0xffff), sy = smooth(fy & 0xffff);
    const i64 v00 = lattice_[static_cast<std::size_t>(iy) * nx_ + ix];
    const i64 v10 = lattice_[static_cast<std::size_t>(iy) * nx_ + ix1];
    const i64 v01 = lattice_[static_cast<std::size_t>(iy1) * nx_ + ix];
    const i64 v11 = lattice_[static_cast<std::size_t>(iy1) * nx_ + ix1];
    const i64 a = v00 + (((v10 - v00) * sx) >> 16);
    const i64 b = v01 + (((v11 - v01) * sx) >> 16);
    return static_cast<int>(a + (((b - a) * sy) >> 16));
  }
  int at(int x, int y) const { return at256(static_cast<i64>(x) * 256, static_cast<i64>(y) * 256); }

 private:
  static i64 smooth(i64 t) { return (t * t * (3 * 65536 - 2 * t)) >> 32; }  // 3t^2 - 2t^3
  int size_, nx_, ny_;
  std::vector<int> lattice_;
};

// Octaves of ValueNoise (cells doubling, weights halving), in [0, 65535].
class Fbm {
 public:
  Fbm(u64 seed, int size, int nx, int ny, int octaves) {
    Rng rng(seed);
    int weight = 256;
    for (int o = 0; o < octaves; ++o) {
      octaves_.emplace_back(rng.next_u64(), size, nx << o, ny << o);
      weights_.push_back(weight);
      total_ += weight;
      weight = std::max(1, weight / 2);
    }
  }
  int at256(i64 x, i64 y) const {
    i64 sum = 0;
    for (std::size_t o = 0; o < octaves_.size(); ++o) sum += octaves_[o].at256(x, y) * weights_[o];
    return static_cast<int>(sum / total_);
  }
  int at(int x, int y) const { return at256(static_cast<i64>(x) * 256, static_cast<i64>(y) * 256); }
  // Centred: [-32768, 32767] scaled to [-amp, amp].
  int centred(int x, int y, int amp) const { return (at(x, y) - 32768) * amp / 32768; }

 private:
  std::vector<ValueNoise> octaves_;
  std::vector<int> weights_;
  i64 total_ = 0;
};

// Periodic cellular noise: one feature point per cell of an nx x ny grid over the tile.
class Worley {
 public:
  struct Hit {
    int id = 0;          // cell of the nearest point (j * nx + i)
    i64 d1 = 0, d2 = 0;  // distances to the nearest and second nearest point, 1/16 texel
    int dx = 0, dy = 0;  // texel centre minus the nearest point, 1/16 texel
  };
  // y_weight: the metric's scale of vertical distances, 256 = 1 (64 with 4x taller cells makes
  // the cells elongated plates instead of an irregular mesh).
  Worley(u64 seed, int size, int nx, int ny, int y_weight = 256)
      : size_(size), nx_(std::clamp(nx, 1, size)), ny_(std::clamp(ny, 1, size)),
        y_weight_(y_weight) {
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const i64 x0 = static_cast<i64>(i) * size * 16 / nx_, x1 = static_cast<i64>(i + 1) * size * 16 / nx_;
        const i64 y0 = static_cast<i64>(j) * size * 16 / ny_, y1 = static_cast<i64>(j + 1) * size * 16 / ny_;
        const u64 h = hash3(seed, i, j);
        px_.push_back(x0 + static_cast<i64>((h & 0xffffffff) % static_cast<u64>(x1 - x0)));
        py_.push_back(y0 + static_cast<i64>((h >> 32) % static_cast<u64>(y1 - y0)));
      }
    }
  }
  Hit at(int x, int y) const {
    const i64 sx = static_cast<i64>(x) * 16 + 8, sy = static_cast<i64>(y) * 16 + 8;
    const int ci = static_cast<int>(static_cast<i64>(x) * nx_ / size_);
    const int cj = static_cast<int>(static_cast<i64>(y) * ny_ / size_);
    const i64 period = static_cast<i64>(size_) * 16;
    i64 best1 = INT64_MAX, best2 = INT64_MAX;
    Hit hit;
    for (int dj = -2; dj <= 2; ++dj) {
      const int j = cj + dj;
      const int wj = wrap(j, ny_);
      const i64 oy = j < 0 ? -period : (j >= ny_ ? period : 0);
      for (int di = -2; di <= 2; ++di) {
        const int i = ci + di;
        const int wi = wrap(i, nx_);
        const i64 ox = i < 0 ? -period : (i >= nx_ ? period : 0);
        const std::size_t k = static_cast<std::size_t>(wj) * nx_ + wi;
        const i64 ddx = sx - (px_[k] + ox), ddy = (sy - (py_[k] + oy)) * y_weight_ / 256;
        const i64 d = ddx * ddx + ddy * ddy;
        if (d < best1) {
          best2 = best1;
          best1 = d;
          hit.id = static_cast<int>(k);
          hit.dx = static_cast<int>(ddx);
          hit.dy = static_cast<int>(ddy);
        } else if (d < best2) {
          best2 = d;
        }
      }
    }
    hit.d1 = isqrt(best1);
    hit.d2 = isqrt(best2);
    return hit;
  }

 private:
  int size_, nx_, ny_, y_weight_;
  std::vector<i64> px_, py_;
};

// A random direction, 256 = one texel.
void random_direction(Rng& rng, int& ux, int& uy) {
  for (;;) {
    const int dx = static_cast<int>(rng.below(513)) - 256;
    const int dy = static_cast<int>(rng.below(513)) - 256;
    const i64 r2 = static_cast<i64>(dx) * dx + static_cast<i64>(dy) * dy;
    if (r2 < 64 * 64 || r2 > 256 * 256) continue;
    const i64 r = isqrt(r2);
    ux = static_cast<int>(dx * 256 / r);
    uy = static_cast<int>(dy * 256 / r);
    return;
  }
}

// A one-texel line of `length` steps from (x, y) (1/256 texel) along (ux, uy) (256 = 1 texel),
// plot(canvas_texel, step) per step.
template <typename Plot>
void stroke(Canvas& c, i64 x, i64 y, int ux, int uy, int length, Plot&& plot) {
  for (int s = 0; s < length; ++s) {
    plot(c.at(x >> 8, y >> 8), s);
    x += ux;
    y += uy;
  }
}

// Linear cell coordinate: maps texel x in [0, size) onto [0, cells * unit) so that patterns with
// a period of `unit` texels tile over the tile even when size is not a multiple.
inline int cell_coord(int x, int size, int cells, int unit) {
  return static_cast<int>(static_cast<i64>(x) * cells * unit / size);
}

// ---------------------------------------------------------------------------------------------
// Families

Image grass(int n, u64 seed) {
  Rng rng(seed);
  Fbm patches(rng.next_u64(), n, 4, 4, 3);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int p = patches.at(x, y) / 256;
    return lerp({22, 45, 15}, {50, 80, 25}, p) + spread(hash3(sp, x, y), 8);
  });
  const int strands = n * n / 5;
  for (int k = 0; k < strands; ++k) {
    const i64 x = rng.below(static_cast<std::uint32_t>(n) * 256);
    const i64 y = rng.below(static_cast<std::uint32_t>(n) * 256);
    int ux = static_cast<int>(rng.below(201)) - 100, uy = -256;
    const i64 r = isqrt(static_cast<i64>(ux) * ux + static_cast<i64>(uy) * uy);
    ux = static_cast<int>(ux * 256 / r);
    uy = static_cast<int>(uy * 256 / r);
    const int length = 4 + static_cast<int>(rng.below(11));
    Rgb col;
    col.g = 80 + static_cast<int>(rng.below(120));
    if (rng.below(100) < 12) {  // dry strand
      col.r = col.g * (80 + static_cast<int>(rng.below(20))) / 100;
      col.b = col.g * 30 / 100;
    } else {
      col.r = col.g * (25 + static_cast<int>(rng.below(45))) / 100;
      col.b = col.g * (12 + static_cast<int>(rng.below(25))) / 100;
    }
    stroke(c, x, y, ux, uy, length, [&](Rgb& t, int s) {
      t = scale(col, 150 + 130 * s / length);  // darker at the root, lit at the tip
    });
  }
  return c.to_image();
}

Image gravel(int n, u64 seed) {
  Rng rng(seed);
  const int cells = std::max(2, n / 6);
  Worley w(rng.next_u64(), n, cells, cells);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  const int radius16 = n * 16 / cells / 2;  // typical pebble radius, 1/16 texel
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = w.at(x, y);
    const i64 edge = h.d2 - h.d1;  // twice the distance to the cell border
    if (edge < 18) return Rgb{38, 34, 30} + spread(hash3(sp, x, y), 8);
    const u64 t = hash3(tone, h.id, 0);
    const int g0 = in_range(t, 75, 195), warm = in_range(t >> 20, -5, 30);
    Rgb col{g0 + warm, g0 + warm / 3, g0 - warm};
    // Lit from the top left: brighter where the texel lies up-left of the pebble's centre.
    int shade = 256 - (h.dx + h.dy) * 60 / std::max(1, radius16);
    shade = std::clamp(shade, 150, 330);
    if (edge < 48) shade = shade * (176 + static_cast<int>(edge) * 80 / 48) / 256;
    return scale(col, shade) + spread(hash3(sp, x, y), 10);
  });
  return c.to_image();
}

Image brick(int n, u64 seed) {
  Rng rng(seed);
  const int rows = std::max(2, (n / 16) & ~1);  // even: the half-brick offset tiles
  const int cols = std::max(1, n / 40);
  Fbm mottle(rng.next_u64(), n, 8, 8, 3);
  const u64 tone = rng.next_u64(), sp = rng.next_u64(), jag = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int row = static_cast<int>(static_cast<i64>(y) * rows / n);
    const int ty = static_cast<int>(static_cast<i64>(y) * rows % n);  // in 1/rows texel
    const int xs = wrap(x + ((row & 1) ? n / (2 * cols) : 0), n);
    const int bx = static_cast<int>(static_cast<i64>(xs) * cols / n);
    const int tx = static_cast<int>(static_cast<i64>(xs) * cols % n);
    const int extra = (hash3(jag, x, y) % 5 == 0) ? 1 : 0;  // chipped edges
    if (ty < (2 + extra) * rows || tx < (2 + extra) * cols) {
      return Rgb{178, 172, 160} + spread(hash3(sp, x, y), 18);
    }
    const u64 t = hash3(tone, row, bx);
    Rgb col{in_range(t, 135, 185), in_range(t >> 16, 52, 82), in_range(t >> 32, 38, 62)};
    if ((t >> 48) % 8 == 0) col = scale(col, 180);  // burnt brick
    int d = mottle.centred(x, y, 22) + spread(hash3(sp, x, y), 14);
    if (hash3(sp ^ 1, x, y) % 50 == 0) d -= 45;  // pits
    return col + d;
  });
  return c.to_image();
}

struct WoodStyle {
  Rgb light, dark;
  int ring_texels;  // ring spacing
  int warp;         // ring distortion, in 1/256 ring
  int knots;
};

Image wood_like(int n, u64 seed, const WoodStyle& s) {
  Rng rng(seed);
  const int rings = std::max(1, n / s.ring_texels);
  Fbm warp(rng.next_u64(), n, 2, 3, 3);
  ValueNoise fibre(rng.next_u64(), n, std::max(1, n / 32), n);
  const u64 pore = rng.next_u64(), sp = rng.next_u64();
  struct Knot {
    int x, y, r;
  };
  std::vector<Knot> knots;
  for (int k = 0; k < s.knots; ++k) {
    knots.push_back({static_cast<int>(rng.below(static_cast<std::uint32_t>(n))),
                     static_cast<int>(rng.below(static_cast<std::uint32_t>(n))),
                     3 + static_cast<int>(rng.below(static_cast<std::uint32_t>(std::max(1, n / 40))))});
  }
  Canvas c(n);
  c.fill([&](int x, int y) {
    i64 ring = static_cast<i64>(y) * rings * 256 / n +
               static_cast<i64>(warp.at(x, y) - 32768) * s.warp / 32768;
    bool in_knot = false;
    for (const Knot& k : knots) {
      int dx = wrap(x - k.x + n / 2, n) - n / 2, dy = wrap(y - k.y + n / 2, n) - n / 2;
      const i64 d2 = static_cast<i64>(dx) * dx + static_cast<i64>(dy) * dy;
      const i64 r2 = static_cast<i64>(k.r) * k.r;
      ring += 768 * r2 * 4 / (r2 * 4 + d2);  // rings bend around the knot
      if (d2 * 9 < r2) in_knot = true;
    }
    const int t = static_cast<int>(ring & 255);
    const int m = t < 170 ? t * 60 / 170 : 256 - (t - 170) * 136 / 86;  // early/late wood
    Rgb col = lerp(s.light, s.dark, m);
    if (in_knot) col = scale(s.dark, 170);
    int d = (fibre.at(x, y) - 32768) * 18 / 32768 + spread(hash3(sp, x, y), 6);
    const int dash = (x + static_cast<int>(hash3(pore, y, 7) % 3)) / 3;
    if (hash3(pore, dash, y) % 23 == 0) d -= 40;  // pores: short dark dashes along the grain
    return col + d;
  });
  return c.to_image();
}

Image wood(int n, u64 seed) { return wood_like(n, seed, {{192, 142, 92}, {128, 84, 50}, 12, 900, 0}); }
Image walnut(int n, u64 seed) { return wood_like(n, seed, {{125, 84, 58}, {58, 37, 24}, 6, 500, 0}); }
Image pine(int n, u64 seed) {
  return wood_like(n, seed, {{228, 194, 142}, {182, 126, 72}, 24, 1200, std::max(1, n / 128)});
}

Image parquet(int n, u64 seed) {
  Rng rng(seed);
  const int nb = std::max(2, (n / 32) & ~1);  // blocks per side, even (checker alternation)
  const int planks = 4;
  Fbm warp(rng.next_u64(), n, 4, 4, 3);
  ValueNoise fibre(rng.next_u64(), n, n / 8, n / 8);
  const u64 tone = rng.next_u64(), sp = rng.next_u64(), pore = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int bx = static_cast<int>(static_cast<i64>(x) * nb / n);
    const int by = static_cast<int>(static_cast<i64>(y) * nb / n);
    const int lx = static_cast<int>(static_cast<i64>(x) * nb % n);  // in 1/nb texel
    const int ly = static_cast<int>(static_cast<i64>(y) * nb % n);
    const bool horizontal = ((bx + by) & 1) == 0;
    const int along = horizontal ? lx : ly;
    const int across = horizontal ? ly : lx;
    const int p = across * planks / n;
    const int across_in = across * planks % n;  // in 1/(nb * planks) texel
    if (across_in < nb * planks || along < nb) return Rgb{45, 30, 20} + spread(hash3(sp, x, y), 6);
    const u64 t = hash3(tone, bx * 16 + p, by);
    const Rgb light{in_range(t, 175, 205), in_range(t >> 16, 125, 150), in_range(t >> 32, 78, 98)};
    const Rgb dark = scale(light, 170);
    // Grain along the plank: stripes across it, distorted.
    const int a = horizontal ? y : x, b = horizontal ? x : y;
    const i64 ring = static_cast<i64>(a) * 256 / 4 + static_cast<i64>(t >> 40) % 256 +
                     static_cast<i64>(warp.at(x, y) - 32768) * 600 / 32768;
    const int tt = static_cast<int>(ring & 255);
    const int m = tt < 160 ? tt * 50 / 160 : 256 - (tt - 160) * 150 / 96;
    int d = (fibre.at(x, y) - 32768) * 10 / 32768 + spread(hash3(sp, x, y), 6);
    if (hash3(pore, b / 3, a) % 19 == 0) d -= 35;
    return lerp(light, dark, m) + d;
  });
  return c.to_image();
}

Image stone(int n, u64 seed) {
  Rng rng(seed);
  const int cells = std::max(2, n / 20);
  Worley w(rng.next_u64(), n, cells, cells);
  Fbm mottle(rng.next_u64(), n, 8, 8, 3);
  Fbm jag(rng.next_u64(), n, std::max(2, n / 16), std::max(2, n / 16), 2);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = w.at(x, y);
    const i64 edge = h.d2 - h.d1 + jag.centred(x, y, 16);
    if (edge < 36) return Rgb{52, 48, 44} + spread(hash3(sp, x, y), 10);
    const u64 t = hash3(tone, h.id, 1);
    const int g0 = in_range(t, 95, 175), warm = in_range(t >> 20, -4, 18);
    Rgb col{g0 + warm, g0 + warm / 2, g0 - warm / 2};
    if (edge < 96) col = scale(col, 190 + static_cast<int>(edge - 36) * 66 / 60);
    return col + (mottle.centred(x, y, 20) + spread(hash3(sp, x, y), 14));
  });
  return c.to_image();
}

Image rock(int n, u64 seed) {
  Rng rng(seed);
  Fbm base(rng.next_u64(), n, 4, 4, 6);
  Fbm ridges(rng.next_u64(), n, std::max(2, n / 42), std::max(2, n / 42), 4);
  ValueNoise grain(rng.next_u64(), n, n / 2, n / 2);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int v = 60 + base.at(x, y) * 140 / 65536;
    Rgb col{v * 106 / 100, v, v * 90 / 100};
    int d = (grain.at(x, y) - 32768) * 28 / 32768 + spread(hash3(sp, x, y), 10);
    const int r = std::abs(ridges.at(x, y) - 32768);
    if (r < 1400) col = scale(col, 110 + r * 100 / 1400);  // crevices
    return col + d;
  });
  return c.to_image();
}

Image soil(int n, u64 seed) {  // bare soil, clods and small stones
  Rng rng(seed);
  Fbm soil(rng.next_u64(), n, 8, 8, 4);
  Worley clods(rng.next_u64(), n, n / 4, n / 4);
  const u64 sp = rng.next_u64(), tone = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = clods.at(x, y);
    const int f = 180 + soil.at(x, y) * 130 / 65536 + spread(hash3(tone, h.id, 2), 22);
    Rgb col = scale({112, 82, 56}, f);
    if (h.d2 - h.d1 < 10) col = scale(col, 170);
    return col + spread(hash3(sp, x, y), 12);
  });
  // Small stones, with a shadow on their lower right.
  const int stones = n * n / 45;
  for (int k = 0; k < stones; ++k) {
    const int cx = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    const int cy = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    const int r = 1 + static_cast<int>(rng.below(3));
    const int g0 = 105 + static_cast<int>(rng.below(90));
    const Rgb col{g0 + 8, g0 + 2, g0 - 8};
    for (int dy = -r - 1; dy <= r + 1; ++dy) {
      for (int dx = -r - 1; dx <= r + 1; ++dx) {
        const int d2 = dx * dx + dy * dy;
        if (d2 <= r * r) {
          c.at(cx + dx, cy + dy) = scale(col, 256 - (dx + dy) * 20 / r);
        } else if (d2 <= (r + 1) * (r + 1) && dx + dy > 0) {
          c.at(cx + dx, cy + dy) = scale(c.at(cx + dx, cy + dy), 150);
        }
      }
    }
  }
  return c.to_image();
}

Image granite(int n, u64 seed) {
  Rng rng(seed);
  Worley crystals(rng.next_u64(), n, n / 3, n / 3);
  Fbm cloud(rng.next_u64(), n, 4, 4, 3);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = crystals.at(x, y);
    const u64 t = hash3(tone, h.id, 3);
    const int kind = static_cast<int>(t % 100);
    const int v = spread(t >> 8, 14);
    Rgb col;
    if (kind < 42) col = Rgb{158, 156, 154} + v;        // grey feldspar
    else if (kind < 68) col = Rgb{205, 152, 140} + v;   // pink feldspar
    else if (kind < 84) col = Rgb{226, 223, 216} + v;   // quartz
    else col = Rgb{42, 40, 44} + v;                     // mica
    return col + (cloud.centred(x, y, 10) + spread(hash3(sp, x, y), 7));
  });
  return c.to_image();
}

Image slate(int n, u64 seed) {
  Rng rng(seed);
  const int layers = std::max(2, n / 10);
  Fbm warp(rng.next_u64(), n, 3, 2, 3);
  ValueNoise streak(rng.next_u64(), n, std::max(1, n / 16), n / 2);
  Worley chips(rng.next_u64(), n, n / 12, n / 12);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const i64 l = static_cast<i64>(y) * layers * 256 / n +
                  static_cast<i64>(warp.at(x, y) - 32768) * 700 / 32768;
    const i64 id = ((l >> 8) % layers + layers) % layers;
    const auto h = chips.at(x, y);
    Rgb col = Rgb{72, 80, 88} + spread(hash3(tone, id, h.id % 3), 18);
    int d = (streak.at(x, y) - 32768) * 14 / 32768 + spread(hash3(sp, x, y), 9);
    if ((l & 255) < 22) d -= 32;        // step between layers
    if (h.d2 - h.d1 < 10) d += 22;      // flaked edges
    return col + d;
  });
  return c.to_image();
}

Image ground(int n, u64 seed) {  // dry earth cracked into plates
  Rng rng(seed);
  const int cells = std::max(2, n / 24);
  Worley plates(rng.next_u64(), n, cells, cells);
  Fbm jag(rng.next_u64(), n, std::max(2, n / 16), std::max(2, n / 16), 2);
  Fbm cloud(rng.next_u64(), n, 6, 6, 3);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = plates.at(x, y);
    const i64 edge = h.d2 - h.d1 + jag.centred(x, y, 14);
    if (edge < 22) return Rgb{48, 40, 32} + spread(hash3(sp, x, y), 8);
    Rgb col = Rgb{176, 156, 122} + spread(hash3(tone, h.id, 4), 16);
    int d = cloud.centred(x, y, 12) + spread(hash3(sp, x, y), 12);
    if (edge < 70) d += 18;  // curled, lighter rims
    return col + d;
  });
  return c.to_image();
}

Image marble(int n, u64 seed) {
  Rng rng(seed);
  Fbm turb(rng.next_u64(), n, std::max(2, n / 85), std::max(2, n / 85), 5);
  Fbm fine(rng.next_u64(), n, std::max(2, n / 32), std::max(2, n / 32), 4);
  const u64 sp = rng.next_u64();
  const int k = std::max(1, n / 256);  // vein sets: a vein every ~64 texels
  Canvas c(n);
  c.fill([&](int x, int y) {
    Rgb col = Rgb{232, 228, 220};
    const i64 ph = (static_cast<i64>(2 * x + y) * 256 * k * 2 / n) +
                   static_cast<i64>(turb.at(x, y) - 32768) * 1024 / 32768;
    const int tri = static_cast<int>(std::abs((ph & 511) - 256));  // 0 on a vein
    int d = spread(hash3(sp, x, y), 7);
    if (tri < 20) d -= (20 - tri) * 6;
    const i64 ph2 = (static_cast<i64>(x - 2 * y) * 256 * k * 4 / n) +
                    static_cast<i64>(turb.at(y, x) - 32768) * 1024 / 32768;
    const int tri2 = static_cast<int>(std::abs((ph2 & 511) - 256));
    if (tri2 < 10) d -= (10 - tri2) * 5;
    const int r = std::abs(fine.at(x, y) - 32768);
    if (r < 400) d -= 30 - r * 30 / 400;  // veinlets
    return Rgb{col.r + d, col.g + d, col.b + d * 9 / 10};
  });
  return c.to_image();
}

Image terra(int n, u64 seed) {  // terracotta pavers in basket weave
  Rng rng(seed);
  const int nb = std::max(2, (n / 32) & ~1);  // blocks per side, even (checker alternation)
  Fbm mottle(rng.next_u64(), n, 8, 8, 3);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int bx = static_cast<int>(static_cast<i64>(x) * nb / n);
    const int by = static_cast<int>(static_cast<i64>(y) * nb / n);
    const int lx = static_cast<int>(static_cast<i64>(x) * nb % n) / nb;  // texels in the block
    const int ly = static_cast<int>(static_cast<i64>(y) * nb % n) / nb;
    const int block = n / nb, half = block / 2;
    const bool horizontal = ((bx + by) & 1) == 0;
    // Two pavers per block, side by side across the block's direction.
    const int across = horizontal ? ly : lx, along = horizontal ? lx : ly;
    const int p = across >= half ? 1 : 0;
    const int a0 = across - p * half;  // texels into the paver, across
    const int paver_w = p ? block - half : half;
    if (a0 < 2 || along < 2) return Rgb{62, 40, 28} + spread(hash3(sp, x, y), 8);  // joints
    const u64 t = hash3(tone, bx * 2 + p, by);
    Rgb col{in_range(t, 188, 220), in_range(t >> 16, 92, 118), in_range(t >> 32, 44, 62)};
    int d = mottle.centred(x, y, 16) + spread(hash3(sp, x, y), 10);
    if (a0 < 4 || along < 4) d += 16;                    // bevel lit from the top left
    if (a0 >= paver_w - 2 || along >= block - 2) d -= 24;
    if (hash3(sp ^ 7, x, y) % 60 == 0) d -= 40;           // pits
    return Rgb{col.r + d, col.g + d * 7 / 10, col.b + d / 2};
  });
  return c.to_image();
}

Image cracked(int n, u64 seed) {  // grey concrete with embossed cracks
  Rng rng(seed);
  Worley net(rng.next_u64(), n, std::max(2, n / 28), std::max(2, n / 28));
  Fbm keep(rng.next_u64(), n, std::max(2, n / 50), std::max(2, n / 50), 2);  // open cracks
  Fbm jag(rng.next_u64(), n, std::max(2, n / 11), std::max(2, n / 11), 2);  // ragged cracks
  Fbm stains(rng.next_u64(), n, 4, 4, 4);
  const u64 sp = rng.next_u64();
  auto crack = [&](int x, int y) {
    const auto h = net.at(x, y);
    const i64 edge = h.d2 - h.d1 + jag.centred(x, y, 12);
    return edge < 20 && keep.at(x, y) > 26000;
  };
  Canvas c(n);
  c.fill([&](int x, int y) {
    int d = stains.centred(x, y, 18) + spread(hash3(sp, x, y), 9);
    if (hash3(sp ^ 8, x, y) % 9 == 0) d += spread(hash3(sp ^ 9, x, y), 30);  // aggregate
    if (crack(x, y)) d -= 55;
    else if (crack(x - 1, y - 1)) d += 30;  // the lit lip of the crack
    return Rgb{122 + d, 122 + d, 120 + d};
  });
  return c.to_image();
}

Image water(int n, u64 seed) {  // a pool or pond seen from above: ripples and caustics
  Rng rng(seed);
  Fbm ripples(rng.next_u64(), n, std::max(2, n / 42), std::max(2, n / 42), 3);
  Worley caustics(rng.next_u64(), n, std::max(2, n / 10), std::max(2, n / 10));
  Fbm jag(rng.next_u64(), n, std::max(2, n / 16), std::max(2, n / 16), 2);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int slope = (ripples.at(x + 1, y) - ripples.at(x - 1, y)) +
                      (ripples.at(x, y + 1) - ripples.at(x, y - 1));
    int d = std::clamp(slope / 60, -30, 30) + spread(hash3(sp, x, y), 5);
    const auto h = caustics.at(x, y);
    const i64 edge = h.d2 - h.d1 + jag.centred(x, y, 10);
    if (edge < 24) d += static_cast<int>(24 - edge) * 3;
    if (hash3(sp ^ 10, x, y) % 400 == 0) d += 90;  // glints
    return Rgb{38 + d * 7 / 10, 96 + d, 118 + d};
  });
  return c.to_image();
}

Image asphalt(int n, u64 seed) {
  Rng rng(seed);
  Worley grains(rng.next_u64(), n, n / 2, n / 2);
  Fbm stains(rng.next_u64(), n, 4, 4, 3);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = grains.at(x, y);
    const u64 t = hash3(tone, h.id, 6);
    const int kind = static_cast<int>(t % 100);
    Rgb col{64, 64, 67};  // binder
    if (kind < 24) {      // light aggregate
      const int v = in_range(t >> 8, 105, 185);
      col = Rgb{v + 4, v, v - 4};
    } else if (kind < 34) {  // voids
      col = Rgb{30, 30, 32};
    }
    return col + (stains.centred(x, y, 10) + spread(hash3(sp, x, y), 10));
  });
  return c.to_image();
}

Image cork(int n, u64 seed) {
  Rng rng(seed);
  Worley granules(rng.next_u64(), n, n / 4, n / 4);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = granules.at(x, y);
    const u64 t = hash3(tone, h.id, 7);
    if (t % 100 < 9) return Rgb{72, 46, 30} + spread(hash3(sp, x, y), 8);  // holes
    const int f = in_range(t >> 8, 190, 300);
    Rgb col = scale({168, 118, 74}, f);
    const int shade = 256 - static_cast<int>(h.d1) * 3;  // rounded granules
    return scale(col, std::max(190, shade)) + spread(hash3(sp, x, y), 10);
  });
  return c.to_image();
}

Image fabric(int n, u64 seed) {
  Rng rng(seed);
  const int threads = std::max(2, (n / 4) & ~1);  // even: the plain weave tiles
  ValueNoise slub(rng.next_u64(), n, n / 8, n / 8);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int wx = cell_coord(x, n, threads, 4), wy = cell_coord(y, n, threads, 4);
    const int ix = wx / 4, iy = wy / 4, px = wx % 4, py = wy % 4;
    const bool warp = px < 3, weft = py < 3;
    if (!warp && !weft) return Rgb{52, 40, 26} + spread(hash3(sp, x, y), 6);
    bool on_warp = warp;
    if (warp && weft) on_warp = ((ix + iy) & 1) != 0;
    const u64 t = on_warp ? hash3(tone, ix, 100000) : hash3(tone, 100000, iy);
    Rgb col = Rgb{166, 136, 92} + spread(t, 18);
    const int across = on_warp ? px : py, along = on_warp ? py : px;
    int d = across == 1 ? 14 : -8;        // round thread
    if (along == 3 || along == 0) d -= 10;  // dips under the crossing thread
    d += (slub.at(x, y) - 32768) * 14 / 32768 + spread(hash3(sp, x, y), 8);
    return col + d;
  });
  return c.to_image();
}

Image leather(int n, u64 seed) {
  Rng rng(seed);
  Fbm tone_noise(rng.next_u64(), n, 4, 4, 3);
  Worley wrinkles(rng.next_u64(), n, n / 6, n / 6);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = wrinkles.at(x, y);
    int d = tone_noise.centred(x, y, 20) + spread(hash3(sp, x, y), 6);
    if (h.d2 - h.d1 < 14) d -= 45;
    else d += 16 - static_cast<int>(h.d1) / 3;  // convex plates
    if (hash3(sp ^ 3, x, y) % 30 == 0) d -= 25;
    return Rgb{122 + d, 76 + d * 7 / 10, 46 + d / 2};
  });
  return c.to_image();
}

Image paper(int n, u64 seed) {
  Rng rng(seed);
  Fbm crinkle(rng.next_u64(), n, std::max(2, n / 42), std::max(2, n / 42), 4);
  const u64 sp = rng.next_u64();
  auto height = [&](int x, int y) { return 65535 - 2 * std::abs(crinkle.at(x, y) - 32768); };
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int slope = (height(x + 1, y) - height(x - 1, y)) + (height(x, y + 1) - height(x, y - 1));
    const int d = std::clamp(slope / 40, -70, 40) + spread(hash3(sp, x, y), 6);
    return Rgb{228, 224, 212} + d;
  });
  const int fibres = n * n / 200;
  for (int k = 0; k < fibres; ++k) {
    int ux, uy;
    const i64 x = rng.below(static_cast<std::uint32_t>(n) * 256);
    const i64 y = rng.below(static_cast<std::uint32_t>(n) * 256);
    random_direction(rng, ux, uy);
    const int len = 3 + static_cast<int>(rng.below(8));
    const int d = rng.below(2) ? -22 : 12;
    stroke(c, x, y, ux, uy, len, [&](Rgb& t, int) { t = t + d; });
  }
  return c.to_image();
}

Image metal(int n, u64 seed) {
  Rng rng(seed);
  ValueNoise brush(rng.next_u64(), n, std::max(1, n / 32), n);
  ValueNoise brush2(rng.next_u64(), n, std::max(1, n / 4), n);
  Fbm stains(rng.next_u64(), n, 3, 3, 3);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int d = (brush.at(x, y) - 32768) * 16 / 32768 + (brush2.at(x, y) - 32768) * 7 / 32768 +
                  stains.centred(x, y, 12) + spread(hash3(sp, x, y), 4);
    int dot = 0;
    if (hash3(sp ^ 4, x, y) % 400 == 0) dot = (hash3(sp ^ 5, x, y) & 1) ? 45 : -45;
    return Rgb{148 + d + dot, 151 + d + dot, 156 + d + dot};
  });
  const int scratches = n * n / 300;
  for (int k = 0; k < scratches; ++k) {
    int ux, uy;
    const i64 x = rng.below(static_cast<std::uint32_t>(n) * 256);
    const i64 y = rng.below(static_cast<std::uint32_t>(n) * 256);
    random_direction(rng, ux, uy);
    const int len = 8 + static_cast<int>(rng.below(40));
    const int d = rng.below(3) ? 48 : -38;
    stroke(c, x, y, ux, uy, len, [&](Rgb& t, int) { t = t + d; });
  }
  return c.to_image();
}

Image carpet(int n, u64 seed) {
  Rng rng(seed);
  static const Rgb bases[] = {{122, 40, 46}, {50, 68, 120}, {112, 108, 98}, {58, 88, 60}};
  static const Rgb flecks[] = {{210, 180, 90}, {200, 200, 205}, {40, 36, 70}, {170, 60, 40}};
  const Rgb base = bases[rng.below(4)];
  Fbm wear(rng.next_u64(), n, 4, 4, 3);
  const u64 tuft = rng.next_u64(), fleck = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int ty = y / 2, tx = (x + (ty & 1)) / 2;  // staggered 2x2 tufts
    const u64 t = hash3(tuft, tx, ty);
    int d = spread(t, 30) + wear.centred(x, y, 14) + spread(hash3(sp, x, y), 12);
    const u64 f = hash3(fleck, x, y);
    if (f % 11 == 0) return flecks[(f >> 8) % 4] + d / 2;
    return base + d;
  });
  return c.to_image();
}

Image tiles(int n, u64 seed) {
  Rng rng(seed);
  static const Rgb glazes[] = {{214, 206, 188}, {236, 236, 232}, {178, 96, 64}, {128, 132, 136}};
  const Rgb glaze = glazes[rng.below(4)];
  const int nt = std::max(2, n / 32);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const int tx = static_cast<int>(static_cast<i64>(x) * nt / n);
    const int ty = static_cast<int>(static_cast<i64>(y) * nt / n);
    const int lx = static_cast<int>(static_cast<i64>(x) * nt % n);  // 1/nt texel
    const int ly = static_cast<int>(static_cast<i64>(y) * nt % n);
    const int tile = n / nt;  // texels per tile (rounded down)
    if (lx < 2 * nt || ly < 2 * nt) return Rgb{188, 186, 180} + spread(hash3(sp, x, y), 12);
    const u64 t = hash3(tone, tx, ty);
    Rgb col = glaze + spread(t, 12);
    if ((t >> 32) % 10 == 0) col = scale(col, 215);
    int d = spread(hash3(sp, x, y), 5);
    const int ex = lx / nt, ey = ly / nt;  // texels from the tile's top-left
    if (ex < 4 || ey < 4) d += 18;              // bevel lit from the top left
    if (ex >= tile - 2 || ey >= tile - 2) d -= 22;
    if (hash3(sp ^ 6, x, y) % 150 == 0) d -= 32;  // pinholes in the glaze
    return col + d;
  });
  return c.to_image();
}

Image leaves(int n, u64 seed) {
  Rng rng(seed);
  const u64 sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) { return Rgb{50, 40, 28} + spread(hash3(sp, x, y), 10); });
  const int count = n * n / 50;
  for (int k = 0; k < count; ++k) {
    const int cx = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    const int cy = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    int ux, uy;
    random_direction(rng, ux, uy);
    const int a = 5 + static_cast<int>(rng.below(8));               // half length, texels
    const int b = a * (35 + static_cast<int>(rng.below(20))) / 100;  // half width
    Rgb col;
    if (rng.below(100) < 30) {  // autumn
      col = {150 + static_cast<int>(rng.below(60)), 100 + static_cast<int>(rng.below(55)),
             35 + static_cast<int>(rng.below(35))};
    } else {
      col = {50 + static_cast<int>(rng.below(60)), 88 + static_cast<int>(rng.below(70)),
             28 + static_cast<int>(rng.below(35))};
    }
    const i64 A = static_cast<i64>(a) * 256, B = static_cast<i64>(std::max(1, b)) * 256;
    for (int dy = -a; dy <= a; ++dy) {
      for (int dx = -a; dx <= a; ++dx) {
        const i64 p = static_cast<i64>(dx) * ux + static_cast<i64>(dy) * uy;   // along, 1/256
        const i64 q = -static_cast<i64>(dx) * uy + static_cast<i64>(dy) * ux;  // across
        if (std::abs(p) > A) continue;
        const i64 half = B * (A * A - p * p) / (A * A);  // half width at p: pointed ends
        if (std::abs(q) > half) continue;
        int d = static_cast<int>(q * 24 / std::max<i64>(B, 1));  // lit from one side
        if (std::abs(q) < 96) d -= 30;                           // midrib
        if (std::abs(q) * 4 > half * 3) d -= 18;                 // darker rim
        c.at(cx + dx, cy + dy) = col + d;
      }
    }
  }
  return c.to_image();
}

Image bark(int n, u64 seed) {
  Rng rng(seed);
  Worley plates(rng.next_u64(), n, std::max(2, n / 12), std::max(2, n / 48), 64);
  ValueNoise streak(rng.next_u64(), n, std::max(1, n / 2), std::max(1, n / 32));
  Fbm jag(rng.next_u64(), n, std::max(2, n / 21), std::max(2, n / 21), 2);
  const u64 tone = rng.next_u64(), sp = rng.next_u64();
  Canvas c(n);
  c.fill([&](int x, int y) {
    const auto h = plates.at(x, y);
    const i64 edge = h.d2 - h.d1 + jag.centred(x, y, 20);
    if (edge < 40) return Rgb{40, 32, 25} + spread(hash3(sp, x, y), 8);
    Rgb col = Rgb{112, 96, 80} + spread(hash3(tone, h.id, 8), 16);
    int d = (streak.at(x, y) - 32768) * 22 / 32768 + spread(hash3(sp, x, y), 12);
    if (edge < 80) d -= 25;
    return col + d;
  });
  return c.to_image();
}

struct Family {
  const char* name;
  Image (*make)(int, u64);
};
constexpr Family kFamilies[] = {
    {"grass", grass},     {"gravel", gravel},   {"brick", brick},     {"leaves", leaves},
    {"bark", bark},       {"rock", rock},       {"stone", stone},     {"ground", ground},
    {"granite", granite}, {"slate", slate},     {"cracked", cracked}, {"marble", marble},
    {"terra", terra},     {"asphalt", asphalt}, {"soil", soil},       {"water", water},
    {"wood", wood},       {"walnut", walnut},
    {"pine", pine},       {"parquet", parquet}, {"cork", cork},       {"fabric", fabric},
    {"leather", leather}, {"paper", paper},     {"metal", metal},     {"carpet", carpet},
    {"tiles", tiles},
};

}  // namespace

std::vector<std::string> procedural_families() {
  std::vector<std::string> out;
  for (const Family& f : kFamilies) out.emplace_back(f.name);
  return out;
}

Image procedural_texture(std::string_view family, int size, std::uint64_t seed) {
  require(size >= 16 && size <= 8192, [&] {
    return "procedural texture '" + std::string(family) + "': size " + std::to_string(size) +
           " is out of range (16 to 8192)";
  });
  for (const Family& f : kFamilies) {
    if (family != f.name) continue;
    u64 salt = 0xcbf29ce484222325ull;  // FNV-1a of the name: families with one seed differ
    for (const char ch : family) salt = (salt ^ static_cast<unsigned char>(ch)) * 0x100000001b3ull;
    return f.make(size, mix(seed ^ salt));
  }
  std::string known;
  for (const Family& f : kFamilies) {
    if (!known.empty()) known += ", ";
    known += f.name;
  }
  throw Error("unknown procedural texture family '" + std::string(family) + "' (known: " + known +
              ")");
}

}  // namespace landsight::synth
