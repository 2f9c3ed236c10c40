// Textures for the flight renderer: real photographs where they are available, procedural
// patterns otherwise.
//
// A texture has a name from the catalogue (texture_catalogue()). Each catalogue entry names a
// photograph (a file shipped by a Debian package: scikit-image's data folder, GIMP's patterns)
// and a procedural pattern of the same kind (so a scene always renders, e.g. in the built-in
// demo on a machine without the packages). TextureLibrary::get resolves a name once:
//   1. mode procedural_only: the procedural pattern;
//   2. else the first search folder that holds the photograph's relative path (see
//      default_texture_search()); photographs are PNG/JPEG (read with OpenCV) or GIMP .pat;
//      a photograph that exists but cannot be read is an Error, not a fallback;
//   3. else the procedural pattern, and Texture::source says so (callers report it: the
//      fallback is never silent).
// Photographs are used as they are (grey ones stay grey, as 3 equal channels); nothing is
// tinted or retouched. Textures tile: coordinates wrap.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "landsight/image.h"

namespace landsight::synth {

struct CatalogueEntry {
  std::string name;        // e.g. "grass"
  std::string photo;       // relative path under a search folder, e.g. "skimage/grass.png"
  std::string procedural;  // procedural family, e.g. "grass" (see procedural_texture)
  std::string description;
};
const std::vector<CatalogueEntry>& texture_catalogue();
// Throws Error listing the known names when `name` is not in the catalogue.
const CatalogueEntry& catalogue_entry(std::string_view name);

// A texture: a BGR 8-bit image and its mip levels (each half the size of the one before,
// rounded down, at least 1; box-filtered: a texel is the rounded mean of the 2x2 texels below
// it, so the last row/column of an odd side is left out; down to 1x1), for sampling without
// aliasing when a pixel covers many texels. A default-constructed Texture is empty: assign to it
// before use.
class Texture {
 public:
  Texture() = default;
  Texture(Image bgr, std::string name, std::string source);  // bgr: 3 channels, >= 1x1
  const std::string& name() const { return name_; }
  // "photo:<file>" or "procedural:<family>" (and why, e.g. "procedural:grass (photo
  // skimage/grass.png not found)").
  const std::string& source() const { return source_; }
  int width() const { return levels_.front().width(); }
  int height() const { return levels_.front().height(); }
  const Image& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }
  int levels() const { return static_cast<int>(levels_.size()); }
  // Colour (B, G, R in 0..255, as floats) at texel coordinates (u, v) of level 0 (texel centres
  // at integers; wraps), trilinear: bilinear within the two mip levels around
  // log2(footprint) and linear between them. footprint = texels covered by one pixel (<= 1:
  // level 0 only; a power of two 2^k: level k alone). Allocates nothing; ~20 ns bilinear,
  // ~45 ns trilinear on a 2020s x86 core. Non-finite or huge (|u| > 1e15 tiles) coordinates
  // give a defined colour.
  void sample(double u, double v, double footprint, float bgr[3]) const;

 private:
  // (tx, ty): the sample's position in tiles, wrapped to [0, 1).
  void bilinear(int level, double tx, double ty, float bgr[3]) const;

  std::vector<Image> levels_;
  double inv_width_ = 1.0, inv_height_ = 1.0;  // 1 / level 0's size
  std::string name_;
  std::string source_;
};

// A procedural texture of a family ("grass", "gravel", "brick", "wood", "parquet", "stone",
// "fabric", "leaves", "metal", "carpet", "tiles", "bark", ...; procedural_families() lists
// them), size x size texels (16..8192), tiling seamlessly, with structure at the scale of a few
// texels (FAST finds hundreds of corners on a 256x256 tile). Deterministic for (family, seed,
// size) on every platform: integer arithmetic only, the project's SplitMix64, no std::
// distributions. Throws Error for an unknown family or size.
Image procedural_texture(std::string_view family, int size, std::uint64_t seed);
std::vector<std::string> procedural_families();

// Reads a GIMP pattern file (.pat: big-endian header size, version 1, width, height, bytes per
// pixel 1-4, magic "GPAT", UTF-8 name, then the pixels) as a BGR image (grey replicated, alpha
// dropped). Throws Error naming the file and the problem (missing, truncated, bad magic, ...).
Image read_gimp_pattern(const std::filesystem::path& path);
// The same from the file's bytes (what read_gimp_pattern does after reading them); `name` is
// used in messages.
Image decode_gimp_pattern(std::string_view bytes, const std::string& name);
// Reads a photograph: .pat via read_gimp_pattern, anything else via OpenCV, as BGR.
Image read_photo(const std::filesystem::path& path);

// Search folders, in order: $LANDSIGHT_TEXTURES (if set; ':'-separated folders), the source
// tree's textures/ folder (filled by scripts/fetch-textures.sh), then the Debian packages' own
// folders when installed (package_folders: skimage/ -> /usr/lib/python3/dist-packages/skimage/data,
// gimp/ -> /usr/share/gimp/2.0/patterns).
struct TextureSearch {
  std::vector<std::filesystem::path> folders;  // hold "skimage/..." and "gimp/..." relative paths
  bool procedural_only = false;
  // Searched after `folders`: a photo path starting with `prefix` (e.g. "gimp/") is looked up
  // as folder / (the rest of the path), e.g. /usr/share/gimp/2.0/patterns/Wood/wood1.pat.
  struct PackageFolder {
    std::string prefix;
    std::filesystem::path folder;
  };
  std::vector<PackageFolder> package_folders;
  int procedural_size = 512;  // texels per side of procedural textures, 16..8192
};
TextureSearch default_texture_search();

// Resolves catalogue names to textures (see the top of this file). get() is not thread-safe
// (it fills the cache); the Textures it returns are immutable, and sample() may be called from
// any number of threads. Procedural textures are made with procedural_texture(family,
// search.procedural_size, seed ^ FNV-1a(name)): the same for the same seed everywhere,
// different for two names that share a family. Throws Error for a procedural_size out of range.
class TextureLibrary {
 public:
  explicit TextureLibrary(TextureSearch search = default_texture_search(),
                          std::uint64_t seed = 1);
  // The texture for a catalogue name, loaded once and cached. Throws Error for an unknown name
  // or an unreadable photograph file that exists (a corrupt file is an error, not a fallback).
  const Texture& get(std::string_view name);
  // Every texture resolved so far: name -> source.
  std::map<std::string, std::string> sources() const;

 private:
  TextureSearch search_;
  std::uint64_t seed_;
  std::map<std::string, std::unique_ptr<Texture>, std::less<>> cache_;
};

}  // namespace landsight::synth
