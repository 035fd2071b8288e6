#pragma once
// What a run's protocol does when its box is cut over several parts (domain.hpp): every part
// runs the same protocol with the same calls, the lead part (the first) writes the files, and
// what decides the run's course is decided together. Without a domain (the whole box in one
// process) each of these is the plain thing.
#include <functional>
#include <string>

#include "granlift/domain.hpp"

namespace granlift {

// Whether this process writes the run's files and its log: the whole box, or the first part.
inline bool is_lead(const Domain *d) { return d == nullptr || d->part() == 0; }

// The largest of `v` over the parts, on every part (collective on a part).
int max_over_parts(const Domain *d, int v);

// "2 threads", or on the parts of a decomposed box "3 ranks x 2 threads" (for a run's log).
std::string layout_text(const Domain *d);

// Runs `write` on the lead part only. What it throws there is thrown on every part alike, of
// the same kind (InputError, OutputError, std::invalid_argument, else std::runtime_error) and
// with the same message, so that the parts stop together (collective on a part).
void lead_writes(const Domain *d, const std::function<void()> &write);

} // namespace granlift
