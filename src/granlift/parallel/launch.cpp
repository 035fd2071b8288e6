#include "granlift/parallel/launch.hpp"

#include <mpi.h>

#include <cstdlib>
#include <string>

namespace granlift::parallel {

bool launched_on_ranks() {
  for (const char *name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"})
    if (const char *v = std::getenv(name))
      return std::atoi(v) > 1;
  return false;
}

MpiSession::MpiSession(int &argc, char **&argv) { MPI_Init(&argc, &argv); }

MpiSession::~MpiSession() { MPI_Finalize(); }

} // namespace granlift::parallel
