#pragma once
// What each pair of the list carries: its tangential and rolling springs (state, carried across
// rebuilds by neighbor/contact_history.hpp and stored in checkpoints) and what the force pass
// leaves in it. The fields are listed once, in Fields<ContactState>.
#include <cstddef>
#include <tuple>
#include <vector>

#include "granlift/core/record.hpp"

namespace granlift {

struct ContactState {
  // Tangential spring of each pair: displacement of i relative to j [m].
  std::vector<double> hx, hy, hz;
  // Rolling spring of each pair (zero without rolling resistance) [m]: the same seen from j.
  std::vector<double> ux, uy, uz;
  // Force pass output: the force on i, and n x Ft (grain i's torque is -r_i times it, grain j's
  // -r_j times it).
  std::vector<double> fx, fy, fz;
  std::vector<double> nft_x, nft_y, nft_z;
  // Force pass output with rolling resistance: its torque on i (grain j's is the opposite).
  std::vector<double> mr_x, mr_y, mr_z;

  std::size_t size() const { return hx.size(); }
  // m pairs, every field zero.
  void reset(std::size_t m);
  bool has_spring(std::size_t q) const {
    return hx[q] != 0.0 || hy[q] != 0.0 || hz[q] != 0.0 || ux[q] != 0.0 || uy[q] != 0.0 ||
           uz[q] != 0.0;
  }
};

template <> struct Fields<ContactState> {
  using C = ContactState;
  static constexpr auto all = std::tuple{
      Field<C, double>{&C::hx, {"hx", "m", "tangential spring of i relative to j"}},
      Field<C, double>{&C::hy, {"hy", "m", "tangential spring of i relative to j"}},
      Field<C, double>{&C::hz, {"hz", "m", "tangential spring of i relative to j"}},
      Field<C, double>{&C::ux, {"ux", "m", "rolling spring of the pair", kAddedLater}},
      Field<C, double>{&C::uy, {"uy", "m", "rolling spring of the pair", kAddedLater}},
      Field<C, double>{&C::uz, {"uz", "m", "rolling spring of the pair", kAddedLater}},
      Field<C, double>{&C::fx, {"fx", "N", "contact force on i"}},
      Field<C, double>{&C::fy, {"fy", "N", "contact force on i"}},
      Field<C, double>{&C::fz, {"fz", "N", "contact force on i"}},
      Field<C, double>{&C::nft_x, {"nft_x", "N", "n x Ft (torque on i: -r_i n x Ft)"}},
      Field<C, double>{&C::nft_y, {"nft_y", "N", "n x Ft (torque on i: -r_i n x Ft)"}},
      Field<C, double>{&C::nft_z, {"nft_z", "N", "n x Ft (torque on i: -r_i n x Ft)"}},
      Field<C, double>{&C::mr_x, {"mr_x", "N m", "rolling torque on i", kAddedLater}},
      Field<C, double>{&C::mr_y, {"mr_y", "N m", "rolling torque on i", kAddedLater}},
      Field<C, double>{&C::mr_z, {"mr_z", "N m", "rolling torque on i", kAddedLater}},
  };
};

} // namespace granlift
