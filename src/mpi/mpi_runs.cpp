#include "sootfit/mpi/mpi_runs.hpp"

#include <mpi.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <limits>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <fstream>
#include <optional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sootfit/core/byte_buffer.hpp"
#include "sootfit/fit/forward_run.hpp"
#include "sootfit/fit/run_pool.hpp"

namespace sootfit::mpi {

namespace {

enum Tag : int { kHello = 1, kTask = 2, kCancel = 3, kResult = 4, kShutdown = 5 };

// How long a rank with nothing to do waits before it looks for messages
// again: from kPollFirst after something happened, doubling up to kPollLast
// (a blocking MPI_Probe would spin a core; a fixed short sleep would wake the
// core running a forward run thousands of times a second).
constexpr auto kPollFirst = std::chrono::microseconds(50);
constexpr auto kPollLast = std::chrono::microseconds(1000);

class Backoff {
 public:
  void reset() { wait_ = kPollFirst; }
  // The wait to take now; the next one is twice as long.
  std::chrono::microseconds next() {
    const auto now = wait_;
    wait_ = std::min(2 * wait_, std::chrono::duration_cast<std::chrono::microseconds>(kPollLast));
    return now;
  }
  void wait() { std::this_thread::sleep_for(next()); }

 private:
  std::chrono::microseconds wait_ = kPollFirst;
};

void send_bytes(const std::string& bytes, int to, int tag) {
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("an MPI message of " + std::to_string(bytes.size()) + " bytes is too long");
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD);
}

// Receives the message that MPI_Probe/MPI_Iprobe reported in `status`.
std::string receive_bytes(const MPI_Status& status) {
  int n = 0;
  MPI_Get_count(&status, MPI_BYTE, &n);
  std::string bytes(static_cast<std::size_t>(n), '\0');
  MPI_Recv(bytes.data(), n, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}

std::string host_name() {
  char name[256] = {};
  gethostname(name, sizeof name - 1);
  return name;
}

// How long after a SIGTERM rank 0 looks for a dead rank on its host.
constexpr auto kDeadRankGrace = std::chrono::milliseconds(500);

// A process on this host that has ended: no such process, or a zombie not yet reaped.
bool gone(long pid) {
  if (kill(static_cast<pid_t>(pid), 0) != 0) return errno == ESRCH;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const std::size_t paren = text.rfind(')');
  return paren != std::string::npos && paren + 2 < text.size() && text[paren + 2] == 'Z';
}

std::string task_message(std::uint64_t id, const std::string& payload) {
  ByteWriter out;
  out.put(id);
  out.put_string(payload);
  return out.take();
}

}  // namespace

bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr ||
         std::getenv("PMI_RANK") != nullptr;
}

// Rank 0's side: a thread that makes every MPI call after the start, hands
// out the queued runs to free slots (every rank's threads, rank 0's own
// included) and collects their outcomes for the batches waiting on them.
struct Session::Dispatcher final : fit::RunDistributor {
  struct Batch {
    std::vector<std::pair<std::size_t, fit::RunOutcome>> finished;
    std::size_t remaining = 0;
    const std::atomic<bool>* stop = nullptr;
    std::condition_variable cv;
  };
  struct Task {
    std::uint64_t id = 0;
    const fit::RunRequest* request = nullptr;
    Batch* batch = nullptr;
    std::size_t index = 0;
    int rank = -1;
    bool cancel_sent = false;
    std::atomic<bool> cancel{false};
    std::thread local;  // rank 0's own runs
  };
  struct Rank {
    int capacity = 1, busy = 0;
    long pid = 0;
    std::string host;
  };

  Dispatcher(int size, const std::atomic<bool>* stop_signal) : stop_signal_(stop_signal), ranks_(static_cast<std::size_t>(size)) {
    ranks_[0].capacity = fit::default_threads();
    ranks_[0].pid = getpid();
    ranks_[0].host = host_name();
    for (int r = 1; r < size; ++r) {
      MPI_Status status;
      MPI_Probe(r, kHello, MPI_COMM_WORLD, &status);
      const std::string bytes = receive_bytes(status);
      ByteReader hello(bytes);
      Rank& rank = ranks_[static_cast<std::size_t>(r)];
      rank.capacity = std::max(1, hello.get<std::int32_t>());
      rank.pid = static_cast<long>(hello.get<std::int64_t>());
      rank.host = hello.get_string();
    }
    thread_ = std::thread([this] { loop(); });
    watchdog_ = std::thread([this] { watch(); });
  }

  ~Dispatcher() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      shutdown_ = true;
    }
    wake_.notify_one();
    thread_.join();
    ending_ = true;
    watchdog_.join();
  }

  int ranks() const override { return static_cast<int>(ranks_.size()); }

  void run(const std::vector<fit::RunRequest>& requests, const std::vector<std::size_t>& order, int local_threads,
           const std::atomic<bool>* stop, const std::function<void(std::size_t, fit::RunOutcome&&)>& done) override {
    Batch batch;
    batch.remaining = order.size();
    batch.stop = stop;
    std::unique_lock<std::mutex> lock(mutex_);
    ranks_[0].capacity = std::max(1, local_threads);
    for (std::size_t i : order) {
      auto task = std::make_unique<Task>();
      task->id = next_id_++;
      task->request = &requests[i];
      task->batch = &batch;
      task->index = i;
      pending_.push_back(std::move(task));
    }
    woken_ = true;
    wake_.notify_one();
    // The batch lives on this stack: whatever `done` throws (a cache entry
    // that cannot be written), wait for the batch's last run before leaving.
    std::exception_ptr error;
    while (true) {
      batch.cv.wait(lock, [&] { return !batch.finished.empty() || batch.remaining == 0; });
      std::vector<std::pair<std::size_t, fit::RunOutcome>> finished = std::move(batch.finished);
      batch.finished.clear();
      const bool last = batch.remaining == 0;
      lock.unlock();
      for (auto& [i, outcome] : finished) {
        try {
          if (!error) done(i, std::move(outcome));
        } catch (...) {
          error = std::current_exception();
        }
      }
      if (last) break;
      lock.lock();
    }
    if (error) std::rethrow_exception(error);
  }

 private:
  const std::atomic<bool>* stop_signal_;
  std::vector<Rank> ranks_;
  std::mutex mutex_;
  std::deque<std::unique_ptr<Task>> pending_;
  std::map<std::uint64_t, std::unique_ptr<Task>> in_flight_;
  std::vector<std::pair<std::uint64_t, fit::RunOutcome>> local_done_;
  std::uint64_t next_id_ = 0;
  bool shutdown_ = false;
  // The runs each rank holds, by id, for the message when one dies: kept
  // apart from mutex_, which the dispatcher may hold in an MPI call that a
  // dead rank never completes.
  std::mutex held_mutex_;
  std::map<int, std::map<std::uint64_t, std::string>> held_;
  std::atomic<bool> ending_{false};
  std::thread watchdog_;
  // Wakes the dispatcher from its wait at once: new runs queued, a local run done.
  std::condition_variable wake_;
  bool woken_ = false;
  std::thread thread_;

  static bool stopped(const Batch& b) { return b.stop && b.stop->load(); }

  // A free slot: the other ranks first, then rank 0's threads; -1 if none.
  int free_rank() const {
    for (std::size_t r = 1; r < ranks_.size(); ++r) {
      if (ranks_[r].busy < ranks_[r].capacity) return static_cast<int>(r);
    }
    return ranks_[0].busy < ranks_[0].capacity ? 0 : -1;
  }

  void start(std::unique_ptr<Task> task, int rank) {
    Task* t = task.get();
    t->rank = rank;
    ++ranks_[static_cast<std::size_t>(rank)].busy;
    in_flight_[t->id] = std::move(task);
    {
      std::lock_guard<std::mutex> lock(held_mutex_);
      held_[rank][t->id] = t->request->label;
    }
    if (rank == 0) {
      t->local = std::thread([this, t] {
        fit::RunOutcome o = fit::execute(*t->request, &t->cancel);
        std::lock_guard<std::mutex> lock(mutex_);
        local_done_.emplace_back(t->id, std::move(o));
        woken_ = true;
        wake_.notify_one();
      });
    } else {
      send_bytes(task_message(t->id, fit::encode(*t->request)), rank, kTask);
    }
  }

  void complete(std::uint64_t id, fit::RunOutcome&& outcome) {
    const auto it = in_flight_.find(id);
    if (it == in_flight_.end()) return;
    Task& t = *it->second;
    {
      std::lock_guard<std::mutex> lock(held_mutex_);
      held_[t.rank].erase(id);
    }
    --ranks_[static_cast<std::size_t>(t.rank)].busy;
    if (t.local.joinable()) t.local.join();
    t.batch->finished.emplace_back(t.index, std::move(outcome));
    --t.batch->remaining;
    t.batch->cv.notify_all();
    in_flight_.erase(it);
  }

  // Batches whose stop was requested: queued runs end as interrupted, and
  // the ranks running theirs are asked to stop them.
  void cancel_stopped() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      Task& t = **it;
      if (!stopped(*t.batch)) {
        ++it;
        continue;
      }
      fit::RunOutcome interrupted;
      interrupted.status = fit::RunStatus::Interrupted;
      t.batch->finished.emplace_back(t.index, std::move(interrupted));
      --t.batch->remaining;
      t.batch->cv.notify_all();
      it = pending_.erase(it);
    }
    for (auto& [id, task] : in_flight_) {
      if (task->cancel_sent || !stopped(*task->batch)) continue;
      task->cancel_sent = true;
      task->cancel = true;
      if (task->rank > 0) send_bytes(task_message(id, ""), task->rank, kCancel);
    }
  }

  // After SIGTERM (or SIGINT): mpirun ends the job this way when a rank died.
  // A rank on this host that is gone is named with the runs it held, and the
  // process ends at once (mpirun kills it soon); the runs finished so far are
  // in the evaluation cache already. Without a dead rank it is a stop request.
  // A thread of its own: the dispatcher may be stuck in a receive from the
  // dead rank.
  void watch() {
    std::optional<std::chrono::steady_clock::time_point> stop_seen;
    while (!ending_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (!stop_signal_ || !stop_signal_->load()) continue;
      // mpirun may not have reaped the dead rank yet: look again for a while.
      const auto now = std::chrono::steady_clock::now();
      if (!stop_seen) stop_seen = now;
      if (now - *stop_seen > kDeadRankGrace) continue;
      std::string message;
      for (std::size_t r = 1; r < ranks_.size(); ++r) {
        const Rank& rank = ranks_[r];
        if (rank.host != ranks_[0].host || !gone(rank.pid)) continue;
        std::string held;
        {
          std::lock_guard<std::mutex> lock(held_mutex_);
          for (const auto& [id, label] : held_[static_cast<int>(r)]) held += (held.empty() ? "" : "; ") + label;
        }
        message += "error: MPI rank " + std::to_string(r) + " (pid " + std::to_string(rank.pid) + " on " + rank.host +
                   ") died while it held " + (held.empty() ? std::string("no run") : "the run " + held) +
                   "; the job ends (mpirun stops every rank), and every forward run finished so far is in the "
                   "evaluation cache of the report folder (cache/): run the same command again to resume from it\n";
      }
      if (message.empty()) continue;
      std::fputs(message.c_str(), stderr);
      std::fflush(stderr);
      std::_Exit(1);
    }
  }

  void loop() {
    Backoff backoff;
    while (true) {
      bool busy = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (shutdown_ && pending_.empty() && in_flight_.empty()) break;
        cancel_stopped();
        for (int r = free_rank(); r >= 0 && !pending_.empty(); r = free_rank()) {
          std::unique_ptr<Task> task = std::move(pending_.front());
          pending_.pop_front();
          start(std::move(task), r);
          busy = true;
        }
        for (auto& [id, outcome] : local_done_) complete(id, std::move(outcome));
        busy = busy || !local_done_.empty();
        local_done_.clear();
      }
      int flag = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, kResult, MPI_COMM_WORLD, &flag, &status);
      if (flag) {
        const std::string bytes = receive_bytes(status);
        ByteReader in(bytes);
        const auto id = in.get<std::uint64_t>();
        fit::RunOutcome outcome = fit::decode_outcome(in.get_string());
        std::lock_guard<std::mutex> lock(mutex_);
        complete(id, std::move(outcome));
        busy = true;
      }
      if (busy) {
        backoff.reset();
      } else {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait_for(lock, backoff.next(), [&] { return woken_ || shutdown_; });
        woken_ = false;
      }
    }
    for (std::size_t r = 1; r < ranks_.size(); ++r) send_bytes("", static_cast<int>(r), kShutdown);
  }
};

Session::Session(int& argc, char**& argv, const std::atomic<bool>* stop) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    std::fputs("error: this MPI library does not offer MPI_THREAD_SERIALIZED, which sootfit needs\n", stderr);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (rank_ == 0 && size_ > 1) {
    dispatcher_ = std::make_unique<Dispatcher>(size_, stop);
    fit::install_distributor(dispatcher_.get());
  }
}

Session::~Session() {
  fit::install_distributor(nullptr);
  dispatcher_.reset();
  MPI_Finalize();
}

int Session::serve() {
  // mpirun ends a job whose rank died with SIGTERM to the others, then
  // SIGKILL: a serving rank waits for the SIGKILL, so that rank 0 finds the
  // dead rank still the only one gone.
  std::signal(SIGTERM, SIG_IGN);
  std::signal(SIGINT, SIG_IGN);
  {
    ByteWriter hello;
    hello.put<std::int32_t>(fit::default_threads());
    hello.put<std::int64_t>(getpid());
    hello.put_string(host_name());
    send_bytes(hello.take(), 0, kHello);
  }
  struct Running {
    std::thread thread;
    std::atomic<bool> cancel{false};
  };
  std::map<std::uint64_t, std::unique_ptr<Running>> running;
  std::mutex done_mutex;
  std::vector<std::pair<std::uint64_t, std::string>> done;
  bool shutdown = false;
  Backoff backoff;
  while (!shutdown || !running.empty()) {
    bool busy = false;
    int flag = 0;
    MPI_Status status;
    if (!shutdown) MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      busy = true;
      const std::string bytes = receive_bytes(status);
      if (status.MPI_TAG == kShutdown) {
        shutdown = true;
        for (auto& [id, r] : running) r->cancel = true;
      } else {
        ByteReader in(bytes);
        const auto id = in.get<std::uint64_t>();
        const std::string payload = in.get_string();
        if (status.MPI_TAG == kCancel) {
          if (const auto it = running.find(id); it != running.end()) it->second->cancel = true;
        } else if (status.MPI_TAG == kTask) {
          auto r = std::make_unique<Running>();
          Running* slot = r.get();
          const int rank = rank_;
          slot->thread = std::thread([&done, &done_mutex, slot, id, payload, rank] {
            fit::RunOutcome o;
            try {
              o = fit::execute(fit::decode_request(payload), &slot->cancel);
            } catch (const std::exception& e) {
              o = fit::RunOutcome{};
              o.status = fit::RunStatus::BadInput;
              o.error_problem = "MPI rank " + std::to_string(rank) + " could not run it: " + e.what();
            }
            std::lock_guard<std::mutex> lock(done_mutex);
            done.emplace_back(id, fit::encode(o));
          });
          running[id] = std::move(r);
        }
      }
    }
    std::vector<std::pair<std::uint64_t, std::string>> finished;
    {
      std::lock_guard<std::mutex> lock(done_mutex);
      finished.swap(done);
    }
    for (auto& [id, outcome] : finished) {
      running[id]->thread.join();
      running.erase(id);
      if (!shutdown) send_bytes(task_message(id, outcome), 0, kResult);
      busy = true;
    }
    if (busy) backoff.reset();
    else backoff.wait();
  }
  return 0;
}

}  // namespace sootfit::mpi
