#include "sootfit/fit/run_pool.hpp"

#include <sched.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <numeric>
#include <thread>

namespace sootfit::fit {

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& task) {
  const std::size_t workers = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(threads, 1)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) task(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) {
    pool.emplace_back([&]() {
      for (std::size_t i = next++; i < n; i = next++) {
        try {
          task(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
        }
      }
    });
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

int default_threads() {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // The cores this process may run on: mpirun binds a rank to one core (or
  // to a set of them) unless told --bind-to none.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const int usable = sched_getaffinity(0, sizeof allowed, &allowed) == 0 ? CPU_COUNT(&allowed) : cores;
  if (usable < cores) return std::max(1, usable);
  // Unbound: the cores shared among the ranks mpirun started on this node.
  const char* local_ranks = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const int ranks = local_ranks ? std::max(1, std::atoi(local_ranks)) : 1;
  return std::max(1, cores / ranks);
}

namespace {
RunDistributor* g_distributor = nullptr;
}

void install_distributor(RunDistributor* distributor) { g_distributor = distributor; }
RunDistributor* installed_distributor() { return g_distributor; }

RunPool::RunPool(int threads, const std::string& cache_folder)
    : threads_(threads > 0 ? threads : default_threads()),
      cache_(cache_folder.empty() ? nullptr : std::make_unique<RunCache>(cache_folder)) {}

RunCounts RunPool::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

std::vector<RunOutcome> RunPool::run(const std::vector<RunRequest>& requests, const std::vector<double>& cost,
                                     const std::atomic<bool>* stop) {
  std::vector<RunOutcome> out(requests.size());
  std::vector<std::string> keys(requests.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    if (cache_) {
      keys[i] = run_key(requests[i]);
      if (std::optional<RunOutcome> hit = cache_->find(keys[i])) {
        out[i] = std::move(*hit);
        std::lock_guard<std::mutex> lock(mutex_);
        ++counts_.cached;
        continue;
      }
    }
    todo.push_back(i);
  }
  // Longest first, ties in index order: the slowest runs do not start last.
  if (!cost.empty()) {
    std::stable_sort(todo.begin(), todo.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  }
  const auto finished = [&](std::size_t i, RunOutcome&& o) {
    if (cache_) cache_->store(keys[i], o);  // at once: a kill later loses nothing that finished
    out[i] = std::move(o);
    std::lock_guard<std::mutex> lock(mutex_);
    counts_.executed += out[i].status != RunStatus::Interrupted;
  };
  if (RunDistributor* d = installed_distributor(); d && d->ranks() > 1) {
    d->run(requests, todo, threads_, stop, finished);
  } else {
    parallel_for(todo.size(), threads_, [&](std::size_t t) { finished(todo[t], execute(requests[todo[t]], stop)); });
  }
  return out;
}

}  // namespace sootfit::fit
