// Atomic writes (io/atomic_file.hpp): the one temporary-name scheme, the errors of a write that
// fails (an unusable folder, a full disk) keeping the previous file, and the temporaries that
// a resumed run removes.
#include "granlift/io/atomic_file.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <sys/resource.h>
#include <unistd.h>

#include "granlift/io/errors.hpp"
#include "granlift/io/h5.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

// Substring check with both strings in the failure message (gtest alone, no gmock).
::testing::AssertionResult contains(const std::string &text, const std::string &part) {
  if (text.find(part) != std::string::npos)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

// A fresh folder per test (tests/temp_dir.hpp), prefixed with this file's name.
class TempDir : public granlift_test::TempDir {
public:
  TempDir() : granlift_test::TempDir("atomic") {}
};

std::string read_text(const fs::path &file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFile : public ::testing::Test {
protected:
  TempDir dir;
};

TEST_F(AtomicFile, WritesLeaveNoTemporaryFileBehind) {
  write_file_atomic(dir.path() / "notes.txt", "first\n");
  write_file_atomic(dir.path() / "notes.txt", "second\n");
  EXPECT_EQ(read_text(dir.path() / "notes.txt"), "second\n");
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"notes.txt"}));
}

TEST_F(AtomicFile, TheTemporaryFileLiesBesideTheTargetUnderTheOneScheme) {
  const fs::path target = dir.path() / "forces.csv";
  {
    TemporaryFile tmp(target);
    EXPECT_EQ(tmp.path().parent_path(), dir.path());
    const std::string name = tmp.path().filename();
    EXPECT_EQ(name.rfind(fmt::format(".forces.csv.tmp.{}.", ::getpid()), 0), 0u) << name;
    EXPECT_EQ(temporary_target(tmp.path().filename()), "forces.csv");
    EXPECT_TRUE(fs::exists(tmp.path()));
    TemporaryFile other(target); // a second write of the same file gets its own name
    EXPECT_NE(other.path(), tmp.path());
  }
  // Not committed: removed, and the target never appeared.
  EXPECT_TRUE(dir.entries().empty());
}

TEST_F(AtomicFile, TheHdf5WriterUsesTheSameScheme) {
  const fs::path target = dir.path() / "fields.h5";
  std::vector<std::string> during;
  h5::write_atomic(target, [&](const h5::File &f) {
    during = dir.entries();
    h5::write<double>(f, "x", std::vector<double>{1, 2, 3});
  });
  ASSERT_EQ(during.size(), 1u);
  EXPECT_EQ(temporary_target(during[0]), "fields.h5");
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"fields.h5"}));
  EXPECT_EQ(h5::read<double>(h5::File::open_read(target), "x"), (std::vector<double>{1, 2, 3}));
  // A fill that fails removes its temporary file and leaves the previous file.
  EXPECT_THROW(
      h5::write_atomic(target, [](const h5::File &) { throw std::runtime_error("disk full"); }),
      std::runtime_error);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"fields.h5"}));
  EXPECT_EQ(h5::read<double>(h5::File::open_read(target), "x").size(), 3u);
}

TEST(TemporaryTarget, NamesTheTargetOfATemporaryAndNothingElse) {
  EXPECT_EQ(temporary_target(".log.txt.tmp.30109.4"), "log.txt");
  EXPECT_EQ(temporary_target(".checkpoint.h5.tmp.7.0"), "checkpoint.h5");
  EXPECT_EQ(temporary_target("..hidden.tmp.1.2"), ".hidden");
  for (const char *name : {"log.txt", ".log.txt", "notes.tmp", ".log.txt.tmp.1", ".log.txt.tmp.a.2",
                           "log.txt.tmp.1.2", "checkpoint.h5.tmp30109", ".tmp.1.2"})
    EXPECT_EQ(temporary_target(name), std::nullopt) << name;
}

TEST_F(AtomicFile, RemoveTemporariesRemovesThoseOfTheNamedTargetsOnly) {
  for (const char *name : {".a.csv.tmp.1.2", ".b.csv.tmp.3.4", "a.csv", ".a.csv", "notes.tmp"})
    std::ofstream(dir.path() / name) << "x";
  fs::create_directory(dir.path() / "sub");
  std::ofstream(dir.path() / "sub" / ".a.csv.tmp.5.6") << "x";
  fs::create_directory(dir.path() / ".a.csv.tmp.7.8"); // a folder named like one stays
  remove_temporaries(dir.path(), [](const std::string &target) { return target == "a.csv"; });
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{".a.csv", ".a.csv.tmp.7.8", ".b.csv.tmp.3.4",
                                                     "a.csv", "notes.tmp", "sub"}));
  EXPECT_TRUE(fs::exists(dir.path() / "sub" / ".a.csv.tmp.5.6"));
}

TEST_F(AtomicFile, WriteIntoAMissingFolderIsAnInputErrorNamingTheFile) {
  const fs::path f = dir.path() / "no" / "such" / "out.csv";
  try {
    write_file_atomic(f, "text");
    FAIL() << "no error for a missing folder";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), "cannot write '" + f.string() + "'"));
    EXPECT_TRUE(contains(std::string(e.what()), "No such file or directory"));
  }
  EXPECT_TRUE(dir.entries().empty());
}

// A folder that takes no new files (here /proc: creating a file fails even for root).
TEST_F(AtomicFile, WriteIntoAFolderThatTakesNoFilesIsAnInputError) {
  if (!fs::is_directory("/proc/self"))
    GTEST_SKIP() << "no /proc";
  try {
    write_file_atomic("/proc/granlift_test.txt", "text");
    FAIL() << "no error for /proc";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), "cannot write '/proc/granlift_test.txt'"));
  }
}

TEST_F(AtomicFile, WriteIntoAReadOnlyFolderIsAnInputErrorAndKeepsThePreviousFile) {
  if (::geteuid() == 0)
    GTEST_SKIP() << "root writes into read-only folders";
  const fs::path f = dir.path() / "ro" / "notes.txt";
  fs::create_directory(dir.path() / "ro");
  write_file_atomic(f, "old\n");
  fs::permissions(dir.path() / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  try {
    write_file_atomic(f, "new\n");
    ADD_FAILURE() << "no error for a read-only folder";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), "Permission denied"));
  }
  fs::permissions(dir.path() / "ro", fs::perms::owner_all);
  EXPECT_EQ(read_text(f), "old\n");
}

// /dev/full fails every write with ENOSPC: what a full disk does.
TEST(WriteAll, AFullDiskIsAnOutputErrorNamingTheFileAndTheReason) {
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  if (fd < 0)
    GTEST_SKIP() << "no /dev/full";
  try {
    detail::write_all(fd, std::string(10000, 'x'), "out/forces.csv");
    ADD_FAILURE() << "no error on /dev/full";
  } catch (const OutputError &e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write 'out/forces.csv': write failed: No space left on device");
  }
  ::close(fd);
}

TEST(WriteAll, WritesEveryByteToAnOpenFile) {
  TempDir dir;
  const fs::path f = dir.path() / "a.bin";
  const int fd = ::open(f.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  std::string bytes(3 << 20, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = char(i * 7919 % 251);
  detail::write_all(fd, bytes, f);
  ::close(fd);
  EXPECT_EQ(read_text(f), bytes);
}

TEST_F(AtomicFile, WriteOntoAFolderFailsAndRemovesItsTemporaryFile) {
  fs::create_directory(dir.path() / "taken");
  EXPECT_THROW(write_file_atomic(dir.path() / "taken", "text"), std::runtime_error);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"taken"}));
}

// A file-size limit fails write() with EFBIG the way a full disk fails it with ENOSPC.
TEST_F(AtomicFile, FailedWriteThrowsAndKeepsThePreviousFile) {
  const fs::path f = dir.path() / "notes.txt";
  write_file_atomic(f, "old\n");
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  rlimit small = saved;
  small.rlim_cur = 4096;
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  try {
    write_file_atomic(f, std::string(64 * 1024, 'x'));
  } catch (const OutputError &e) {
    threw = true;
    EXPECT_TRUE(contains(std::string(e.what()), "cannot write '" + f.string() + "'"));
    EXPECT_TRUE(contains(std::string(e.what()), "File too large"));
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(threw);
  EXPECT_EQ(read_text(f), "old\n");
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"notes.txt"}));
}

} // namespace
} // namespace granlift
