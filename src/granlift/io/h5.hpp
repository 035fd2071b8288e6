#pragma once
// Thin RAII layer over the HDF5 C API for the project's files (fields.h5, particle snapshots,
// checkpoints): one-dimensional or shaped datasets of a few native types, attributes, and
// atomic creation (io/atomic_file.hpp: temporary file in the same folder, then rename). Errors
// name the file and the dataset: OutputError for a failed write (disk full), InputError for a
// file that cannot be created, std::runtime_error for reading; HDF5's own error printing is off.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace granlift::h5 {

// Element types the project stores, with their HDF5 file (little-endian) and memory types.
template <class T> struct Type;
template <> struct Type<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <> struct Type<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t memory() { return H5T_NATIVE_INT64; }
};
template <> struct Type<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t memory() { return H5T_NATIVE_UINT64; }
};
template <> struct Type<std::uint32_t> {
  static hid_t file() { return H5T_STD_U32LE; }
  static hid_t memory() { return H5T_NATIVE_UINT32; }
};
template <> struct Type<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t memory() { return H5T_NATIVE_UINT8; }
};

// An open HDF5 file; closed by the destructor (errors there are ignored: call close()).
class File {
public:
  File() = default;
  File(const File &) = delete;
  File &operator=(const File &) = delete;
  File(File &&o) noexcept : id_(o.id_), path_(std::move(o.path_)) { o.id_ = H5I_INVALID_HID; }
  ~File();
  static File create(const std::filesystem::path &file); // truncates
  static File open_read(const std::filesystem::path &file);
  hid_t id() const { return id_; }
  const std::filesystem::path &path() const { return path_; }
  void close(); // throws if HDF5 cannot flush and close the file

private:
  hid_t id_ = H5I_INVALID_HID;
  std::filesystem::path path_;
};

// Dataset `name` of shape `dims` (empty: one dimension of data.size()); the product of dims must
// be data.size().
template <class T>
void write(const File &f, const std::string &name, std::span<const T> data,
           std::vector<hsize_t> dims = {});
template <class T> void write(const File &f, const std::string &name, const std::vector<T> &data) {
  write<T>(f, name, std::span<const T>(data));
}
// Attributes of the root group.
void write_attribute(const File &f, const std::string &name, std::span<const double> values);
void write_attribute(const File &f, const std::string &name, std::uint64_t value);
void write_attribute(const File &f, const std::string &name, const std::string &text);

// Whole dataset, flattened; throws if it is missing or not of type T.
template <class T> std::vector<T> read(const File &f, const std::string &name);
std::uint64_t read_u64_attribute(const File &f, const std::string &name);
double read_double_attribute(const File &f, const std::string &name); // the first value
std::string read_text_attribute(const File &f, const std::string &name);
bool has_attribute(const File &f, const std::string &name);

// Names of the datasets in the root group, in HDF5's (alphabetical) order, with a one-letter
// code of their element type: d double, l int64, q uint64, u uint32, b uint8; '?' otherwise.
struct DatasetInfo {
  std::string name;
  char type;
};
std::vector<DatasetInfo> datasets(const File &f);

// Create `file` atomically (io/atomic_file.hpp): `fill` writes into a fresh HDF5 file created at
// the path of a TemporaryFile beside it, which is closed, flushed to disk and renamed over `file`
// only if everything succeeded (the previous file stays intact otherwise).
void write_atomic(const std::filesystem::path &file, const std::function<void(const File &)> &fill);

} // namespace granlift::h5
