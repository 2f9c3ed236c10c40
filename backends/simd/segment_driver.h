// Shared CPU driver of the `segment` stage: every CPU backend (scalar, sse41, avx2, avx512, neon) is one
// driver (configure, sampled mode, the integral image and box sums of exact mode, all in
// backends/scalar/segment_scalar.cpp) plus one function that writes the exact-mode label grid.
//
// The label grid, exactly and fast. Brute force is textons x patch values multiply-adds per
// position (30 x 108 = 3240 at the paper's settings). Instead, per position:
//  1. Lower bounds for every texton from block sums. The patch is cut into four a x a blocks per
//     channel (a = patch / 2, at offsets (0,0), (a,0), (0,a), (a,a); for odd patches the last
//     row and column are left out, which keeps the bound valid). With P_b the patch's and T_b a
//     texton's sum over block b (n = a^2 values), Cauchy-Schwarz per block gives
//         ||p - t||^2 >= sum_b (P_b - T_b)^2 / n = (||P||^2 + ||T||^2 - 2 P.T) / n.
//     Block sums of every position come from box filters (O(1) per position), so the bounds of
//     all textons cost one small matrix-vector product: g_k = ||T_k||^2 - 2 P.T_k (12 x 30
//     int16 products at the paper's settings, the textons as the lanes of a vector).
//  2. The texton with the smallest g ("first", ~95% of the time the answer) gets its exact
//     distance d_first = ||p||^2 + e_first, e = ||t||^2 - 2 p.t, in integers.
//  3. Every other texton k with n * bound_k <= n * d_first, i.e. g_k <= n * e_first + c0 with
//     c0 = n ||p||^2 - ||P||^2, gets its exact distance too (~0.5 per position); the nearest is
//     the smallest exact distance, ties to the lowest index. A texton that is skipped has
//     d_k >= bound_k > d_first >= d_best: it can neither win nor tie, so the labels are exactly
//     those of the brute force, whatever texton was taken as "first" (backends may choose it
//     differently; the labels cannot differ).
// Exact distances read the patch contiguously from a ring of the last `patch` image rows with
// the rows interleaved per value (value j of ring row s at ring[j * patch + s]): the patch of
// position x is the `patch * patch * channels` int16 values from ring + x * channels * patch,
// and the texton tables are stored in that order for each of the `patch` rotations of the ring.
//
// Two integer paths:
//  - fast (int16 products, int32 sums): every texton value an integer and every intermediate
//    (block sums, bounds, exact e, thresholds) proven at configure() to fit its type; holds for
//    landsight's own dictionaries (integers in 0..255) up to 8x8 patches. The backends'
//    kernels run this path; a backend kernel may cap the textons it handles (max_textons) and
//    then the driver runs the scalar one (same labels, scalar speed).
//  - wide (int64, any dictionary, e.g. imported floating-point ones in 16-bit fixed point):
//    scalar only; the same bounds in int64, or no bounds where they could overflow.
//
// The dense path, for kernels with byte dot products (SegmentKernels::dense_label_grid; today
// avx512's VNNI): where every texton value is an integer in 0..255, every texton's exact distance
// at every position, with no bounds, the positions as the lanes. With the patch as signed bytes
// s = p - 128,
//     ||p - t||^2 = ||p||^2 + (||t||^2 - 256 sum(t)) - 2 s.t,
// and ||p||^2 is the same for every texton of a position, so the nearest texton is the smallest
// key_k - 2 s.t_k, key_k = ||t_k||^2 - 256 sum(t_k) (ties to the lowest index, as everywhere):
// the labels are those of the brute force by construction. s.t runs over the patch in 32-bit
// words of four bytes, the words of the plan (DenseTables::plan). A word of patch row dy that
// starts at byte j of it starts at byte C x + j of image row y + dy, i.e. it is word x + m of
// that row's "phase" r, j = C m + r, phase r holding at word x the bytes C x + r .. C x + r + 3
// (s, not p). Rows of L = patch * C bytes with L % 4 == 2 (6x6 colour: 18) would leave half a
// word unused per row; for an even patch the plan pairs the rows instead: row a's first L - 2
// bytes, one "seam" word (row a's last two bytes, row a + 1's first two: the seam buffer of image
// row y + a), row a + 1's last L - 2 bytes, so that 6x6x3 is 27 words, not 30. Otherwise each
// row is ceil(L / 4) words, the last padded with zero texton bytes. A kernel builds the phases
// (and seams) of each new image row into a ring of `patch` rows (GridJob::phases) and reads 16
// consecutive positions' words with one load. Its cost does not depend on the image (the bounds
// of the fast path prune less on fine, high-contrast ground, where the dense path measured 2.7x
// faster: simd/segment_avx512.cpp has the figures).
//
// Why plain function pointers and not a driver template instantiated per backend: the SIMD files
// are compiled with -msse4.1 / -mavx2, and inline functions instantiated there (std::vector,
// std::unique_ptr, ...) could be the copies the linker keeps for generic callers (see
// simd/fast_driver.h). So this header has only declarations and plain structs; the per-row
// preparation the kernels share is in simd/segment_rows.h, whose functions have internal
// linkage and use nothing from the standard library but fixed-width types, so each backend file
// compiles its own copy with its own flags.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "landsight/config.h"
#include "landsight/segment.h"

namespace landsight::segment_driver {

inline constexpr int kMaxChannels = 3;                    // pixel formats have 1, 2 or 3
inline constexpr int kMaxBlocks = 4 * kMaxChannels;       // block sums per position
inline constexpr int kMaxPairs = 2 * kMaxChannels;        // int16 pairs of block sums per position
inline constexpr int kLaneGroup = 32;                     // lanes (textons) are padded to a multiple
inline constexpr std::int32_t kPadNorm = 0x3fffffff;      // g of a padding lane: never first, always pruned
inline constexpr int kValuePad = 16;                      // patch values padded to a multiple

// Configure-time tables of the fast path (see above). Block b (0 <= b < blocks) is quadrant
// q = b / channels (0: (0,0), 1: (a,0), 2: (0,a), 3: (a,a)) of channel c = b % channels. Pair i
// (0 <= i < pairs) packs two block sums into one int32 (low half first):
//   i < 4 * (channels / 2): channels (c, c + 1), c = 2 * (i / 4), of quadrant i % 4;
//   then, for an odd channel count, the last channel's quadrants (0, 1) and (2, 3).
struct FastTables {
  int textons = 0;
  int lanes = 0;          // textons rounded up to a multiple of kLaneGroup
  int patch = 0;
  int channels = 0;
  int block = 0;          // a
  int block_area = 0;     // n = a * a
  int blocks = 0;         // 4 * channels
  int pairs = 0;
  int patch_values = 0;   // patch * patch * channels
  int padded_values = 0;  // patch_values rounded up to kValuePad
  const std::int32_t* pair_weights = nullptr;   // [pairs][lanes] packed (-2 T_k[b0], -2 T_k[b1]); 0 on padding lanes
  const std::int16_t* block_weights = nullptr;  // [blocks][lanes] -2 T_k[b]; 0 on padding lanes
  const std::int32_t* block_norms = nullptr;    // [lanes] ||T_k||^2; kPadNorm on padding lanes
  // Exact distances are computed as n e = n ||t||^2 - 2 n p.t (scaled like the bounds, so that
  // the threshold n e + c0 needs no multiply):
  const std::int16_t* ring_textons = nullptr;   // [patch rotations][textons][padded_values] -2 n t, 0 padded
  const std::int32_t* texton_norms = nullptr;   // [textons] n ||t_k||^2
};

// Configure-time tables of the dense path (see above).
inline constexpr int kDenseBlock = 64;       // positions a dense kernel labels at once, at most
inline constexpr int kDenseTextonPad = 60;   // textons padded to a multiple (4, 5 and 6 divide it)
inline constexpr int kDenseMaxPatch = 64;
inline constexpr int kDenseMaxWords = 512;   // words per patch, at most (16x16 colour: 192)
// Word j of the plan: image row y + dy, buffer (0 .. C - 1: phase; C: seam), word x + offset.
struct DenseWord {
  std::int16_t dy = 0;
  std::int16_t buffer = 0;
  std::int16_t offset = 0;
};
struct DenseTables {
  int textons = 0;
  int padded = 0;    // textons rounded up to kDenseTextonPad
  int patch = 0;
  int channels = 0;
  int buffers = 0;   // per image row: channels phases, and a seam when the plan pairs rows
  int words = 0;     // of the plan
  const DenseWord* plan = nullptr;             // [words]
  const std::uint32_t* texton_words = nullptr;  // [words][padded]: word j of texton k at j * padded + k, bytes in the plan's order (0 on pads and padding textons)
  const std::int32_t* keys = nullptr;          // [padded]: ||t_k||^2 - 256 sum(t_k); kPadNorm on padding textons
};

// The inputs of one output row y, prepared by simd/segment_rows.h.
struct RowInputs {
  int y = 0;
  int cols = 0;
  // Pair i of position x: the 32 bits at pair_base[i] + x * pair_step[i] (bytes; unaligned).
  const std::uint8_t* pair_base[kMaxPairs] = {};
  int pair_step[kMaxPairs] = {};
  // Block b of position x: block_base[b][x * channels].
  const std::int16_t* block_base[kMaxBlocks] = {};
  const std::int32_t* c0 = nullptr;       // [cols] n ||p||^2 - ||P||^2
  const std::int32_t* patch_norm = nullptr;  // [cols] ||p||^2
  const std::int16_t* ring = nullptr;     // patch of x at ring + x * channels * patch
  const std::int16_t* textons = nullptr;  // this row's rotation of ring_textons: [textons][padded_values]
};

// Scratch the driver sizes at configure() for the kernels (cols = W - patch + 1).
struct RowScratch {
  std::int32_t* best = nullptr;    // [cols]
  std::uint32_t* list = nullptr;   // [cols * lanes + 8]
  std::int32_t* bounds = nullptr;  // [2 * lanes]
};

// The buffers of the row preparation (simd/segment_rows.h), sized by the driver at configure().
struct PrepBuffers {
  std::int16_t* ring = nullptr;     // width * channels * patch + kValuePad
  std::int16_t* hsum = nullptr;     // patch rows x hsum_stride: horizontal a-sums of the image rows
  std::int16_t* bsum = nullptr;     // (block + 1) rows x bsum_stride: block sums (interleaved channels)
  std::int32_t* opair = nullptr;    // (block + 1) rows x cols: odd channel's (B(x), B(x + a)) pairs
  std::int32_t* bnorm = nullptr;    // (block + 1) rows x bw: sum over channels of B^2
  std::int32_t* colsq = nullptr;    // width * channels: per value, sum of squares over the ring rows
  std::int32_t* pixsq = nullptr;    // width: per pixel, colsq summed over channels
  std::int32_t* c0 = nullptr;       // cols
  std::int32_t* patch_norm = nullptr;  // cols
  int hsum_stride = 0;
  int bsum_stride = 0;
};

// Everything one label-grid call needs.
struct GridJob {
  const std::uint8_t* image = nullptr;  // pixel (0, 0); rows `stride` bytes apart
  std::ptrdiff_t stride = 0;
  int width = 0;
  int height = 0;
  const FastTables* tables = nullptr;   // fast path (null on the dense one)
  PrepBuffers prep;
  RowScratch scratch;
  const DenseTables* dense = nullptr;   // dense path (null on the fast one)
  std::uint32_t* phases = nullptr;      // dense path: [patch ring slots][buffers][phase_stride]
  int phase_stride = 0;                 // a multiple of 16, >= round_up(cols, kDenseBlock) + patch + 1 (every offset <= patch)
  std::uint16_t* labels = nullptr;  // (height - patch + 1) x (width - patch + 1)
};

using LabelGridFn = void (*)(const GridJob& job);

struct SegmentKernels {
  const char* name;     // the backend's name: name() of the stage is "segment/<name>"
  int max_textons;      // largest dictionary label_grid handles (the scalar kernel beyond it)
  LabelGridFn label_grid;
  LabelGridFn dense_label_grid = nullptr;  // the dense path, any number of textons (null: none)
};

// The scalar kernels (the reference).
const SegmentKernels* scalar_kernels();

// The driver with `kernels` (static tables: they outlive the stage).
std::unique_ptr<SegmentStage> make_cpu_segment_stage(const SegmentKernels* kernels);

}  // namespace landsight::segment_driver

namespace landsight {
#if LANDSIGHT_HAVE_SSE41
namespace sse41 {
const segment_driver::SegmentKernels* segment_kernels();
}
#endif
#if LANDSIGHT_HAVE_AVX2
namespace avx2 {
const segment_driver::SegmentKernels* segment_kernels();
}
#endif
#if LANDSIGHT_HAVE_AVX512
namespace avx512 {
const segment_driver::SegmentKernels* segment_kernels();
void dense_label_grid(const segment_driver::GridJob& job);  // segment_avx512_dense.cpp
}
#endif
#if LANDSIGHT_HAVE_NEON
namespace neon {
const segment_driver::SegmentKernels* segment_kernels();
}
#endif
}  // namespace landsight
