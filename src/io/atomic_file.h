// Atomic file output: the content is written to a temporary file in the destination's folder
// and renamed over the destination only once it is complete, so a failure (an error half-way,
// a full disk, a crash) never leaves a half-written output behind. rename() within one folder
// is atomic on POSIX file systems, which is why the temporary lives next to the destination.
#pragma once

#include <filesystem>
#include <string_view>

namespace landsight::io {

// Writes `content` to `path` atomically. Throws Error naming the path on any failure; the
// temporary file is removed in that case.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

// The temporary name used for `path`: a hidden file in the same folder with a per-process,
// per-call suffix (".<name>.tmp-<pid>-<n>"). Exposed so tests can check nothing is left over.
std::filesystem::path temporary_path_for(const std::filesystem::path& path);

}  // namespace landsight::io
