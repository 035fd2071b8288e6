#include "granlift/parallel/comm.hpp"

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace granlift::parallel {

namespace {

void check(int rc, const char *what) {
  if (rc != MPI_SUCCESS)
    throw std::runtime_error(std::string("MPI: ") + what + " failed (error " + std::to_string(rc) + ")");
}

int count_of(std::size_t n) {
  if (n > std::size_t(std::numeric_limits<int>::max()))
    throw std::length_error("MPI: a message of over 2 GB");
  return int(n);
}

// Displacements of concatenated blocks of the given sizes.
std::vector<int> displacements(const std::vector<int> &counts) {
  std::vector<int> d(counts.size(), 0);
  long total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    d[r] = count_of(std::size_t(total));
    total += counts[r];
  }
  count_of(std::size_t(total));
  return d;
}

} // namespace

Comm::Comm(MPI_Comm comm) : comm_(comm) {
  check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(comm_, &size_), "MPI_Comm_size");
}

std::vector<Bytes> Comm::exchange(const std::vector<Bytes> &out) const {
  if (out.size() != std::size_t(size_))
    throw std::invalid_argument("Comm::exchange: one entry per rank");
  std::vector<int> send_counts(size_), recv_counts(size_);
  for (int r = 0; r < size_; ++r)
    send_counts[r] = count_of(out[r].size());
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_),
        "MPI_Alltoall");
  const std::vector<int> send_at = displacements(send_counts), recv_at = displacements(recv_counts);
  Bytes send(std::size_t(send_at.back()) + std::size_t(send_counts.back()));
  for (int r = 0; r < size_; ++r)
    if (!out[r].empty())
      std::memcpy(send.data() + send_at[r], out[r].data(), out[r].size());
  Bytes recv(std::size_t(recv_at.back()) + std::size_t(recv_counts.back()));
  check(MPI_Alltoallv(send.data(), send_counts.data(), send_at.data(), MPI_BYTE, recv.data(),
                      recv_counts.data(), recv_at.data(), MPI_BYTE, comm_),
        "MPI_Alltoallv");
  std::vector<Bytes> in(size_);
  for (int r = 0; r < size_; ++r)
    in[r].assign(recv.begin() + recv_at[r], recv.begin() + recv_at[r] + recv_counts[r]);
  return in;
}

std::vector<Bytes> Comm::all_gather(std::span<const std::byte> mine) const {
  const int n = count_of(mine.size());
  std::vector<int> counts(size_);
  check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_), "MPI_Allgather");
  const std::vector<int> at = displacements(counts);
  Bytes all(std::size_t(at.back()) + std::size_t(counts.back()));
  check(MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE,
                       comm_),
        "MPI_Allgatherv");
  std::vector<Bytes> out(size_);
  for (int r = 0; r < size_; ++r)
    out[r].assign(all.begin() + at[r], all.begin() + at[r] + counts[r]);
  return out;
}

std::vector<double> Comm::sum_in_rank_order(std::span<const double> mine) const {
  const int n = count_of(mine.size());
  std::vector<double> all(mine.size() * std::size_t(size_));
  check(MPI_Allgather(mine.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, comm_),
        "MPI_Allgather");
  std::vector<double> sum(mine.size(), 0.0);
  for (int r = 0; r < size_; ++r)
    for (std::size_t k = 0; k < sum.size(); ++k)
      sum[k] += all[std::size_t(r) * mine.size() + k];
  return sum;
}

void Comm::max_in_place(std::span<double> v) const {
  check(MPI_Allreduce(MPI_IN_PLACE, v.data(), count_of(v.size()), MPI_DOUBLE, MPI_MAX, comm_),
        "MPI_Allreduce");
}

std::vector<Bytes> Comm::exchange_sized(const std::vector<Bytes> &out,
                                        const std::vector<std::size_t> &in_bytes) const {
  if (out.size() != std::size_t(size_) || in_bytes.size() != std::size_t(size_))
    throw std::invalid_argument("Comm::exchange_sized: one entry per rank");
  constexpr int kTag = 17;
  std::vector<Bytes> in(size_);
  std::vector<MPI_Request> requests;
  for (int r = 0; r < size_; ++r)
    if (r != rank_ && in_bytes[r] > 0) {
      in[r].resize(in_bytes[r]);
      requests.emplace_back();
      check(MPI_Irecv(in[r].data(), count_of(in_bytes[r]), MPI_BYTE, r, kTag, comm_,
                      &requests.back()),
            "MPI_Irecv");
    }
  for (int r = 0; r < size_; ++r)
    if (r != rank_ && !out[r].empty()) {
      requests.emplace_back();
      check(MPI_Isend(out[r].data(), count_of(out[r].size()), MPI_BYTE, r, kTag, comm_,
                      &requests.back()),
            "MPI_Isend");
    }
  check(MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  return in;
}

void Comm::barrier() const { check(MPI_Barrier(comm_), "MPI_Barrier"); }

} // namespace granlift::parallel
