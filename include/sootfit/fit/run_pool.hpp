#pragma once
// Where a fit's forward runs are executed: on this process's threads, or
// farmed out over MPI ranks by a RunDistributor that the program's main
// installs when it runs under mpirun; the evaluation cache sits in front of
// either. Outcomes are stored by request index, so neither the thread count
// nor the rank count nor the cache changes a result.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sootfit/fit/forward_run.hpp"
#include "sootfit/fit/run_cache.hpp"

namespace sootfit::fit {

// Runs tasks 0..n-1 on up to `threads` threads; results are stored by index.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& task);

// Threads per process when none are asked for: the cores, shared among the
// ranks that mpirun started on this node.
int default_threads();

class RunDistributor {
 public:
  virtual ~RunDistributor() = default;
  // Runs requests[order[0]], requests[order[1]], ... (the order they are
  // handed out in: longest first), this process using `local_threads`
  // threads besides the other ranks; calls done(i, outcome) on this thread as
  // each finishes, in any order.
  virtual void run(const std::vector<RunRequest>& requests, const std::vector<std::size_t>& order, int local_threads,
                   const std::atomic<bool>* stop, const std::function<void(std::size_t, RunOutcome&&)>& done) = 0;
  virtual int ranks() const = 0;
};

// The distributor every RunPool uses (none: local threads only).
void install_distributor(RunDistributor* distributor);
RunDistributor* installed_distributor();

struct RunCounts {
  long executed = 0;  // runs simulated
  long cached = 0;    // runs read from the evaluation cache
};

class RunPool {
 public:
  // cache_folder empty: no cache.
  RunPool(int threads, const std::string& cache_folder);

  // Runs every request (cached ones are read, not run). `cost` orders them
  // longest first (empty: in index order).
  std::vector<RunOutcome> run(const std::vector<RunRequest>& requests, const std::vector<double>& cost,
                              const std::atomic<bool>* stop);
  RunCounts counts() const;
  int threads() const { return threads_; }
  const RunCache* cache() const { return cache_.get(); }

 private:
  int threads_;
  std::unique_ptr<RunCache> cache_;
  mutable std::mutex mutex_;
  RunCounts counts_;
};

}  // namespace sootfit::fit
