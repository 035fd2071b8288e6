#pragma once
// MPI for `granlift` when an MPI launcher started it (mpirun, srun): initialised only then, so
// that the same binary run on its own never touches MPI. Built only with MPI.
namespace granlift::parallel {

// Whether this process was started by an MPI launcher with more than one rank (OpenMPI's
// OMPI_COMM_WORLD_SIZE, or PMI_SIZE / PMIX_SIZE under srun).
bool launched_on_ranks();

// MPI_Init in the constructor, MPI_Finalize in the destructor.
class MpiSession {
public:
  MpiSession(int &argc, char **&argv);
  ~MpiSession();
  MpiSession(const MpiSession &) = delete;
  MpiSession &operator=(const MpiSession &) = delete;
};

} // namespace granlift::parallel
