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
  const std::vector<Bytes> all =
      all_gather(std::span(reinterpret_cast<const std::byte *>(mine.data()), mine.size_bytes()));
  std::vector<double> sum(mine.size(), 0.0);
  for (const Bytes &b : all) {
    if (b.size() != mine.size_bytes())
      throw std::invalid_argument("Comm::sum_in_rank_order: ranks gave different lengths");
    for (std::size_t k = 0; k < sum.size(); ++k) {
      double v;
      std::memcpy(&v, b.data() + k * sizeof(double), sizeof(double));
      sum[k] += v;
    }
  }
  return sum;
}

void Comm::barrier() const { check(MPI_Barrier(comm_), "MPI_Barrier"); }

} // namespace granlift::parallel
