// MPI in a mimesh process: initialized only when an MPI launcher (mpirun, srun) started the
// process, so that the same binary run on its own never touches MPI (docs/distributed.md).
#pragma once

namespace mi::dist {

class MpiSession {
 public:
  /// Initializes MPI (one thread calls it; TBB workers never do) when the environment shows an
  /// MPI launcher (Open MPI's OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK); otherwise nothing.
  MpiSession(int& argc, char**& argv);
  /// MPI_Finalize, unless abandon() was called.
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  /// Whether this process is one rank of an MPI job.
  static bool active();
  /// This process's rank in MPI_COMM_WORLD; 0 when no session is active.
  static int worldRank();
  /// For a process that leaves while its peers may still wait for it (interrupted): it exits
  /// without MPI_Finalize, which would wait for them; the launcher then ends the whole job.
  void abandon() { abandoned_ = true; }

 private:
  bool abandoned_ = false;
};

}  // namespace mi::dist
