#include "io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "landsight/error.h"

namespace landsight::io {
namespace {

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// Removes the temporary unless released: every early exit (exception included) cleans up.
class TemporaryGuard {
 public:
  explicit TemporaryGuard(std::filesystem::path path) : path_(std::move(path)) {}
  ~TemporaryGuard() {
    if (!released_) {
      std::error_code ignored;
      std::filesystem::remove(path_, ignored);
    }
  }
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;
  void release() { released_ = true; }

 private:
  std::filesystem::path path_;
  bool released_ = false;
};

}  // namespace

std::filesystem::path temporary_path_for(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  // Built with append(): GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
  std::string name(1, '.');
  name.append(path.filename().string());
  name.append(".tmp-");
  name.append(std::to_string(static_cast<long>(::getpid())));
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
  // O_EXCL: never clobber a file that happens to have the temporary's name.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    throw Error("cannot write '" + shown + "': " + errno_text(errno));
  }
  TemporaryGuard guard(tmp);
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw Error("cannot write '" + shown + "': " + errno_text(err));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  // fsync before rename: otherwise a crash could leave the new name pointing at empty data.
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const int err = errno;
    ::close(fd);
    throw Error("cannot write '" + shown + "': " + errno_text(err));
  }
  if (::close(fd) != 0) {
    throw Error("cannot write '" + shown + "': " + errno_text(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    throw Error("cannot write '" + shown + "': " + errno_text(errno));
  }
  guard.release();
}

}  // namespace landsight::io
