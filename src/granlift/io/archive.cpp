#include "granlift/io/archive.hpp"

#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "granlift/io/h5.hpp"

namespace granlift {

namespace {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL, kFnvPrime = 0x100000001b3ULL;

void fnv(std::uint64_t &h, const void *data, std::size_t n) {
  const auto *p = static_cast<const unsigned char *>(data);
  for (std::size_t k = 0; k < n; ++k)
    h = (h ^ p[k]) * kFnvPrime;
}

std::size_t type_size(char type) {
  switch (type) {
  case 'd':
  case 'l':
  case 'q':
    return 8;
  case 'u':
    return 4;
  default:
    return 1;
  }
}

} // namespace

template <class T>
void Archive::put_raw(const std::string &name, char type, const std::vector<T> &v) {
  Entry e{type, std::vector<unsigned char>(v.size() * sizeof(T)), v.size()};
  if (!v.empty())
    std::memcpy(e.data.data(), v.data(), e.data.size());
  entries_[name] = std::move(e);
}

template <class T> std::vector<T> Archive::get(const std::string &name, char type) const {
  const auto it = entries_.find(name);
  if (it == entries_.end())
    throw std::runtime_error("checkpoint entry '" + name + "' is missing");
  if (it->second.type != type)
    throw std::runtime_error("checkpoint entry '" + name + "' has another type");
  std::vector<T> v(it->second.count);
  if (!v.empty())
    std::memcpy(v.data(), it->second.data.data(), it->second.data.size());
  return v;
}

void Archive::put(const std::string &n, const std::vector<double> &v) { put_raw(n, 'd', v); }
void Archive::put(const std::string &n, const std::vector<std::int64_t> &v) { put_raw(n, 'l', v); }
void Archive::put(const std::string &n, const std::vector<std::uint64_t> &v) { put_raw(n, 'q', v); }
void Archive::put(const std::string &n, const std::vector<std::uint32_t> &v) { put_raw(n, 'u', v); }
void Archive::put(const std::string &n, const std::vector<std::uint8_t> &v) { put_raw(n, 'b', v); }
std::vector<double> Archive::doubles(const std::string &n) const { return get<double>(n, 'd'); }
std::vector<std::int64_t> Archive::int64s(const std::string &n) const {
  return get<std::int64_t>(n, 'l');
}
std::vector<std::uint64_t> Archive::uint64s(const std::string &n) const {
  return get<std::uint64_t>(n, 'q');
}
std::vector<std::uint32_t> Archive::uint32s(const std::string &n) const {
  return get<std::uint32_t>(n, 'u');
}
std::vector<std::uint8_t> Archive::bytes(const std::string &n) const {
  return get<std::uint8_t>(n, 'b');
}

void Archive::put_text(const std::string &name, std::string_view text) {
  put(name, std::vector<std::uint8_t>(text.begin(), text.end()));
}

std::string Archive::text(const std::string &name) const {
  const std::vector<std::uint8_t> b = bytes(name);
  return std::string(b.begin(), b.end());
}

std::uint64_t Archive::checksum() const {
  std::uint64_t h = kFnvOffset;
  for (const auto &[name, e] : entries_) {
    fnv(h, name.data(), name.size() + 1);
    fnv(h, &e.type, 1);
    const std::uint64_t n = e.count;
    fnv(h, &n, sizeof n);
    fnv(h, e.data.data(), e.data.size());
  }
  return h;
}

void Archive::write(const std::filesystem::path &file, const std::string &format,
                    std::uint64_t version) const {
  h5::write_atomic(file, [&](const h5::File &f) {
    for (const auto &[name, e] : entries_) {
      switch (e.type) {
      case 'd':
        h5::write<double>(f, name, {reinterpret_cast<const double *>(e.data.data()), e.count});
        break;
      case 'l':
        h5::write<std::int64_t>(f, name,
                                {reinterpret_cast<const std::int64_t *>(e.data.data()), e.count});
        break;
      case 'q':
        h5::write<std::uint64_t>(f, name,
                                 {reinterpret_cast<const std::uint64_t *>(e.data.data()), e.count});
        break;
      case 'u':
        h5::write<std::uint32_t>(f, name,
                                 {reinterpret_cast<const std::uint32_t *>(e.data.data()), e.count});
        break;
      default:
        h5::write<std::uint8_t>(f, name, {e.data.data(), e.count});
      }
    }
    h5::write_attribute(f, "format", format);
    h5::write_attribute(f, "version", version);
    h5::write_attribute(f, "checksum", checksum());
  });
}

Archive Archive::read(const std::filesystem::path &file, const std::string &format,
                      std::uint64_t version) {
  const h5::File f = h5::File::open_read(file);
  const auto bad = [&](const std::string &what) {
    return std::runtime_error(fmt::format("{}: {}", file.string(), what));
  };
  if (!h5::has_attribute(f, "format") || h5::read_text_attribute(f, "format") != format)
    throw bad("not a " + format + " file");
  const std::uint64_t v = h5::read_u64_attribute(f, "version");
  if (v != version)
    throw bad(fmt::format("format version {} (this granlift reads version {})", v, version));
  Archive a;
  for (const h5::DatasetInfo &d : h5::datasets(f)) {
    switch (d.type) {
    case 'd':
      a.put(d.name, h5::read<double>(f, d.name));
      break;
    case 'l':
      a.put(d.name, h5::read<std::int64_t>(f, d.name));
      break;
    case 'q':
      a.put(d.name, h5::read<std::uint64_t>(f, d.name));
      break;
    case 'u':
      a.put(d.name, h5::read<std::uint32_t>(f, d.name));
      break;
    case 'b':
      a.put(d.name, h5::read<std::uint8_t>(f, d.name));
      break;
    default:
      throw bad("dataset " + d.name + " has an unknown type");
    }
    if (a.entries_[d.name].data.size() != a.entries_[d.name].count * type_size(d.type))
      throw bad("dataset " + d.name + " has an inconsistent size");
  }
  const std::uint64_t stored = h5::read_u64_attribute(f, "checksum");
  if (stored != a.checksum())
    throw bad(fmt::format("checksum mismatch (stored {:016x}, content {:016x}): the file is "
                          "damaged",
                          stored, a.checksum()));
  return a;
}

} // namespace granlift
