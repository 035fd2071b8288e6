#include "granlift/io/state_archive.hpp"

#include <stdexcept>

#include "granlift/io/record_archive.hpp"

namespace granlift {

namespace {

// The pair list's topology (its contact state has a field table).
template <class T, class Visit> void for_each_topology_array(T &t, Visit &&visit) {
  visit("offset", t.offset), visit("i", t.i), visit("j", t.j), visit("image", t.image);
}

std::vector<double> get_fixed(const Archive &a, const std::string &name, std::size_t n) {
  std::vector<double> v = a.doubles(name);
  if (v.size() != n)
    throw std::runtime_error("checkpoint entry '" + name + "' has the wrong length");
  return v;
}

// Each part of the state: its writer, then its reader (the reader checks what it reads).

void put_groups(Archive &a, const std::string &prefix, const std::vector<Group> &groups) {
  std::vector<std::uint8_t> motion, gravity;
  std::vector<double> velocity;
  for (const Group &g : groups) {
    motion.push_back(std::uint8_t(g.motion));
    gravity.push_back(g.gravity ? 1 : 0);
    velocity.insert(velocity.end(), g.velocity, g.velocity + 3);
  }
  a.put(prefix + "group.motion", motion);
  a.put(prefix + "group.gravity", gravity);
  a.put(prefix + "group.velocity", velocity);
}

std::vector<Group> get_groups(const Archive &a, const std::string &prefix) {
  const auto motion = a.bytes(prefix + "group.motion");
  const auto gravity = a.bytes(prefix + "group.gravity");
  const auto velocity = get_fixed(a, prefix + "group.velocity", 3 * motion.size());
  if (gravity.size() != motion.size())
    throw std::runtime_error("checkpoint groups are malformed");
  std::vector<Group> groups;
  for (std::size_t g = 0; g < motion.size(); ++g) {
    if (motion[g] > std::uint8_t(Motion::lid))
      throw std::runtime_error("checkpoint group has an unknown motion");
    Group grp;
    grp.motion = Motion(motion[g]);
    grp.gravity = gravity[g] != 0;
    for (int c = 0; c < 3; ++c)
      grp.velocity[c] = velocity[3 * g + c];
    groups.push_back(grp);
  }
  return groups;
}

void put_bodies(Archive &a, const std::string &prefix, const SimulationState &s) {
  std::vector<double> wall;
  for (const PlaneWall &w : s.walls)
    wall.insert(wall.end(), {w.height, w.up ? 1.0 : 0.0, w.vx, w.vy});
  a.put(prefix + "walls", wall);
  a.put(prefix + "cylinder",
        s.cylinder ? std::vector<double>{s.cylinder->cx, s.cylinder->cz, s.cylinder->radius}
                   : std::vector<double>{});
  for (std::size_t k = 0; k < s.body_history.size(); ++k)
    put_fields(a, prefix + "body" + std::to_string(k) + ".", s.body_history[k]);
  a.put(prefix + "bodies", std::vector<std::int64_t>{std::int64_t(s.body_history.size())});
  std::vector<double> force;
  std::vector<std::int64_t> contacts;
  for (std::size_t k = 0; k < kMaxBodies; ++k) {
    force.insert(force.end(), s.body_forces.force[k].begin(), s.body_forces.force[k].end());
    contacts.push_back(s.body_forces.contacts[k]);
  }
  a.put(prefix + "body_force", force);
  a.put(prefix + "body_contacts", contacts);
}

void get_bodies(const Archive &a, const std::string &prefix, SimulationState &s) {
  const auto wall = a.doubles(prefix + "walls");
  if (wall.size() % 4 != 0)
    throw std::runtime_error("checkpoint walls are malformed");
  for (std::size_t k = 0; k < wall.size(); k += 4)
    s.walls.push_back(PlaneWall{wall[k], wall[k + 1] != 0.0, wall[k + 2], wall[k + 3]});
  const auto cyl = a.doubles(prefix + "cylinder");
  if (cyl.size() == 3)
    s.cylinder = Cylinder{cyl[0], cyl[1], cyl[2]};
  else if (!cyl.empty())
    throw std::runtime_error("checkpoint cylinder is malformed");
  const auto bodies = a.int64s(prefix + "bodies");
  if (bodies.size() != 1 || bodies[0] < 0 || bodies[0] > std::int64_t(kMaxBodies))
    throw std::runtime_error("checkpoint body count is malformed");
  for (std::int64_t k = 0; k < bodies[0]; ++k) {
    BodyHistory h;
    get_fields(a, prefix + "body" + std::to_string(k) + ".", h, "body history");
    s.body_history.push_back(std::move(h));
  }
  const auto force = get_fixed(a, prefix + "body_force", 3 * kMaxBodies);
  const auto contacts = a.int64s(prefix + "body_contacts");
  if (contacts.size() != kMaxBodies)
    throw std::runtime_error("checkpoint body contacts malformed");
  for (std::size_t k = 0; k < kMaxBodies; ++k) {
    for (int c = 0; c < 3; ++c)
      s.body_forces.force[k][c] = force[3 * k + c];
    s.body_forces.contacts[k] = contacts[k];
  }
}

void put_pairs(Archive &a, const std::string &prefix, const PairList &pairs) {
  const PairTopology &topo = pairs.topo;
  for_each_topology_array(
      topo, [&](const char *name, const auto &v) { a.put(prefix + "pairs." + name, v); });
  a.put(prefix + "pairs.shift_x", std::vector<double>(topo.shift_x, topo.shift_x + 9));
  a.put(prefix + "pairs.shift_y", std::vector<double>(topo.shift_y, topo.shift_y + 9));
  put_fields(a, prefix + "pairs.", pairs.contacts);
}

void get_pairs(const Archive &a, const std::string &prefix, PairList &pairs) {
  PairTopology &topo = pairs.topo;
  for_each_topology_array(topo, [&](const char *name, auto &v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    v = get_as<T>(a, prefix + "pairs." + name);
  });
  const auto sx = get_fixed(a, prefix + "pairs.shift_x", 9);
  const auto sy = get_fixed(a, prefix + "pairs.shift_y", 9);
  for (int k = 0; k < 9; ++k)
    topo.shift_x[k] = sx[k], topo.shift_y[k] = sy[k];
  get_fields(a, prefix + "pairs.", pairs.contacts, "pair");
}

} // namespace

void put_state(Archive &a, const std::string &prefix, const SimulationState &s) {
  a.put(prefix + "counters", std::vector<std::int64_t>{s.step, s.rebuilds, s.pair_contacts});
  put_groups(a, prefix, s.groups);
  put_fields(a, prefix + "p.", s.particles);
  put_bodies(a, prefix, s);
  put_pairs(a, prefix, s.pairs);
  a.put(prefix + "ref_x", s.ref_x), a.put(prefix + "ref_y", s.ref_y);
  a.put(prefix + "ref_z", s.ref_z);
}

SimulationState get_state(const Archive &a, const std::string &prefix) {
  SimulationState s;
  const auto counters = a.int64s(prefix + "counters");
  if (counters.size() != 3)
    throw std::runtime_error("checkpoint entry 'counters' is malformed");
  s.step = counters[0], s.rebuilds = counters[1], s.pair_contacts = counters[2];
  s.groups = get_groups(a, prefix);
  get_fields(a, prefix + "p.", s.particles, "particle");
  get_bodies(a, prefix, s);
  get_pairs(a, prefix, s.pairs);
  s.ref_x = a.doubles(prefix + "ref_x"), s.ref_y = a.doubles(prefix + "ref_y");
  s.ref_z = a.doubles(prefix + "ref_z");
  return s;
}

} // namespace granlift
