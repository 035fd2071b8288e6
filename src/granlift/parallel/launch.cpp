#include "granlift/parallel/launch.hpp"

#include <mpi.h>

#include <cstdlib>
#include <string>

#include "granlift/parallel/comm.hpp"
#include "granlift/parallel/slab_domain.hpp"

namespace granlift::parallel {

bool launched_on_ranks() {
  const auto count = [](const char *name) {
    const char *v = std::getenv(name);
    return v ? std::atoi(v) : 0;
  };
  for (const char *name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"})
    if (std::getenv(name))
      return count(name) > 1;
  // srun --mpi=pmix gives each task its PMIx rank, and the step's size only in SLURM's words.
  return std::getenv("PMIX_RANK") && count("SLURM_STEP_NUM_TASKS") > 1;
}

MpiSession::MpiSession(int &argc, char **&argv) { MPI_Init(&argc, &argv); }

MpiSession::~MpiSession() { MPI_Finalize(); }

int world_rank() { return Comm().rank(); }

int with_slab_domain(const std::function<int(Domain &)> &run) {
  const Comm comm;
  SlabDomain domain(comm);
  return run(domain);
}

void abort_ranks(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);  // MPI_Abort does not return; this is for the compiler
}

} // namespace granlift::parallel
