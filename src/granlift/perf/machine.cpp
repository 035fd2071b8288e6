#include "granlift/perf/machine.hpp"

#include <unistd.h>

#include <sys/resource.h>

#include <fstream>

namespace granlift {

std::string machine_description() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0)
      return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) * 1024.0;
}

double rss_bytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  if (!(statm >> pages >> resident))
    return 0.0;
  return resident * double(sysconf(_SC_PAGESIZE));
}

} // namespace granlift
