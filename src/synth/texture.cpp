// Textures: the catalogue, mip-mapped trilinear sampling and the library that resolves a
// catalogue name to a photograph or its procedural stand-in.
//
// Sampling is the renderer's inner loop (one call per sub-pixel sample, ~300k per frame): it
// allocates nothing, reads the 8-bit levels directly and wraps with one floor and one integer
// modulo per axis and level.
#include "synth/texture.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <system_error>
#include <utility>

#include "landsight/error.h"

namespace landsight::synth {

const std::vector<CatalogueEntry>& texture_catalogue() {
  // Photographs: scikit-image's data folder (python3-skimage) and GIMP's patterns (gimp-data),
  // copied by scripts/fetch-textures.sh. Entries without a photo are procedural only (no
  // package ships a fitting one).
  static const std::vector<CatalogueEntry> catalogue = {
      // outdoor ground
      {"grass", "skimage/grass.png", "grass", "lawn, fine green strands (outdoor ground)"},
      {"gravel", "skimage/gravel.png", "gravel", "loose grey-brown pebbles (paths, roofs)"},
      {"brick", "skimage/brick.png", "brick", "brick wall or paving, running bond with mortar"},
      {"leaves", "gimp/Plant/leaves.pat", "leaves", "fallen leaves, foliage seen from above"},
      {"bark", "gimp/Wood/bark.pat", "bark", "tree bark, vertical furrows"},
      {"rock", "gimp/Stone/rock.pat", "rock", "rough rock (GIMP's photo: a dry-stone wall)"},
      {"stone", "gimp/Stone/stone33.pat", "stone", "cobbles, irregular stones with joints"},
      {"ground", "gimp/Stone/ground1.pat", "ground", "dry earth cracked into plates"},
      {"soil", "", "soil", "bare soil with clods and small stones (fields, building sites)"},
      {"granite", "gimp/Stone/granite1.pat", "granite", "speckled granite slab"},
      {"slate", "gimp/Stone/slate.pat", "slate", "layered dark slate"},
      {"cracked", "gimp/Stone/cracked.pat", "cracked", "grey concrete or plaster with cracks"},
      {"marble", "gimp/Stone/marble1.pat", "marble", "veined marble floor"},
      {"terra", "gimp/Stone/terra.pat", "terra", "terracotta pavers in basket weave (terraces)"},
      {"asphalt", "", "asphalt", "road surface, dark with light aggregate"},
      {"water", "gimp/Water/pool.pat", "water", "water seen from above: ripples, caustics"},
      // indoor and objects
      {"wood", "gimp/Wood/wood1.pat", "wood", "planed wood, grain stripes"},
      {"walnut", "gimp/Wood/walnut.pat", "walnut", "dark walnut wood"},
      {"pine", "gimp/Wood/pine.pat", "pine", "pale pine wood with wide rings"},
      {"parquet", "gimp/Wood/parque1.pat", "parquet", "parquet floor, blocks of planks"},
      {"cork", "gimp/Wood/corkboard.pat", "cork", "cork board, brown granules"},
      {"burlap", "gimp/Fabric/burlap.pat", "fabric", "coarse woven fabric"},
      {"leather", "gimp/Animal/leather.pat", "leather", "wrinkled brown leather"},
      {"paper", "gimp/Paper/crinklepaper.pat", "paper", "crinkled paper"},
      {"metal", "", "metal", "brushed grey metal with scratches (car roofs, machines)"},
      {"carpet", "", "carpet", "carpet, fine colourful pile"},
      {"tiles", "", "tiles", "square floor tiles with grout"},
  };
  return catalogue;
}

const CatalogueEntry& catalogue_entry(std::string_view name) {
  for (const auto& e : texture_catalogue()) {
    if (e.name == name) return e;
  }
  std::string known;
  for (const auto& e : texture_catalogue()) {
    if (!known.empty()) known += ", ";
    known += e.name;
  }
  throw Error("unknown texture '" + std::string(name) + "' (known: " + known + ")");
}

// ---------------------------------------------------------------------------------------------
// Texture

Texture::Texture(Image bgr, std::string name, std::string source)
    : name_(std::move(name)), source_(std::move(source)) {
  require(bgr.channels() == 3 && bgr.width() >= 1 && bgr.height() >= 1,
          [&] {
            return "texture '" + name_ + "': a BGR image of at least 1x1 is required (got " +
                   std::to_string(bgr.width()) + "x" + std::to_string(bgr.height()) + "x" +
                   std::to_string(bgr.channels()) + ")";
          });
  levels_.push_back(std::move(bgr));
  // Each level halves the one before (rounding down, at least 1 texel); texel (x, y) is the
  // rounded mean of the 2x2 block (2x..2x+1, 2y..2y+1) below it, indices clamped to the level
  // below (only matters where a side is already 1, or for the last row/column of an odd side,
  // which is then dropped).
  while (levels_.back().width() > 1 || levels_.back().height() > 1) {
    const Image& src = levels_.back();
    const int w = std::max(1, src.width() / 2);
    const int h = std::max(1, src.height() / 2);
    Image dst(w, h, 3);
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* r0 = src.row(std::min(2 * y, src.height() - 1));
      const std::uint8_t* r1 = src.row(std::min(2 * y + 1, src.height() - 1));
      std::uint8_t* out = dst.row(y);
      for (int x = 0; x < w; ++x) {
        const int x0 = std::min(2 * x, src.width() - 1) * 3;
        const int x1 = std::min(2 * x + 1, src.width() - 1) * 3;
        for (int c = 0; c < 3; ++c) {
          const int sum = r0[x0 + c] + r0[x1 + c] + r1[x0 + c] + r1[x1 + c];
          out[x * 3 + c] = static_cast<std::uint8_t>((sum + 2) / 4);
        }
      }
    }
    levels_.push_back(std::move(dst));
  }
  inv_width_ = 1.0 / levels_.front().width();
  inv_height_ = 1.0 / levels_.front().height();
}

namespace {

// Texel indices and fraction of position t (in tiles, [0, 1)) on a level of n texels: texel i
// has its centre at (i + 0.5) / n. Adding n keeps the coordinate positive, so truncation is
// floor and no division is needed.
inline void level_coordinate(double t, int n, int& i0, int& i1, float& frac) {
  const double x = t * n - 0.5 + n;  // in [n - 0.5, 2n - 0.5)
  int i = static_cast<int>(x);
  frac = static_cast<float>(x - i);
  if (i >= n) i -= n;
  if (i >= n) i = n - 1;  // t rounded up to 1
  i0 = i;
  i1 = i + 1 == n ? 0 : i + 1;
}

// Wraps a level-0 texel coordinate to the tile: (u + 0.5) / n in [0, 1).
inline double to_tile(double u, double inv_n) {
  double t = (u + 0.5) * inv_n;
  if (!(std::fabs(t) < 1e15)) return 0.0;  // NaN, infinity, or too large to carry a fraction
  t -= std::floor(t);
  return t < 1.0 ? t : 0.0;
}

// log2 of x > 1, within 1.5e-4: exponent from the bits, a cubic for the mantissa (exact at powers
// of two, so a footprint of 2^k selects level k alone). std::log2 is a library call, and the
// blend weight between two levels needs no more precision than this.
inline double fast_log2(double x) {
  const auto bits = std::bit_cast<std::uint64_t>(x);
  const int e = static_cast<int>((bits >> 52) & 0x7ff) - 1023;
  const double m =
      std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull) - 1.0;
  // Least-squares quartic through (0, 0) and (1, 1).
  return e + m * (1.4380732454 + m * (-0.6747666626 + m * (0.3170007211 - m * 0.0803073039)));
}

}  // namespace

[[gnu::always_inline]] inline void Texture::bilinear(int level, double tx, double ty,
                                                     float bgr[3]) const {
  const Image& img = levels_[static_cast<std::size_t>(level)];
  int x0, x1, y0, y1;
  float fx, fy;
  level_coordinate(tx, img.width(), x0, x1, fx);
  level_coordinate(ty, img.height(), y0, y1, fy);
  const std::uint8_t* r0 = img.row(y0);
  const std::uint8_t* r1 = img.row(y1);
  const std::uint8_t* a = r0 + x0 * 3;
  const std::uint8_t* b = r0 + x1 * 3;
  const std::uint8_t* c = r1 + x0 * 3;
  const std::uint8_t* d = r1 + x1 * 3;
  const float w11 = fx * fy;
  const float w10 = fx - w11;         // fx (1 - fy)
  const float w01 = fy - w11;         // (1 - fx) fy
  const float w00 = 1.0f - fx - w01;  // (1 - fx)(1 - fy)
  for (int k = 0; k < 3; ++k) {
    bgr[k] = w00 * a[k] + w10 * b[k] + w01 * c[k] + w11 * d[k];
  }
}

void Texture::sample(double u, double v, double footprint, float bgr[3]) const {
  const double tx = to_tile(u, inv_width_);
  const double ty = to_tile(v, inv_height_);
  const int last = static_cast<int>(levels_.size()) - 1;
  if (!(footprint > 1.0) || last == 0) {
    bilinear(0, tx, ty, bgr);
    return;
  }
  const double lod = fast_log2(footprint);
  if (lod >= last) {
    bilinear(last, tx, ty, bgr);
    return;
  }
  const int l0 = static_cast<int>(lod);
  const float t = static_cast<float>(lod - l0);
  bilinear(l0, tx, ty, bgr);
  if (t <= 0.0f) return;
  float upper[3];
  bilinear(l0 + 1, tx, ty, upper);
  for (int k = 0; k < 3; ++k) bgr[k] += (upper[k] - bgr[k]) * t;
}

// ---------------------------------------------------------------------------------------------
// Search folders and the library

TextureSearch default_texture_search() {
  TextureSearch s;
  if (const char* env = std::getenv("LANDSIGHT_TEXTURES"); env != nullptr && *env != '\0') {
    // A ':'-separated list, like PATH.
    std::string_view rest(env);
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const std::string_view part = rest.substr(0, colon);
      if (!part.empty()) s.folders.emplace_back(std::string(part));
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
#ifdef LANDSIGHT_SOURCE_DIR
  s.folders.emplace_back(std::filesystem::path(LANDSIGHT_SOURCE_DIR) / "textures");
#endif
  const std::pair<const char*, const char*> packages[] = {
      {"skimage/", "/usr/lib/python3/dist-packages/skimage/data"},
      {"gimp/", "/usr/share/gimp/2.0/patterns"},
  };
  for (const auto& [prefix, folder] : packages) {
    std::error_code ec;
    if (std::filesystem::is_directory(folder, ec)) s.package_folders.push_back({prefix, folder});
  }
  return s;
}

TextureLibrary::TextureLibrary(TextureSearch search, std::uint64_t seed)
    : search_(std::move(search)), seed_(seed) {
  require(search_.procedural_size >= 16 && search_.procedural_size <= 8192, [&] {
    return "TextureSearch::procedural_size " + std::to_string(search_.procedural_size) +
           " is out of range (16 to 8192)";
  });
}

namespace {

// The photograph's file in the search folders, or empty when none holds it.
std::filesystem::path find_photo(const TextureSearch& search, const std::string& photo) {
  std::error_code ec;
  for (const auto& folder : search.folders) {
    const auto path = folder / photo;
    if (std::filesystem::exists(path, ec)) return path;
  }
  for (const auto& pf : search.package_folders) {
    if (photo.rfind(pf.prefix, 0) != 0) continue;
    const auto path = pf.folder / photo.substr(pf.prefix.size());
    if (std::filesystem::exists(path, ec)) return path;
  }
  return {};
}

// FNV-1a: a platform-independent per-name seed, so entries sharing a family differ.
std::uint64_t name_hash(std::string_view name) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

const Texture& TextureLibrary::get(std::string_view name) {
  if (auto it = cache_.find(name); it != cache_.end()) return *it->second;
  const CatalogueEntry& entry = catalogue_entry(name);
  std::string source;
  Image pixels;
  std::string why;
  if (search_.procedural_only) {
    why = "";
  } else if (entry.photo.empty()) {
    why = " (no photo in the catalogue)";
  } else if (const auto path = find_photo(search_, entry.photo); !path.empty()) {
    try {
      pixels = read_photo(path);
    } catch (const Error& e) {
      throw Error("texture '" + entry.name + "': " + e.what());
    }
    source = "photo:" + path.string();
  } else {
    why = " (photo " + entry.photo + " not found";
    if (search_.folders.empty() && search_.package_folders.empty()) {
      why += ": no search folders";
    } else {
      why += " in";
      for (const auto& f : search_.folders) why.append(" ").append(f.string());
      for (const auto& pf : search_.package_folders) why.append(" ").append(pf.folder.string());
    }
    why += "; run scripts/fetch-textures.sh)";
  }
  if (source.empty()) {
    pixels = procedural_texture(entry.procedural, search_.procedural_size,
                                seed_ ^ name_hash(entry.name));
    source = "procedural:" + entry.procedural + why;
  }
  auto texture = std::make_unique<Texture>(std::move(pixels), entry.name, std::move(source));
  const Texture& ref = *texture;
  cache_.emplace(entry.name, std::move(texture));
  return ref;
}

std::map<std::string, std::string> TextureLibrary::sources() const {
  std::map<std::string, std::string> out;
  for (const auto& [name, texture] : cache_) out.emplace(name, texture->source());
  return out;
}

}  // namespace landsight::synth
