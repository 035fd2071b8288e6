#pragma once
// The engine's state (SimulationState) in an Archive, entry names prefixed with `prefix`:
// what a checkpoint stores to continue a run bitwise.
#include <string>

#include "granlift/io/archive.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

void put_state(Archive &a, const std::string &prefix, const SimulationState &s);
// Throws std::runtime_error naming the entry when one is missing or has the wrong type or
// length (the Simulation constructor checks the rest).
SimulationState get_state(const Archive &a, const std::string &prefix);

} // namespace granlift
