#pragma once
// A named set of arrays saved as one HDF5 file with a format name, a version and a checksum:
// the container of checkpoints (study/checkpoint.hpp). Every entry is a one-dimensional
// dataset of the root group; text is stored as bytes. The checksum is a 64-bit FNV-1a hash
// over every entry (name, type code, length, bytes) in name order, stored as the root
// attribute "checksum" and verified on reading, so a truncated or altered file is refused
// instead of restarting from a corrupt state.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace granlift {

class Archive {
public:
  void put(const std::string &name, const std::vector<double> &v);
  void put(const std::string &name, const std::vector<std::int64_t> &v);
  void put(const std::string &name, const std::vector<std::uint64_t> &v);
  void put(const std::string &name, const std::vector<std::uint32_t> &v);
  void put(const std::string &name, const std::vector<std::uint8_t> &v);
  void put_text(const std::string &name, std::string_view text);

  bool has(const std::string &name) const { return entries_.count(name) > 0; }
  // Throws std::runtime_error naming the entry if it is missing or of another type.
  std::vector<double> doubles(const std::string &name) const;
  std::vector<std::int64_t> int64s(const std::string &name) const;
  std::vector<std::uint64_t> uint64s(const std::string &name) const;
  std::vector<std::uint32_t> uint32s(const std::string &name) const;
  std::vector<std::uint8_t> bytes(const std::string &name) const;
  std::string text(const std::string &name) const;

  std::uint64_t checksum() const;

  // Atomically (h5::write_atomic), with root attributes format, version, checksum.
  void write(const std::filesystem::path &file, const std::string &format,
             std::uint64_t version) const;
  // Throws std::runtime_error naming the file if it is not an HDF5 file, has another format
  // or version, or its checksum does not match its content.
  static Archive read(const std::filesystem::path &file, const std::string &format,
                      std::uint64_t version);

private:
  struct Entry {
    char type;
    std::vector<unsigned char> data;
    std::size_t count;
  };
  template <class T> void put_raw(const std::string &name, char type, const std::vector<T> &v);
  template <class T> std::vector<T> get(const std::string &name, char type) const;
  std::map<std::string, Entry> entries_;
};

} // namespace granlift
