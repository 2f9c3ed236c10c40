// The scene files built into landsight (scenes/*.toml, embedded at build time), and resolving
// what a user names on the command line: a file, a folder of scene files, or a built-in scene.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/embedded_files.h"
#include "synth/scene.h"

namespace landsight {
std::span<const EmbeddedFile> landsight_embedded_scenes();
}

namespace landsight::synth {

struct NamedScene {
  Scene scene;
  std::string origin;  // file path, or "builtin:scenes/outdoor/01-meadow-cars.toml"
  std::string text;    // the TOML text
};

// The built-in scenes of the evaluation: scenes/outdoor/*.toml and scenes/indoor/*.toml (not
// the demo), in path order.
std::vector<NamedScene> builtin_evaluation_scenes();
// The two hard scenes kept out of the evaluation set (scenes/hard/*.toml: weakly textured
// obstacles on a strongly textured ground), which the defaults experiment measures beside it.
std::vector<NamedScene> builtin_hard_scenes();
// A built-in scene by name ("demo", "meadow-cars") or path ("scenes/outdoor/01-meadow-cars.toml",
// "outdoor/01-meadow-cars"). Throws Error listing the built-in names when there is none.
NamedScene builtin_scene(std::string_view name);
// `what`: an existing file (a scene), an existing folder (its scene files, scene_files()), or a
// built-in scene's name. Throws Error naming `what` otherwise.
std::vector<NamedScene> resolve_scenes(std::string_view what);

}  // namespace landsight::synth
