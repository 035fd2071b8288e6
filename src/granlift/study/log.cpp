#include "granlift/study/log.hpp"

#include <cstdio>
#include <exception>

#include "granlift/io/atomic_file.hpp"

namespace granlift::study {

StudyLog::~StudyLog() {
  try {
    flush();
  } catch (const std::exception &) {
    // a destructor must not throw; the lines were on stderr anyway
  }
}

void StudyLog::line(const std::string &text) {
  if (echo_)
    std::fprintf(stderr, "%s\n", text.c_str());
  text_ += text;
  text_ += '\n';
}

void StudyLog::flush() {
  if (!file_.empty())
    write_file_atomic(file_, text_);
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
}

} // namespace granlift::study
