#pragma once
// Records stored as structures of arrays (the grains, their springs with the bodies, the
// contacts), each described once by a field table: `Fields<R>::all`, a tuple of the record's
// array members with their name, unit and meaning. Resizing, appending, reordering, the
// checkpoint's entries and their checks follow from the table, so a new field is one line in
// its record's table. A field's name is also its checkpoint entry name: renaming one breaks
// reading older checkpoints.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <vector>

namespace granlift {

struct FieldInfo {
  const char *name; // entry name in checkpoints
  const char *unit; // SI unit, "" for a count, an index or an id
  const char *doc;
  // A field added after checkpoints were first written: one without its entry reads it as
  // zeros (what the field held before it existed).
  bool added_later = false;
};
inline constexpr bool kAddedLater = true;

// One array member of record R, with element type T.
template <class R, class T> struct Field {
  using value_type = T;
  std::vector<T> R::*member;
  FieldInfo info;
};

// Specialised for each record next to its definition: static constexpr auto all = std::tuple{...}.
template <class R> struct Fields;

// f(info, array) for each field of r in table order (r may be const).
template <class R, class F> void for_each_field(R &r, F &&f) {
  std::apply([&](const auto &...field) { (f(field.info, r.*(field.member)), ...); },
             Fields<std::remove_const_t<R>>::all);
}

// f(info, array of a, array of b) for each field, a and b records of one type (a may be const).
template <class R, class F> void for_each_field_pair(R &a, const std::remove_const_t<R> &b, F &&f) {
  std::apply([&](const auto &...field) { (f(field.info, a.*(field.member), b.*(field.member)), ...); },
             Fields<std::remove_const_t<R>>::all);
}

// v resized to n for overwriting (its contents are not kept). Grown with 1/8 headroom, so that
// an array a little longer than the last one does not reallocate at every rebuild (each
// reallocation leaves the old array's pages to the allocator, which seldom returns them).
template <class V> void resize_for_overwrite(V &v, std::size_t n) {
  if (n > v.capacity()) {
    V fresh;
    fresh.reserve(n + n / 8);
    v.swap(fresh);
  }
  v.resize(n);
}

// Every array resized to n; new entries are zero.
template <class R> void resize_fields(R &r, std::size_t n) {
  for_each_field(r, [n](const FieldInfo &, auto &v) { v.resize(n); });
}

// Every array of `more` appended to r's.
template <class R> void append_fields(R &r, const R &more) {
  for_each_field_pair(r, more, [](const FieldInfo &, auto &v, const auto &w) {
    v.insert(v.end(), w.begin(), w.end());
  });
}

// A thread's spare array of element type T for permute_fields: it takes each permuted array's
// old buffer, so that after the first reordering none allocates (a fresh array of a 16k-grain
// record is a fresh mmap, its pages faulted in at every rebuild: bench/ab/ab.sh measured
// 3.7 % of a 2-thread step). One spare per element type and thread stays allocated.
template <class V> V &permute_scratch() {
  thread_local V scratch;
  return scratch;
}

// Every array reordered so that new index k holds old index order[k] (`order` may be shorter
// than the arrays: the rest is dropped). The arrays are shared out to the threads, each
// permuted whole by one thread.
template <class R> void permute_fields(R &r, const std::vector<std::uint32_t> &order) {
  constexpr std::size_t count = std::tuple_size_v<decltype(Fields<R>::all)>;
  const auto permute_one = [&order](std::size_t which, R &rec) {
    std::size_t k = 0;
    for_each_field(rec, [&](const FieldInfo &, auto &v) {
      if (k++ != which) return;
      auto &out = permute_scratch<std::remove_reference_t<decltype(v)>>();
      out.resize(order.size());
      for (std::size_t q = 0; q < order.size(); ++q) out[q] = v[order[q]];
      v.swap(out);
    });
  };
#pragma omp parallel for schedule(static)
  for (std::size_t which = 0; which < count; ++which) permute_one(which, r);
}

// Bytes of one row of R: the sum of its fields' element sizes.
template <class R> constexpr std::size_t row_bytes() {
  return std::apply([](const auto &...field) {
    return (std::size_t(0) + ... + sizeof(typename std::remove_cvref_t<decltype(field)>::value_type));
  }, Fields<R>::all);
}

// Rows `rows` of r appended to `out` as bytes, field by field (each field's values of all the
// rows, in table order): a whole grain, spring or contact, to send to another rank.
template <class R>
void pack_rows(const R &r, std::span<const std::uint32_t> rows, std::vector<std::byte> &out) {
  std::size_t at = out.size();
  out.resize(at + rows.size() * row_bytes<R>());
  for_each_field(r, [&](const FieldInfo &, const auto &v) {
    using T = typename std::remove_cvref_t<decltype(v)>::value_type;
    for (const std::uint32_t k : rows) {
      std::memcpy(out.data() + at, &v[k], sizeof(T));
      at += sizeof(T);
    }
  });
}

// The rows packed by pack_rows, appended to r in their order; returns how many. Throws
// std::invalid_argument when the bytes are not a whole number of rows.
template <class R> std::size_t unpack_rows(R &r, std::span<const std::byte> in) {
  if (in.size() % row_bytes<R>() != 0)
    throw std::invalid_argument("unpack_rows: not a whole number of rows");
  const std::size_t n = in.size() / row_bytes<R>();
  std::size_t at = 0;
  for_each_field(r, [&](const FieldInfo &, auto &v) {
    using T = typename std::remove_cvref_t<decltype(v)>::value_type;
    const std::size_t base = v.size();
    v.resize(base + n);
    std::memcpy(v.data() + base, in.data() + at, n * sizeof(T));
    at += n * sizeof(T);
  });
  return n;
}

// The name of the first field whose length is not n, or nullptr when all are n.
template <class R> const char *field_of_wrong_length(const R &r, std::size_t n) {
  const char *bad = nullptr;
  for_each_field(r, [&](const FieldInfo &info, const auto &v) {
    if (!bad && v.size() != n) bad = info.name;
  });
  return bad;
}

} // namespace granlift
