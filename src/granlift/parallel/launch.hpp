#pragma once
// MPI for `granlift` when an MPI launcher started it (mpirun, srun): initialised only then, so
// that the same binary run on its own never touches MPI. Built only with MPI.
#include <functional>

#include "granlift/domain.hpp"

namespace granlift::parallel {

// Whether this process was started by an MPI launcher with more than one rank (OpenMPI's
// OMPI_COMM_WORLD_SIZE, PMI_SIZE / PMIX_SIZE, or srun --mpi=pmix's PMIX_RANK with
// SLURM_STEP_NUM_TASKS).
bool launched_on_ranks();

// MPI_Init in the constructor, MPI_Finalize in the destructor.
class MpiSession {
public:
  MpiSession(int &argc, char **&argv);
  ~MpiSession();
  MpiSession(const MpiSession &) = delete;
  MpiSession &operator=(const MpiSession &) = delete;
};

// This process's rank in MPI_COMM_WORLD (inside an MpiSession).
int world_rank();

// `run` given this rank's part of a box cut in slabs along x over every rank
// (parallel/slab_domain.hpp); returns what it returns.
int with_slab_domain(const std::function<int(Domain &)> &run);

// Ends every rank with exit status `code` (MPI_Abort): for a rank that stops while the others
// may be waiting for it in a collective.
[[noreturn]] void abort_ranks(int code);

} // namespace granlift::parallel
