#pragma once
// A record (core/record.hpp) as CSV text: a header of its field names, each with its unit
// after an underscore (time_s, drag_N), then one line per entry; integers as they are,
// doubles with 10 significant digits.
#include <cstddef>
#include <string>
#include <type_traits>

#include <fmt/format.h>

#include "granlift/core/record.hpp"

namespace granlift {

template <class R> std::string record_csv_text(const R &r) {
  std::string text;
  for_each_field(r, [&](const FieldInfo &f, const auto &) {
    if (!text.empty())
      text += ',';
    text += f.unit[0] ? fmt::format("{}_{}", f.name, f.unit) : std::string(f.name);
  });
  text += '\n';
  const std::size_t n = r.size();
  for (std::size_t k = 0; k < n; ++k) {
    bool first = true;
    for_each_field(r, [&](const FieldInfo &, const auto &v) {
      if (!first)
        text += ',';
      first = false;
      if constexpr (std::is_floating_point_v<typename std::decay_t<decltype(v)>::value_type>)
        text += fmt::format("{:.10g}", v[k]);
      else
        text += fmt::format("{}", v[k]);
    });
    text += '\n';
  }
  return text;
}

} // namespace granlift
