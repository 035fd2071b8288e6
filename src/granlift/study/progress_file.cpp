#include "granlift/study/progress_file.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

#include "granlift/io/atomic_file.hpp"

namespace granlift::study {

void write_progress(const std::filesystem::path &file, const ProgressRecord &r) {
  const nlohmann::json j = {{"phase", r.phase},         {"done", r.done},
                            {"total", r.total},         {"elapsed_s", r.elapsed_s},
                            {"left_s", r.left_s}};
  write_file_atomic(file, j.dump() + "\n");
}

std::optional<ProgressRecord> read_progress(const std::filesystem::path &file) {
  std::ifstream in(file);
  if (!in)
    return std::nullopt;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  try {
    ProgressRecord r;
    r.phase = j.at("phase").get<std::string>();
    r.done = j.at("done").get<std::int64_t>();
    r.total = j.at("total").get<std::int64_t>();
    r.elapsed_s = j.at("elapsed_s").get<double>();
    r.left_s = j.at("left_s").get<double>();
    return r;
  } catch (const nlohmann::json::exception &) {
    return std::nullopt;
  }
}

} // namespace granlift::study
