#pragma once
// "Did you mean ...?" for misspelt config keys and CSV columns.
#include <algorithm>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

namespace granlift::detail {

// Levenshtein distance (insertions, deletions and substitutions of one character each cost 1).
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({above + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The candidate nearest to `name`, or an empty view when even the nearest differs in more than
// half its characters: suggesting 'time.dt' for 'steps' would mislead more than it helps.
inline std::string_view nearest_name(std::string_view name,
                                     std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t best_distance = 0;
  for (const std::string_view c : candidates) {
    const std::size_t d = edit_distance(name, c);
    if (best.empty() || d < best_distance) {
      best = c;
      best_distance = d;
    }
  }
  if (best.empty() || 2 * best_distance > std::max(name.size(), best.size())) return {};
  return best;
}

} // namespace granlift::detail
