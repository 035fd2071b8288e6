#pragma once
// The engine's time series, `series.csv`: one row per output interval (issue columns fixed).
#include <cstdio>
#include <filesystem>
#include <string>

namespace granlift {

class Simulation;

inline constexpr const char *kSeriesHeader =
    "step,time_s,kinetic_J,rotational_J,contacts,cylinder_fx_N,cylinder_fy_N,cylinder_fz_N,"
    "bottom_fx_N,bottom_fz_N";

// One row for the current state of `sim`; the bottom columns are wall 0's force.
std::string series_row(const Simulation &sim);

} // namespace granlift
