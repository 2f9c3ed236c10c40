// Options shared by the commands that render synthetic flights (synth, eval, demo).
#pragma once

#include <string>

#include "synth/texture.h"

namespace landsight::cli {

// --textures DIR|procedural: "" = the default search (texture.h), "procedural" = procedural
// patterns only, a folder = searched first. Throws Error for a folder that does not exist.
synth::TextureSearch resolve_texture_search(const std::string& flag);

}  // namespace landsight::cli
