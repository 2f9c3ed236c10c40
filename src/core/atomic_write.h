// Atomic file output for the core library (standard library only, so it builds for a board).
//
// The content goes to a temporary file in the destination's folder, which is renamed over the
// destination only once it is completely written and closed: a failure half-way (an exception,
// a full disk, a crash) never leaves a half-written file under the destination's name, and an
// existing destination is replaced only on success. rename() within one folder is atomic on
// POSIX file systems, which is why the temporary lives next to the destination.
// Where POSIX is available the file is fsync'ed before the rename (elsewhere the standard
// library has no way to ask for it, and after a power loss the new name could point at data
// the disk had not stored yet). The one atomic writer of the project: src/io uses it too.
#pragma once

#include <filesystem>
#include <string_view>

namespace landsight {

// Writes `content` to `path` atomically. Throws Error naming the path on any failure (empty
// path, a folder, a missing destination folder, an I/O error); the temporary is removed then.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

// The temporary name used for `path`: a hidden file in the same folder,
// ".<name>.tmp-<token>-<n>" (token: random per process, n: per call). Exposed so tests can
// check that nothing is left behind (every temporary of `path` starts with
// temporary_prefix_for(path)).
std::filesystem::path temporary_path_for(const std::filesystem::path& path);
std::string temporary_prefix_for(const std::filesystem::path& path);

}  // namespace landsight
