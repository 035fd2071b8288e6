#include "granlift/io/snapshot.hpp"

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/h5.hpp"
#include "granlift/io/xdmf.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;

std::string snapshot_name(std::int64_t step) { return fmt::format("particles_{:010d}.h5", step); }

// Step of a snapshot file name, or -1.
std::int64_t step_of(const std::string &name) {
  if (name.size() != 23 || name.rfind("particles_", 0) != 0 || name.substr(20) != ".h5")
    return -1;
  std::int64_t s = 0;
  for (char c : name.substr(10, 10)) {
    if (c < '0' || c > '9')
      return -1;
    s = 10 * s + (c - '0');
  }
  return s;
}

struct Entry {
  std::int64_t step;
  double time;
  std::size_t n;
};

// The index: a temporal collection of one polyvertex grid per snapshot file.
std::string xdmf_index(const std::vector<Entry> &entries) {
  xdmf::Document doc;
  doc.open("Grid",
           {{"Name", "particles"}, {"GridType", "Collection"}, {"CollectionType", "Temporal"}});
  for (const Entry &e : entries) {
    const std::string h5 = "snapshots/" + snapshot_name(e.step);
    const auto item = [&](const char *set, int components, const char *type, int precision) {
      const std::string dims =
          components > 1 ? fmt::format("{} {}", e.n, components) : std::to_string(e.n);
      return xdmf::HdfData{dims, type, precision, h5, set};
    };
    doc.open("Grid", {{"Name", fmt::format("step {}", e.step)}, {"GridType", "Uniform"}});
    doc.element("Time", {{"Value", fmt::format("{:.17g}", e.time)}});
    doc.element("Topology",
                {{"TopologyType", "Polyvertex"}, {"NumberOfElements", std::to_string(e.n)}});
    doc.open("Geometry", {{"GeometryType", "XYZ"}});
    doc.data(item("position", 3, "Float", 8));
    doc.close();
    for (const char *v : {"velocity", "angular_velocity", "force"})
      doc.attribute(v, "Vector", item(v, 3, "Float", 8));
    doc.attribute("diameter", "Scalar", item("diameter", 1, "Float", 8));
    doc.attribute("id", "Scalar", item("id", 1, "Int", 8));
    doc.attribute("group", "Scalar", item("group", 1, "UChar", 1));
    doc.close();
  }
  return doc.text();
}

// One snapshot file: the grains in id order, vectors as rows of 3.
void write_snapshot_file(const fs::path &file, const Particles &p, std::int64_t step,
                         double time) {
  const std::size_t n = p.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  const auto triple = [&](const std::vector<double> &a, const std::vector<double> &b,
                          const std::vector<double> &c) {
    std::vector<double> out(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = order[k];
      out[3 * k] = a[i], out[3 * k + 1] = b[i], out[3 * k + 2] = c[i];
    }
    return out;
  };
  std::vector<std::int64_t> id(n);
  std::vector<double> diameter(n);
  std::vector<std::uint8_t> group(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    id[k] = p.id[i], diameter[k] = 2.0 * p.radius[i], group[k] = p.group[i];
  }
  h5::write_atomic(file, [&](const h5::File &f) {
    const hsize_t rows = n;
    h5::write<std::int64_t>(f, "id", id);
    h5::write<double>(f, "position", triple(p.x, p.y, p.z), {rows, 3});
    h5::write<double>(f, "velocity", triple(p.vx, p.vy, p.vz), {rows, 3});
    h5::write<double>(f, "angular_velocity", triple(p.wx, p.wy, p.wz), {rows, 3});
    h5::write<double>(f, "force", triple(p.fx, p.fy, p.fz), {rows, 3});
    h5::write<double>(f, "diameter", diameter);
    h5::write<std::uint8_t>(f, "group", group);
    h5::write_attribute(f, "step", std::uint64_t(step));
    const double t[1] = {time};
    h5::write_attribute(f, "time_s", std::span<const double>(t, 1));
  });
}

// Every snapshot file of `dir` up to `step`, with its time and size from the file (the one at
// `step` just written: `time`, n grains).
std::vector<Entry> snapshot_entries(const fs::path &dir, std::int64_t step, double time,
                                    std::size_t n) {
  std::vector<Entry> entries;
  std::error_code ec;
  for (const auto &e : fs::directory_iterator(dir, ec)) {
    const std::int64_t s = step_of(e.path().filename().string());
    if (s < 0 || s > step)
      continue;
    if (s == step) {
      entries.push_back({s, time, n});
      continue;
    }
    try {
      const h5::File f = h5::File::open_read(e.path());
      entries.push_back(
          {s, h5::read_double_attribute(f, "time_s"), h5::read<double>(f, "diameter").size()});
    } catch (const std::exception &) {
      // not a snapshot of this writer: left out of the index
    }
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry &a, const Entry &b) { return a.step < b.step; });
  return entries;
}

} // namespace

void write_particle_snapshot(const fs::path &run_dir, const Particles &p, std::int64_t step,
                             double time) {
  const fs::path dir = run_dir / "snapshots";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(fmt::format("cannot create {}: {}", dir.string(), ec.message()));
  write_snapshot_file(dir / snapshot_name(step), p, step, time);
  write_file_atomic(run_dir / "snapshots.xdmf",
                    xdmf_index(snapshot_entries(dir, step, time, p.size())));
}

} // namespace granlift
