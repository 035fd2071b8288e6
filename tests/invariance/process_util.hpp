#pragma once
// Running the granlift binary from a test as a user would: spawn it with its output in a log
// file, wait for it or for a condition, kill it; files read whole; summaries without their
// wall-clock entries. For the tests of killed and resumed runs and campaigns.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

extern char **environ;

namespace granlift::test {

namespace fs = std::filesystem;

inline std::string read(const fs::path &p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// granlift with `args`, output to `log`; returns the pid.
inline pid_t spawn(const std::vector<std::string> &args, const fs::path &log) {
  std::vector<std::string> all = {GRANLIFT_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char *> argv;
  for (std::string &a : all)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  EXPECT_EQ(rc, 0) << "cannot start " << GRANLIFT_BINARY;
  return pid;
}

// Exit status (128 + signal for a signal).
inline int wait_for(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  if (WIFSIGNALED(st))
    return 128 + WTERMSIG(st);
  return WEXITSTATUS(st);
}

inline int run(const std::vector<std::string> &args, const fs::path &log) {
  return wait_for(spawn(args, log));
}

inline bool running(pid_t pid) {
  int st = 0;
  return waitpid(pid, &st, WNOHANG) == 0;
}

// Wait until `pred` holds or the process ended; false if it ended first (it is reaped then,
// and its status is lost: the caller fails the test).
template <class Pred> inline bool wait_until(pid_t pid, Pred &&pred) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!pred()) {
    if (!running(pid))
      return false;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::minutes(5))
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// summary.json less what depends on the machine's speed.
inline nlohmann::json without_timing(nlohmann::json j) {
  for (const char *k :
       {"wall_s", "drive_wall_s", "particle_steps_per_s", "drive_particle_steps_per_s"})
    j.erase(k);
  return j;
}

} // namespace granlift::test
