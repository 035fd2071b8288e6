#include "granlift/io/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <regex>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include "granlift/io/errors.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;

// The folder cannot take a file at all: the output folder the user named is unusable.
bool folder_unusable(int err) {
  return err == EACCES || err == EPERM || err == EROFS || err == ENOENT || err == ENOTDIR ||
         err == EISDIR;
}

[[noreturn]] void throw_write_error(const fs::path &file, std::string_view what, int err) {
  const std::string message = fmt::format("cannot write '{}': {}: {}", file.string(), what,
                                          std::error_code(err, std::generic_category()).message());
  if (folder_unusable(err))
    throw InputError(message);
  throw OutputError(message);
}

// Makes a rename in `dir` survive a crash; errors are ignored (the rename itself has been done).
void sync_folder(const fs::path &dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    return;
  ::fsync(fd);
  ::close(fd);
}

} // namespace

void write_file_atomic(const fs::path &file, std::string_view bytes) {
  TemporaryFile tmp(file);
  detail::write_all(tmp.fd(), bytes, file);
  tmp.commit();
}

TemporaryFile::TemporaryFile(const fs::path &target) : target_(target) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = target.parent_path();
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    path_ = dir / fmt::format(".{}.tmp.{}.{}", target.filename().string(), ::getpid(), counter++);
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST)
      break;
  }
  if (fd_ < 0) {
    const int err = errno;
    throw_write_error(
        target,
        fmt::format("cannot create a file in '{}'", dir.empty() ? std::string(".") : dir.string()),
        err);
  }
}

TemporaryFile::~TemporaryFile() {
  if (fd_ >= 0)
    ::close(fd_);
  if (!committed_)
    ::unlink(path_.c_str());
}

void TemporaryFile::commit() {
  // Without fsync a crash soon after the rename can leave an empty file under the final name;
  // a delayed write error (NFS, a full thin volume) also only shows here or at close.
  if (::fsync(fd_) != 0)
    throw_write_error(target_, "fsync failed", errno);
  const int closed = ::close(fd_);
  fd_ = -1;
  if (closed != 0)
    throw_write_error(target_, "close failed", errno);
  if (::rename(path_.c_str(), target_.c_str()) != 0)
    throw_write_error(target_, "rename failed", errno);
  committed_ = true;
  sync_folder(target_.parent_path());
}

std::optional<std::string> temporary_target(const std::string &filename) {
  // The name TemporaryFile gives: ".NAME.tmp.PID.N".
  static const std::regex scheme(R"(^\.(.+)\.tmp\.[0-9]+\.[0-9]+$)");
  std::smatch m;
  if (std::regex_match(filename, m, scheme))
    return m[1].str();
  return std::nullopt;
}

void remove_temporaries(const fs::path &dir,
                        const std::function<bool(const std::string &target)> &ours) {
  std::error_code ec;
  std::vector<fs::path> found;
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const auto target = temporary_target(it->path().filename().string());
    if (target && it->is_regular_file(ec) && ours(*target))
      found.push_back(it->path());
  }
  for (const fs::path &p : found)
    fs::remove(p, ec);
}

namespace detail {

void write_all(int fd, std::string_view bytes, const fs::path &file) {
  const char *data = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR)
        continue;
      throw_write_error(file, "write failed", errno);
    }
    if (n == 0)
      throw_write_error(file, "write failed", EIO); // no progress: never loop forever
    data += n;
    left -= static_cast<std::size_t>(n);
  }
}

} // namespace detail

} // namespace granlift
