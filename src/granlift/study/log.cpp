#include "granlift/study/log.hpp"

#include "granlift/study/progress_file.hpp"

#include <spdlog/logger.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <cstdio>
#include <stdexcept>

namespace granlift::study {

// `all` writes to stderr and the file, `file_only` to the file (both empty of sinks when there
// is neither). Lines are written as they are, flushed at once.
struct StudyLog::Loggers {
  std::shared_ptr<spdlog::logger> all, file_only;
};

namespace {
std::shared_ptr<spdlog::logger> make_logger(std::vector<spdlog::sink_ptr> sinks) {
  auto logger = std::make_shared<spdlog::logger>("granlift", sinks.begin(), sinks.end());
  logger->set_pattern("%v");
  logger->set_level(spdlog::level::info);
  logger->flush_on(spdlog::level::info);
  return logger;
}
} // namespace

StudyLog::StudyLog(const std::filesystem::path &file, bool echo) : loggers_(new Loggers) {
  std::vector<spdlog::sink_ptr> all, file_only;
  if (echo)
    all.push_back(std::make_shared<spdlog::sinks::stderr_sink_mt>());
  if (!file.empty()) {
    try {
      auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string(), false);
      all.push_back(sink);
      file_only.push_back(sink);
    } catch (const spdlog::spdlog_ex &e) {
      throw std::runtime_error("cannot open the log " + file.string() + ": " + e.what());
    }
  }
  loggers_->all = make_logger(all);
  loggers_->file_only = make_logger(file_only);
}

StudyLog::~StudyLog() = default;

void StudyLog::line(const std::string &text) { loggers_->all->info(text); }

void StudyLog::record(const std::string &text) { loggers_->file_only->info(text); }

void StudyLog::flush() {
  loggers_->all->flush();
  std::fflush(stderr);
}

std::string format_duration(double s) {
  if (s < 120)
    return fmt::format("{:.0f} s", s);
  if (s < 7200)
    return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

Progress::Progress(StudyLog &log, std::string label, std::int64_t total, double interval)
    : log_(log), label_(std::move(label)), total_(total), interval_(interval), t0_(clock::now()),
      last_(t0_) {}

double Progress::elapsed() const {
  return std::chrono::duration<double>(clock::now() - t0_).count();
}

void Progress::update(std::int64_t done, const std::string &extra) {
  const auto now = clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_ && done < total_)
    return;
  last_ = now;
  const double el = elapsed();
  const double left =
      done > start_ ? el * double(total_ - done) / double(done - start_) : 0.0;
  log_.print("  {}: {} / {} ({:.1f} %), elapsed {}, about {} left{}", label_, done, total_,
             total_ > 0 ? 100.0 * double(done) / double(total_) : 100.0, format_duration(el),
             format_duration(left), extra.empty() ? "" : ", " + extra);
  if (!log_.progress_file().empty())
    write_progress(log_.progress_file(), {label_, done, total_, el, left});
}

} // namespace granlift::study
