#pragma once
// Forward runs farmed out over MPI ranks (Open MPI): rank 0 runs the command
// (the optimiser, the reports) and hands every batch's runs out to the ranks
// as they become free, longest first; every other rank serves runs until
// rank 0 ends. Built with the CMake option SOOTFIT_MPI only.
#include <atomic>
#include <memory>

namespace sootfit::mpi {

// True when the process was started by mpirun (its environment says so):
// then main starts a Session; a plain start never touches MPI.
bool launched_by_mpirun();

class Session {
 public:
  // MPI_Init_thread; on rank 0 installs the distributor of fit::RunPool.
  // `stop` is the command's stop flag (SIGINT/SIGTERM): when it is set
  // because a rank died, rank 0 ends with one error naming the rank and the
  // runs it held.
  Session(int& argc, char**& argv, const std::atomic<bool>* stop);
  // Rank 0: tells every rank to end, then MPI_Finalize.
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  // Ranks other than 0: serve forward runs until rank 0 ends; the exit code.
  int serve();

 private:
  int rank_ = 0, size_ = 1;
  struct Dispatcher;
  std::unique_ptr<Dispatcher> dispatcher_;
};

}  // namespace sootfit::mpi
