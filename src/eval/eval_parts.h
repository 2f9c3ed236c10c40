// A sweep spread over several processes or machines (`landsight eval --shard I/N`, then
// `landsight eval --merge`): the work units, and the part files that carry a shard's results
// to the merge.
//
// Work units: the scenes, in the order the sweep lists them (0..S-1), then the real sequence
// (unit S) when the sweep has one. Shard I of N takes the units u with u % N == I - 1: a fixed
// split that needs no coordination and mixes the long and short scenes of both environments.
// Every unit is independent (a scene's record depends only on the scene and the settings), so
// the merged records are those of a single run, and so is the report computed from them.
//
// Part file OUTDIR/eval-part-I-of-N.lsev: the line "landsight eval part\n", a JSON header on one
// line (format, shard, of, the settings, their fingerprint, the build revision, the units, the
// seconds the part took), then the records in binary (native byte order, checked by a marker:
// parts are made and merged by the same build). The fingerprint covers every setting that
// changes results, the preset's text and every scene of the sweep, so parts of different
// sweeps never merge.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/real_sequence.h"
#include "eval/scene_record.h"

namespace landsight::eval {

struct PartHeader {
  int shard = 1;                 // I, 1-based
  int of = 1;                    // N
  nlohmann::json settings;       // the sweep's settings, as the command line gave them
  std::string fingerprint;       // hex, see above
  std::string revision;          // the build's git revision
  int scenes = 0;                // scenes in the whole sweep
  bool real = false;             // the sweep has the real sequence (unit `scenes`)
  std::vector<int> units;        // this part's units, ascending
  double seconds = 0.0;          // wall time of the part (for the timing file)
};

struct Part {
  PartHeader header;
  std::vector<std::pair<int, SceneRecord>> records;  // (scene index, record), ascending
  std::optional<RealSequenceResult> real;           // when the part holds the real unit
};

// The units of shard `shard` of `of` among `units`: u with u % of == shard - 1.
std::vector<int> shard_units(int units, int shard, int of);

// Parses "I/N" (1 <= I <= N); throws Error naming `flag` and what is allowed.
std::pair<int, int> parse_shard(std::string_view text, std::string_view flag);

// 64-bit FNV-1a, as hex: the fingerprint's hash.
std::string fingerprint_hex(std::string_view text);
// Every field of a scene, as bytes (the scenes' part of the fingerprint).
std::string scene_bytes(const synth::Scene& scene);

std::string part_file_name(int shard, int of);  // "eval-part-1-of-2.lsev"

// Writes `part` into `outdir` (created if missing) atomically.
void write_part(const std::filesystem::path& outdir, const Part& part);
// Reads a part file; throws Error naming the file when it is not one, truncated or corrupt.
Part read_part(const std::filesystem::path& file);
// The part files of a folder, sorted; throws Error when there is none.
std::vector<std::filesystem::path> find_parts(const std::filesystem::path& dir);

}  // namespace landsight::eval
