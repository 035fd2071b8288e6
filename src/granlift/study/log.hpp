#pragma once
// A run's log (spdlog): every line goes to stderr (when echoing) and is appended to log.txt in
// the run folder as it is written, so that a run cut short leaves its log behind and a resumed
// run continues the same file.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>

namespace granlift::study {

class StudyLog {
public:
  // `file` empty: no log file; else lines are appended to it (created if missing). `echo`: also
  // print every line on stderr.
  explicit StudyLog(const std::filesystem::path &file = {}, bool echo = true);
  ~StudyLog();
  StudyLog(const StudyLog &) = delete;
  StudyLog &operator=(const StudyLog &) = delete;

  void line(const std::string &text);
  template <class... Args> void print(fmt::format_string<Args...> f, Args &&...args) {
    line(fmt::format(f, std::forward<Args>(args)...));
  }
  void warn(const std::string &text) { line("warning: " + text); }
  // Into the log file only (e.g. an error that the caller prints anyway).
  void record(const std::string &text);
  // Every line is flushed as it is written; this is for the lines of other writers to stderr.
  void flush();
  // Where Progress lines are also recorded (study/progress_file.hpp); empty: nowhere.
  void set_progress_file(std::filesystem::path file) { progress_file_ = std::move(file); }
  const std::filesystem::path &progress_file() const { return progress_file_; }

private:
  struct Loggers;
  std::unique_ptr<Loggers> loggers_;
  std::filesystem::path progress_file_;
};

std::string format_duration(double seconds);

// Progress of a long phase with an estimate of the time left, at most every `interval` s.
class Progress {
public:
  Progress(StudyLog &log, std::string label, std::int64_t total, double interval = 10.0);
  // A line if `interval` has passed since the last one (or at the end): "label: done / total
  // (x %), elapsed, about y left" plus `extra`; the same in the log's progress file, if any.
  void update(std::int64_t done, const std::string &extra = {});
  // Counted from `done` on (a resumed run): the estimate uses this session's rate only.
  void starting_at(std::int64_t done) { start_ = done; }
  double elapsed() const;

private:
  using clock = std::chrono::steady_clock;
  StudyLog &log_;
  std::string label_;
  std::int64_t total_, start_ = 0;
  double interval_;
  clock::time_point t0_, last_;
};

} // namespace granlift::study
