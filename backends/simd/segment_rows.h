// The row pipeline of the exact-mode label grid's fast path (simd/segment_driver.h), shared by
// every CPU backend: each backend file includes this header and compiles its own copy (every
// function here has internal linkage and uses no standard-library templates, so a copy built
// with -mavx2 can never be the one a generic caller runs).
//
// Streaming, one output row y at a time, every buffer a few image rows long:
//  - the ring: image rows y .. y + patch - 1, values interleaved per row (simd/segment_driver.h);
//  - hsum: per image row, sums of `block` consecutive pixels per channel (int16);
//  - bsum: block rows y .. y + block: sums of block x block pixels per channel (int16), the
//    block sums of every position; opair: the odd channel's (B(x), B(x + block)) pairs; bnorm:
//    the block sums' squares summed over channels;
//  - colsq: per value, the sum of squares over the ring's rows, updated by +new^2 - old^2; from
//    it ||p||^2 per position and c0 = n ||p||^2 - ||P||^2.
// Loops are written over contiguous arrays (channel count a template parameter) so that the
// compiler vectorises them with each backend's instruction set.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "simd/segment_driver.h"

namespace landsight::segment_rows {
namespace {

using segment_driver::GridJob;
using segment_driver::RowInputs;

struct Geometry {
  int patch, channels, block, area, cols, rows, bw, values, bvalues;
};

inline Geometry geometry(const GridJob& job) {
  const segment_driver::FastTables& t = *job.tables;
  Geometry g;
  g.patch = t.patch;
  g.channels = t.channels;
  g.block = t.block;
  g.area = t.block_area;
  g.cols = job.width - t.patch + 1;
  g.rows = job.height - t.patch + 1;
  g.bw = job.width - t.block + 1;
  g.values = job.width * t.channels;
  g.bvalues = g.bw * t.channels;
  return g;
}

inline const std::uint8_t* image_row(const GridJob& job, int y) {
  return job.image + static_cast<std::ptrdiff_t>(y) * job.stride;
}

// Loops on restrict-qualified parameters, so that the compiler vectorises them without
// run-time alias checks.
inline void squares_in(std::int32_t* __restrict acc, const std::uint8_t* __restrict add, int n) {
  for (int i = 0; i < n; ++i) acc[i] += static_cast<std::int32_t>(static_cast<std::uint16_t>(add[i] * add[i]));
}
inline void squares_swap(std::int32_t* __restrict acc, const std::uint8_t* __restrict add,
                         const std::uint8_t* __restrict sub, int n) {
  for (int i = 0; i < n; ++i) {
    acc[i] += static_cast<std::int32_t>(static_cast<std::uint16_t>(add[i] * add[i])) -
              static_cast<std::int32_t>(static_cast<std::uint16_t>(sub[i] * sub[i]));
  }
}
inline void widen(std::int16_t* __restrict out, const std::uint8_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] = in[i];
}
inline void add_u8(std::int16_t* __restrict out, const std::uint8_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] = static_cast<std::int16_t>(out[i] + in[i]);
}
inline void copy16(std::int16_t* __restrict out, const std::int16_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] = in[i];
}
inline void add16(std::int16_t* __restrict out, const std::int16_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] = static_cast<std::int16_t>(out[i] + in[i]);
}
inline void copy32(std::int32_t* __restrict out, const std::int32_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] = in[i];
}
inline void add32(std::int32_t* __restrict out, const std::int32_t* __restrict in, int n) {
  for (int i = 0; i < n; ++i) out[i] += in[i];
}
// The one strided pass: value j of a row goes to ring[j * p] (ring already offset by the slot).
inline void scatter(std::int16_t* __restrict ring, const std::uint8_t* __restrict src, int n, int p) {
  int j = 0;
  for (; j + 4 <= n; j += 4, ring += 4 * p) {
    ring[0] = src[j];
    ring[p] = src[j + 1];
    ring[2 * p] = src[j + 2];
    ring[3 * p] = src[j + 3];
  }
  for (; j < n; ++j, ring += p) ring[0] = src[j];
}
// How a row enters the ring: scatter() (a backend may pass its own, same result).
struct PlainScatter {
  void operator()(std::int16_t* ring, const std::uint8_t* src, int n, int p, int slot) const {
    scatter(ring + slot, src, n, p);
  }
};
template <int CH>
inline void channel_sums(std::int32_t* __restrict out, const std::int32_t* __restrict in, int pixels) {
  for (int x = 0; x < pixels; ++x) {
    std::int32_t s = in[x * CH];
    for (int c = 1; c < CH; ++c) s += in[x * CH + c];
    out[x] = s;
  }
}
template <int CH>
inline void channel_squares(std::int32_t* __restrict out, const std::int16_t* __restrict in, int pixels) {
  for (int x = 0; x < pixels; ++x) {
    std::int32_t s = 0;
    for (int c = 0; c < CH; ++c) s += static_cast<std::int32_t>(in[x * CH + c]) * in[x * CH + c];
    out[x] = s;
  }
}
template <int CH>
inline void odd_pairs(std::int32_t* __restrict pairs, const std::int16_t* __restrict bsum, int cols, int a) {
  const std::int16_t* last = bsum + (CH - 1);
  for (int x = 0; x < cols; ++x) {
    const std::uint32_t lo = static_cast<std::uint16_t>(last[x * CH]);
    const std::uint32_t hi = static_cast<std::uint16_t>(last[(x + a) * CH]);
    pairs[x] = static_cast<std::int32_t>(lo | (hi << 16));
  }
}
inline void make_c0(std::int32_t* __restrict c0, const std::int32_t* __restrict pn,
                    const std::int32_t* __restrict top, const std::int32_t* __restrict bottom, int cols,
                    int a, int area) {
  for (int x = 0; x < cols; ++x) c0[x] = area * pn[x] - (top[x] + top[x + a] + bottom[x] + bottom[x + a]);
}

// Image row r enters the ring (slot r % patch) and the hsum ring; colsq gains its squares and,
// when `leaving` >= 0, loses those of image row `leaving`.
template <int CH, class Scatter>
inline void push_row(const GridJob& job, const Geometry& g, int r, int leaving, const Scatter& into_ring) {
  const std::uint8_t* src = image_row(job, r);
  const int p = g.patch;
  into_ring(job.prep.ring, src, g.values, p, r % p);
  if (leaving >= 0) {
    squares_swap(job.prep.colsq, src, image_row(job, leaving), g.values);
  } else {
    squares_in(job.prep.colsq, src, g.values);
  }
  std::int16_t* h = job.prep.hsum + static_cast<std::ptrdiff_t>(r % p) * job.prep.hsum_stride;
  widen(h, src, g.bvalues);
  for (int k = 1; k < g.block; ++k) add_u8(h, src + k * CH, g.bvalues);
}

inline std::int16_t* bsum_row(const GridJob& job, const Geometry& g, int by) {
  return job.prep.bsum + static_cast<std::ptrdiff_t>(by % (g.block + 1)) * job.prep.bsum_stride;
}
inline std::int32_t* opair_row(const GridJob& job, const Geometry& g, int by) {
  return job.prep.opair + static_cast<std::ptrdiff_t>(by % (g.block + 1)) * g.cols;
}
inline std::int32_t* bnorm_row(const GridJob& job, const Geometry& g, int by) {
  return job.prep.bnorm + static_cast<std::ptrdiff_t>(by % (g.block + 1)) * g.bw;
}

// Block row `by` (block sums of the block x block squares whose top row is image row by), from
// the hsum rows by .. by + block - 1 (all in the hsum ring).
template <int CH>
inline void make_block_row(const GridJob& job, const Geometry& g, int by) {
  const int a = g.block, p = g.patch;
  std::int16_t* out = bsum_row(job, g, by);
  const std::ptrdiff_t hs = job.prep.hsum_stride;
  copy16(out, job.prep.hsum + static_cast<std::ptrdiff_t>(by % p) * hs, g.bvalues);
  for (int r = 1; r < a; ++r) add16(out, job.prep.hsum + static_cast<std::ptrdiff_t>((by + r) % p) * hs, g.bvalues);
  channel_squares<CH>(bnorm_row(job, g, by), out, g.bw);
  if constexpr (CH % 2 == 1) odd_pairs<CH>(opair_row(job, g, by), out, g.cols, a);
}

// ||p||^2 and c0 of every position of output row y (ring rows y .. y + patch - 1 in colsq,
// block rows y and y + block made).
template <int CH>
inline void make_norms(const GridJob& job, const Geometry& g, int y) {
  std::int32_t* pix = job.prep.pixsq;
  channel_sums<CH>(pix, job.prep.colsq, job.width);
  std::int32_t* pn = job.prep.patch_norm;
  copy32(pn, pix, g.cols);
  for (int i = 1; i < g.patch; ++i) add32(pn, pix + i, g.cols);
  make_c0(job.prep.c0, pn, bnorm_row(job, g, y), bnorm_row(job, g, y + g.block), g.cols, g.block, g.area);
}

inline void fill_inputs(const GridJob& job, const Geometry& g, int y, RowInputs& in) {
  const int a = g.block, ch = g.channels;
  in.y = y;
  in.cols = g.cols;
  const std::int16_t* brow[2] = {bsum_row(job, g, y), bsum_row(job, g, y + a)};
  for (int q = 0; q < 4; ++q) {
    const std::int16_t* base = brow[q / 2] + (q % 2) * a * ch;
    for (int c = 0; c < ch; ++c) in.block_base[q * ch + c] = base + c;
  }
  int i = 0;
  for (int c = 0; c + 1 < ch; c += 2) {
    for (int q = 0; q < 4; ++q) {
      in.pair_base[i] = reinterpret_cast<const std::uint8_t*>(brow[q / 2] + (q % 2) * a * ch + c);
      in.pair_step[i] = 2 * ch;
      ++i;
    }
  }
  if (ch % 2 == 1) {
    in.pair_base[i] = reinterpret_cast<const std::uint8_t*>(opair_row(job, g, y));
    in.pair_step[i] = 4;
    ++i;
    in.pair_base[i] = reinterpret_cast<const std::uint8_t*>(opair_row(job, g, y + a));
    in.pair_step[i] = 4;
  }
  in.c0 = job.prep.c0;
  in.patch_norm = job.prep.patch_norm;
  in.ring = job.prep.ring;
  const segment_driver::FastTables& t = *job.tables;
  in.textons = t.ring_textons + static_cast<std::ptrdiff_t>(y % g.patch) * t.textons * t.padded_values;
}

template <int CH, class RowKernel, class Scatter>
inline void run_rows_ch(const GridJob& job, RowKernel& kernel, const Scatter& into_ring) {
  const Geometry g = geometry(job);
  for (int j = 0; j < g.values; ++j) job.prep.colsq[j] = 0;
  for (int r = 0; r + 1 < g.patch; ++r) push_row<CH>(job, g, r, -1, into_ring);
  int next_block = 0;
  RowInputs in;
  for (int y = 0; y < g.rows; ++y) {
    push_row<CH>(job, g, y + g.patch - 1, y > 0 ? y - 1 : -1, into_ring);
    for (; next_block <= y + g.block; ++next_block) make_block_row<CH>(job, g, next_block);
    make_norms<CH>(job, g, y);
    fill_inputs(job, g, y, in);
    kernel(in, job.labels + static_cast<std::ptrdiff_t>(y) * g.cols);
  }
}

// Runs `kernel(const RowInputs&, std::uint16_t* labels_of_the_row)` for every output row;
// `into_ring(ring, src, values, patch, slot)` writes each new image row into the ring.
template <class RowKernel, class Scatter = PlainScatter>
inline void run_rows(const GridJob& job, RowKernel&& kernel, const Scatter& into_ring = Scatter{}) {
  switch (job.tables->channels) {
    case 1: run_rows_ch<1>(job, kernel, into_ring); break;
    case 2: run_rows_ch<2>(job, kernel, into_ring); break;
    default: run_rows_ch<3>(job, kernel, into_ring); break;
  }
}

// The x86 backends' label grid: their row kernel `Row::run<kPairs, kVectors>(tables, inputs,
// scratch, labels)` instantiated for the pair count of the channels and, unrolled, for the usual
// patches' dot-product lengths (6x6: 3, 5 and 7 vectors of 16 values for 1, 2, 3 channels;
// 0 = any length, a run-time loop).
template <class Row, class Scatter = PlainScatter>
inline void label_grid_by_shape(const GridJob& job, const Scatter& into_ring = Scatter{}) {
  auto with = [&job, &into_ring](auto pairs, auto vectors) {
    const segment_driver::FastTables& t = *job.tables;
    run_rows(
        job,
        [&](const RowInputs& in, std::uint16_t* out) {
          Row::template run<decltype(pairs)::value, decltype(vectors)::value>(t, in, job.scratch, out);
        },
        into_ring);
  };
  auto by_vectors = [&](auto pairs) {
    switch (job.tables->padded_values / 16) {
      case 3: with(pairs, std::integral_constant<int, 3>{}); break;
      case 5: with(pairs, std::integral_constant<int, 5>{}); break;
      case 7: with(pairs, std::integral_constant<int, 7>{}); break;
      default: with(pairs, std::integral_constant<int, 0>{}); break;
    }
  };
  switch (job.tables->pairs) {
    case 2: by_vectors(std::integral_constant<int, 2>{}); break;
    case 4: by_vectors(std::integral_constant<int, 4>{}); break;
    default: by_vectors(std::integral_constant<int, 6>{}); break;
  }
}

// The pruning masks of the kernels: kSets lane groups of 32 textons, 32 or 64 bits (a type alias,
// no code), and the lowest set bit of one.
template <int kSets>
using MaskOf = std::conditional_t<kSets == 1, std::uint32_t, std::uint64_t>;
template <class M>
inline int lowest_bit(M m) {
  if constexpr (sizeof(M) == 8) return __builtin_ctzll(m);
  return __builtin_ctz(m);
}

// The nearest texton of a position among its survivors `live` (a non-zero mask, the texton of
// bit b is lane_of(b)), starting from texton `best` with scaled distance `be`: the smallest
// e_of(k), ties to the lowest index (the rule every kernel shares with the scalar one).
template <class M, class LaneOf, class Distance>
[[gnu::always_inline]] inline int nearest_survivor(M live, std::int32_t be, int best, LaneOf lane_of,
                                                   Distance e_of) {
  do {
    const int k = lane_of(lowest_bit(live));
    live &= live - 1;
    const std::int32_t e = e_of(k);
    if (e < be || (e == be && k < best)) {
      be = e;
      best = k;
    }
  } while (live != 0);
  return best;
}

// 32 bits from an unaligned address.
inline std::int32_t load32(const std::uint8_t* p) {
  std::int32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace
}  // namespace landsight::segment_rows
