#include "granlift/neighbor/contact_state.hpp"

#include <algorithm>

namespace granlift {

void ContactState::reset(std::size_t m) {
  std::vector<double> *arrays[std::tuple_size_v<decltype(Fields<ContactState>::all)>];
  std::size_t k = 0;
  for_each_field(*this, [&](const FieldInfo &, std::vector<double> &v) {
    resize_for_overwrite(v, m);
    arrays[k++] = &v;
  });
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < k; ++a)
    std::fill(arrays[a]->begin(), arrays[a]->end(), 0.0);
}

} // namespace granlift
