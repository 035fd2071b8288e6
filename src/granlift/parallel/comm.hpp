#pragma once
// The ranks of an MPI run (OpenMPI): one communicator and the few collective operations the
// decomposition needs, each with a result that depends on the data alone, never on timing
// (messages are matched by source rank and taken in rank order). Built only with MPI
// (CMake's GRANLIFT_MPI, when OpenMPI is installed); docs/mpi.md has the design.
#include <cstddef>
#include <span>
#include <vector>

#include <mpi.h>

namespace granlift::parallel {

using Bytes = std::vector<std::byte>;

class Comm {
public:
  explicit Comm(MPI_Comm comm = MPI_COMM_WORLD);

  int rank() const { return rank_; }
  int size() const { return size_; }

  // out[r]: the bytes for rank r (out.size() == size(); empty for none). Returns in[r], the
  // bytes rank r sent this one.
  std::vector<Bytes> exchange(const std::vector<Bytes> &out) const;
  // exchange() where each rank knows how many bytes it gets from each (in_bytes[r]): one round
  // of messages between the ranks that have something to say, no collective (the ghosts'
  // update every step).
  std::vector<Bytes> exchange_sized(const std::vector<Bytes> &out,
                                    const std::vector<std::size_t> &in_bytes) const;
  // Every rank's `mine`, at every rank, in rank order.
  std::vector<Bytes> all_gather(std::span<const std::byte> mine) const;
  // Each element the largest over the ranks, in place (a maximum has no order).
  void max_in_place(std::span<double> v) const;
  // The sum over ranks of each element (the same length on every rank), added in rank order on
  // every rank: the same bits on every rank and for any timing.
  std::vector<double> sum_in_rank_order(std::span<const double> mine) const;
  void barrier() const;

private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
};

} // namespace granlift::parallel
