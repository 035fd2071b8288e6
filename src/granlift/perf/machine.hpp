#pragma once
// What a benchmark report says of the machine and of the process that ran it.
#include <string>

namespace granlift {

// The CPU's model name from /proc/cpuinfo ("unknown CPU" where there is none).
std::string machine_description();

// The process's peak resident set size so far [bytes].
double peak_rss_bytes();
// Its resident set size now [bytes] (/proc/self/statm; 0 where there is none).
double rss_bytes();

} // namespace granlift
