#include "granlift/io/h5.hpp"

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

namespace granlift::h5 {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path &file, const std::string &what) {
  throw std::runtime_error(fmt::format("{}: {}", file.string(), what));
}

// A write that failed although the folder was usable (the disk is full, the device failed).
[[noreturn]] void fail_write(const fs::path &file, const std::string &what) {
  throw OutputError(fmt::format("cannot write '{}': {}", file.string(), what));
}

// HDF5 prints an error stack on stderr by default; the project reports errors itself.
void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// Closes an HDF5 object id with the matching function at scope exit.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Handle(const Handle &) = delete;
  Handle &operator=(const Handle &) = delete;
  ~Handle() {
    if (id >= 0)
      close(id);
  }
};

} // namespace

File::~File() {
  if (id_ >= 0)
    H5Fclose(id_);
}

File File::create(const fs::path &file) {
  quiet();
  File f;
  f.path_ = file;
  f.id_ = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f.id_ < 0) {
    const std::string reason = std::strerror(errno);
    throw InputError(fmt::format("cannot create '{}': {}", file.string(), reason));
  }
  return f;
}

File File::open_read(const fs::path &file) {
  quiet();
  File f;
  f.path_ = file;
  if (!fs::exists(file))
    fail(file, "file not found");
  if (H5Fis_hdf5(file.c_str()) <= 0)
    fail(file, "not an HDF5 file");
  f.id_ = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id_ < 0)
    fail(file, "cannot open the HDF5 file");
  return f;
}

void File::close() {
  if (id_ < 0)
    return;
  const herr_t flushed = H5Fflush(id_, H5F_SCOPE_GLOBAL);
  const herr_t closed = H5Fclose(id_);
  id_ = H5I_INVALID_HID;
  if (flushed < 0 || closed < 0)
    fail_write(path_, "HDF5 could not flush the file (disk full?)");
}

template <class T>
void write(const File &f, const std::string &name, std::span<const T> data,
           std::vector<hsize_t> dims) {
  if (dims.empty())
    dims.push_back(data.size());
  hsize_t count = 1;
  for (hsize_t d : dims)
    count *= d;
  if (count != data.size())
    throw std::logic_error(fmt::format("{}: dataset {} has {} values for a shape of {}",
                                       f.path().string(), name, data.size(), count));
  Handle space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  if (space.id < 0)
    fail(f.path(), "cannot create a dataspace for " + name);
  Handle set(H5Dcreate2(f.id(), name.c_str(), Type<T>::file(), space.id, H5P_DEFAULT, H5P_DEFAULT,
                        H5P_DEFAULT),
             H5Dclose);
  if (set.id < 0)
    fail(f.path(), "cannot create dataset " + name);
  if (count > 0 &&
      H5Dwrite(set.id, Type<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    fail_write(f.path(), "dataset " + name);
}

template <class T> std::vector<T> read(const File &f, const std::string &name) {
  if (H5Lexists(f.id(), name.c_str(), H5P_DEFAULT) <= 0)
    fail(f.path(), "no dataset " + name);
  Handle set(H5Dopen2(f.id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (set.id < 0)
    fail(f.path(), "cannot open dataset " + name);
  Handle type(H5Dget_type(set.id), H5Tclose);
  if (H5Tequal(type.id, Type<T>::file()) <= 0)
    fail(f.path(), "dataset " + name + " has another type");
  Handle space(H5Dget_space(set.id), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  if (n < 0)
    fail(f.path(), "cannot read the size of dataset " + name);
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(set.id, Type<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(f.path(), "cannot read dataset " + name);
  return out;
}

#define GRANLIFT_H5_TYPES(X)                                                                       \
  X(double)                                                                                        \
  X(std::int64_t) X(std::uint64_t) X(std::uint32_t) X(std::uint8_t)
#define GRANLIFT_H5_INSTANTIATE(T)                                                                 \
  template void write<T>(const File &, const std::string &, std::span<const T>,                    \
                         std::vector<hsize_t>);                                                    \
  template std::vector<T> read<T>(const File &, const std::string &);
GRANLIFT_H5_TYPES(GRANLIFT_H5_INSTANTIATE)
#undef GRANLIFT_H5_INSTANTIATE
#undef GRANLIFT_H5_TYPES

namespace {
void write_attribute_raw(const File &f, const std::string &name, hid_t file_type, hid_t mem_type,
                         hsize_t n, const void *data) {
  Handle space(n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle attr(H5Acreate2(f.id(), name.c_str(), file_type, space.id, H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
  if (attr.id < 0 || H5Awrite(attr.id, mem_type, data) < 0)
    fail(f.path(), "cannot write attribute " + name);
}
} // namespace

void write_attribute(const File &f, const std::string &name, std::span<const double> values) {
  write_attribute_raw(f, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.size(), values.data());
}

void write_attribute(const File &f, const std::string &name, std::uint64_t value) {
  write_attribute_raw(f, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, 0, &value);
}

void write_attribute(const File &f, const std::string &name, const std::string &text) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id, std::max<std::size_t>(1, text.size()));
  H5Tset_strpad(type.id, H5T_STR_NULLPAD);
  std::string padded = text.empty() ? std::string(1, '\0') : text;
  write_attribute_raw(f, name, type.id, type.id, 0, padded.data());
}

bool has_attribute(const File &f, const std::string &name) {
  return H5Aexists(f.id(), name.c_str()) > 0;
}

std::uint64_t read_u64_attribute(const File &f, const std::string &name) {
  if (!has_attribute(f, name))
    fail(f.path(), "no attribute " + name);
  Handle attr(H5Aopen(f.id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  std::uint64_t v = 0;
  if (attr.id < 0 || H5Aread(attr.id, H5T_NATIVE_UINT64, &v) < 0)
    fail(f.path(), "cannot read attribute " + name);
  return v;
}

double read_double_attribute(const File &f, const std::string &name) {
  if (!has_attribute(f, name))
    fail(f.path(), "no attribute " + name);
  Handle attr(H5Aopen(f.id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle space(H5Aget_space(attr.id), H5Sclose);
  std::vector<double> v(std::max<hssize_t>(1, H5Sget_simple_extent_npoints(space.id)));
  if (attr.id < 0 || H5Aread(attr.id, H5T_NATIVE_DOUBLE, v.data()) < 0)
    fail(f.path(), "cannot read attribute " + name);
  return v[0];
}

std::string read_text_attribute(const File &f, const std::string &name) {
  if (!has_attribute(f, name))
    fail(f.path(), "no attribute " + name);
  Handle attr(H5Aopen(f.id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (attr.id < 0)
    fail(f.path(), "cannot open attribute " + name);
  Handle type(H5Aget_type(attr.id), H5Tclose);
  if (H5Tget_class(type.id) != H5T_STRING || H5Tis_variable_str(type.id) > 0)
    fail(f.path(), "attribute " + name + " is not a fixed-length string");
  std::string s(H5Tget_size(type.id), '\0');
  if (H5Aread(attr.id, type.id, s.data()) < 0)
    fail(f.path(), "cannot read attribute " + name);
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::vector<DatasetInfo> datasets(const File &f) {
  std::vector<DatasetInfo> out;
  const auto visit = [](hid_t group, const char *name, const H5L_info_t *, void *data) -> herr_t {
    auto &list = *static_cast<std::vector<DatasetInfo> *>(data);
    H5O_info_t info;
    if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
      return -1;
    if (info.type != H5O_TYPE_DATASET)
      return 0;
    Handle set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
    Handle type(H5Dget_type(set.id), H5Tclose);
    char code = '?';
    if (H5Tequal(type.id, H5T_IEEE_F64LE) > 0)
      code = 'd';
    else if (H5Tequal(type.id, H5T_STD_I64LE) > 0)
      code = 'l';
    else if (H5Tequal(type.id, H5T_STD_U64LE) > 0)
      code = 'q';
    else if (H5Tequal(type.id, H5T_STD_U32LE) > 0)
      code = 'u';
    else if (H5Tequal(type.id, H5T_STD_U8LE) > 0)
      code = 'b';
    list.push_back({name, code});
    return 0;
  };
  hsize_t idx = 0;
  if (H5Literate(f.id(), H5_INDEX_NAME, H5_ITER_INC, &idx, visit, &out) < 0)
    fail(f.path(), "cannot list the datasets");
  return out;
}

void write_atomic(const fs::path &file, const std::function<void(const File &)> &fill) {
  TemporaryFile tmp(file);
  File f = File::create(tmp.path());
  fill(f);
  f.close();
  tmp.commit();
}

} // namespace granlift::h5
