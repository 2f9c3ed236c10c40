#include "core/atomic_write.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <system_error>

#include "landsight/error.h"

#if __has_include(<unistd.h>)
#include <unistd.h>
#define LANDSIGHT_HAVE_FSYNC 1
#endif

namespace landsight {
namespace {

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// Removes the temporary unless released: every early exit (exception included) cleans up.
class TemporaryGuard {
 public:
  explicit TemporaryGuard(std::filesystem::path path) : path_(std::move(path)) {}
  ~TemporaryGuard() {
    if (file_ != nullptr) std::fclose(file_);
    if (!released_) {
      std::error_code ignored;
      std::filesystem::remove(path_, ignored);
    }
  }
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;
  void set_file(std::FILE* file) { file_ = file; }
  // Closes the file; returns false (errno set) when the final flush failed.
  bool close() {
    std::FILE* f = file_;
    file_ = nullptr;
    return std::fclose(f) == 0;
  }
  void release() { released_ = true; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  bool released_ = false;
};

// Without getpid() (not standard C++), two processes writing the same destination at once must
// still get different temporaries: a random token per process, drawn once.
const std::string& process_token() {
  static const std::string token = [] {
    std::random_device device;
    const auto value = (static_cast<unsigned long long>(device()) << 32) ^ device();
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", value);
    return std::string(text);
  }();
  return token;
}

}  // namespace

std::string temporary_prefix_for(const std::filesystem::path& path) {
  std::string name(1, '.');
  name.append(path.filename().string());
  name.append(".tmp-");
  return name;
}

std::filesystem::path temporary_path_for(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::string name = temporary_prefix_for(path);
  name.append(process_token());
  name.push_back('-');
  name.append(std::to_string(counter.fetch_add(1)));
  return path.parent_path() / name;
}

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  const std::string shown = path.string();
  require(!path.empty(), "output path is empty");
  require(path.has_filename(), "output path '" + shown + "' names a folder, not a file");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("cannot write '" + shown + "': it is a folder");
  }
  const std::filesystem::path folder =
      path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(folder, ec)) {
    throw Error("cannot write '" + shown + "': folder '" + folder.string() + "' does not exist");
  }

  const std::filesystem::path tmp = temporary_path_for(path);
  // "x" (C11, exclusive create): never clobber a file that happens to have the temporary's name.
  errno = 0;
  std::FILE* file = std::fopen(tmp.string().c_str(), "wbx");
  if (file == nullptr) {
    throw Error("cannot write '" + shown + "': " +
                (errno != 0 ? errno_text(errno) : std::string("cannot create a temporary file")));
  }
  TemporaryGuard guard(tmp);
  guard.set_file(file);
  if (!content.empty() && std::fwrite(content.data(), 1, content.size(), file) != content.size()) {
    throw Error("cannot write '" + shown + "': " + errno_text(errno));
  }
#ifdef LANDSIGHT_HAVE_FSYNC
  // On POSIX systems (every board landsight targets) the data reaches the disk before the
  // rename, so a power cut cannot leave the new name pointing at unwritten data.
  if (std::fflush(file) != 0 || (::fsync(::fileno(file)) != 0 && errno != EINVAL)) {
    throw Error("cannot write '" + shown + "': " + errno_text(errno));
  }
#endif
  errno = 0;
  if (!guard.close()) {
    throw Error("cannot write '" + shown + "': " +
                (errno != 0 ? errno_text(errno) : std::string("error closing the file")));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error("cannot write '" + shown + "': " + ec.message());
  guard.release();
}

}  // namespace landsight
