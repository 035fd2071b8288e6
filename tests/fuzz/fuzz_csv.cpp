// libFuzzer target: the particle state CSV reader (io/particle_csv) and the input checks on any
// text. Each input ends in a particle store or an InputError; anything else is a bug: a crash or
// sanitizer report, another exception, or a store that does not survive writing and reading
// back bit for bit (final_state.csv and packing.csv must reload exactly).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"

namespace {

using granlift::Particles;

[[noreturn]] void fail(const char *what, const std::string &detail) {
  std::fprintf(stderr, "fuzz_csv: %s\n%s\n", what, detail.c_str());
  std::abort();
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expect_same(const Particles &sorted, const Particles &back, const std::string &text) {
  if (sorted.size() != back.size())
    fail("a different number of grains read back", text);
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    bool same = sorted.id[i] == back.id[i];
    const std::vector<double> Particles::*columns[] = {
        &Particles::x,          &Particles::y,      &Particles::z,       &Particles::vx,
        &Particles::vy,         &Particles::vz,     &Particles::wx,      &Particles::wy,
        &Particles::wz,         &Particles::radius, &Particles::density, &Particles::inv_mass,
        &Particles::inv_inertia};
    for (const auto column : columns)
      same = same && same_bits((sorted.*column)[i], (back.*column)[i]);
    if (!same)
      fail("a grain changed on writing and reading back", text);
  }
}

void check(const Particles &p, const granlift::Box &box) {
  try {
    granlift::check_particles_in_box(p, box);
  } catch (const granlift::InputError &) {
  }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char *>(data), size);
  Particles p;
  try {
    p = granlift::parse_particle_csv(text, "fuzz.csv");
  } catch (const granlift::InputError &) {
    return 0;
  }

  const std::string written = granlift::particle_csv_text(p);
  Particles back;
  try {
    back = granlift::parse_particle_csv(written, "written.csv");
  } catch (const granlift::InputError &e) {
    fail("the written state does not read back", written + "\n" + e.what());
  }
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  Particles sorted = p;
  sorted.permute(order);
  expect_same(sorted, back, written);

  // The box and overlap checks, in a fixed box and in the box the grains span (extreme sizes
  // and positions included).
  check(p, granlift::make_box(0.01, 0.01, 0.01));
  if (!p.x.empty()) {
    granlift::Box box;
    const double *axes[3] = {p.x.data(), p.y.data(), p.z.data()};
    for (int a = 0; a < 3; ++a) {
      const auto [lo, hi] = std::minmax_element(axes[a], axes[a] + p.size());
      box.lo[a] = *lo;
      box.hi[a] = *hi + 2 * p.radius[0];
    }
    check(p, box);
  }
  return 0;
}
