#pragma once
// Running the built sootfit executable (SOOTFIT_EXE) from a test as a child
// process: stdout and stderr go to files, the child can get a file-size limit
// (RLIMIT_FSIZE, with SIGXFSZ ignored, so that a write past the limit fails
// with EFBIG as on a full disk), a memory limit and a working directory of its
// own, and it can be signalled and waited for with a deadline.
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace sootfit::test {

struct ChildOptions {
  std::optional<std::uintmax_t> file_size_limit_bytes;      // RLIMIT_FSIZE of the child
  std::optional<std::uintmax_t> address_space_limit_bytes;  // RLIMIT_AS: a safety net for runs that must not allocate
  // The child's working directory (relative arguments are read from there);
  // the test's own when unset. The child exits with 126 if it cannot change to it.
  std::optional<std::filesystem::path> working_dir;
  // Starts the child with SIGINT and SIGTERM blocked: a signal sent at once
  // stays pending until the program unblocks them (sootfit does so first
  // thing in main), so that a test can stop it "at the very start" without
  // racing the program's start-up.
  bool stop_signals_blocked = false;
};

// How a child ended: its exit code, or the signal that killed it.
struct ChildExit {
  int exit_code = -1;     // -1 when killed by a signal
  int signal = 0;         // the signal, when killed by one
  long max_rss_kb = 0;    // its peak resident memory
};

class Child {
 public:
  // Starts SOOTFIT_EXE with args (without the program name).
  Child(const std::vector<std::string>& args, const std::filesystem::path& stdout_file,
        const std::filesystem::path& stderr_file, const ChildOptions& options = {});
  ~Child();  // a child still running is killed (SIGKILL) and reaped
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool running();                 // false once it has ended (it is then reaped)
  void send(int signal) const;
  // Waits at most timeout; nullopt if it is still running then.
  std::optional<ChildExit> wait_for(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  std::optional<ChildExit> exit_;
};

struct RunResult {
  int exit_code = -1;  // -1 when killed by a signal (or still running after 10 minutes)
  std::string out, err;
  long max_rss_kb = 0;
  double wall_seconds = 0;
};

// Runs SOOTFIT_EXE with args to the end; its stdout and stderr are kept in
// dir/stdout.txt and dir/stderr.txt.
RunResult run_sootfit(const std::vector<std::string>& args, const std::filesystem::path& dir,
                      const ChildOptions& options = {});

}  // namespace sootfit::test
