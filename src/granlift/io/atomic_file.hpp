#pragma once
// Atomic replacement of a file. The content goes to a temporary file beside it (in the same
// folder: rename is atomic only within one file system), named ".NAME.tmp.PID.N", which is
// flushed to disk (fsync) and renamed over NAME; readers see the old content or the new, never
// a part. Every output file of the project is written this way (text by write_file_atomic,
// HDF5 by h5::write_atomic), so a write killed midway leaves at most such a temporary file,
// which a resumed run removes (remove_temporaries, through prepare_run_folder).
//
// On failure the temporary file is removed, the previous file is left as it was, and the error
// names the file and the system's reason:
//   InputError  when the folder is not usable (missing, not a folder, read-only, no
//               permission: EACCES, EPERM, EROFS, ENOENT, ENOTDIR, EISDIR), the user's choice
//               of output folder;
//   OutputError when the write itself fails (ENOSPC, EDQUOT, EFBIG, EIO, ...), e.g.
//               "cannot write 'out/forces.csv': write failed: No space left on device".
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace granlift {

// Write `bytes` to `file` atomically.
void write_file_atomic(const std::filesystem::path &file, std::string_view bytes);

// The temporary file of one atomic write of `target`: created empty and exclusively by the
// constructor (a fresh name for every write, also for writes of one file from several
// threads), removed by the destructor unless commit() has renamed it over the target.
class TemporaryFile {
public:
  explicit TemporaryFile(const std::filesystem::path &target);
  TemporaryFile(const TemporaryFile &) = delete;
  TemporaryFile &operator=(const TemporaryFile &) = delete;
  ~TemporaryFile();

  const std::filesystem::path &path() const { return path_; }
  // The descriptor open for writing on path() (-1 once committed).
  int fd() const { return fd_; }
  // Flush the file to disk, close it, rename it over the target and flush the folder. Content
  // written to path() by other means (another descriptor, a library) is flushed with it.
  void commit();

private:
  std::filesystem::path target_, path_;
  int fd_ = -1;
  bool committed_ = false;
};

// NAME, if `filename` is the name of a temporary file of an atomic write of NAME.
std::optional<std::string> temporary_target(const std::string &filename);

// Remove the temporary files that atomic writes killed midway left in `dir` (not deeper): those
// whose target name `ours` accepts. A file that cannot be removed stays; nothing is reported.
void remove_temporaries(const std::filesystem::path &dir,
                        const std::function<bool(const std::string &target)> &ours);

namespace detail {
// Write all of `bytes` to the open descriptor `fd` (retrying short writes and EINTR); throws
// OutputError naming `file` and the system's reason on the first failed write. The building
// block of write_file_atomic, tested on /dev/full (ENOSPC).
void write_all(int fd, std::string_view bytes, const std::filesystem::path &file);
} // namespace detail

} // namespace granlift
