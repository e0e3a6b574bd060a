#include "subprocess.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <pthread.h>

#include <csignal>
#include <stdexcept>
#include <thread>

#include "scratch.hpp"

namespace sootfit::test {
namespace {

// AddressSanitizer reserves terabytes of address space for its shadow memory,
// so an instrumented child cannot start under an address-space limit; the
// limit is only a safety net, and the tests check the peak memory anyway.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

}  // namespace

Child::Child(const std::vector<std::string>& args, const std::filesystem::path& stdout_file,
             const std::filesystem::path& stderr_file, const ChildOptions& options) {
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls.
  static const std::string exe = SOOTFIT_EXE;
  std::vector<std::string> argv_text{exe};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = stdout_file.string(), err = stderr_file.string();
  const std::string working_dir = options.working_dir ? options.working_dir->string() : std::string();
  rlimit file_size{}, address_space{};
  if (options.file_size_limit_bytes) file_size.rlim_cur = file_size.rlim_max = *options.file_size_limit_bytes;
  const bool limit_address_space = options.address_space_limit_bytes && !kAddressSanitizer;
  if (limit_address_space)
    address_space.rlim_cur = address_space.rlim_max = *options.address_space_limit_bytes;

  // The stop signals are blocked across fork, so that one sent as soon as the
  // constructor returns reaches the child with the mask it is meant to have.
  sigset_t stop_signals, parent_mask;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  ::pthread_sigmask(SIG_BLOCK, &stop_signals, &parent_mask);
  pid_ = ::fork();
  if (pid_ != 0) ::pthread_sigmask(SIG_SETMASK, &parent_mask, nullptr);
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    sigset_t mask;
    sigemptyset(&mask);
    if (options.stop_signals_blocked) mask = stop_signals;
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &mask, nullptr);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0) ::_exit(126);
    ::dup2(o, 1);
    ::dup2(e, 2);
    if (options.working_dir && ::chdir(working_dir.c_str()) != 0) ::_exit(126);
    if (options.file_size_limit_bytes) {
      ::signal(SIGXFSZ, SIG_IGN);  // kept across exec: a write past the limit fails with EFBIG
      if (::setrlimit(RLIMIT_FSIZE, &file_size) != 0) ::_exit(125);
    }
    if (limit_address_space && ::setrlimit(RLIMIT_AS, &address_space) != 0) ::_exit(125);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
}

Child::~Child() {
  if (running()) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
}

bool Child::running() {
  if (exit_) return false;
  int status = 0;
  rusage usage{};
  const pid_t done = ::wait4(pid_, &status, WNOHANG, &usage);
  if (done == 0) return true;
  ChildExit e;
  e.max_rss_kb = usage.ru_maxrss;
  if (done == pid_ && WIFEXITED(status)) e.exit_code = WEXITSTATUS(status);
  if (done == pid_ && WIFSIGNALED(status)) e.signal = WTERMSIG(status);
  exit_ = e;
  return false;
}

void Child::send(int signal) const {
  if (!exit_) ::kill(pid_, signal);
}

std::optional<ChildExit> Child::wait_for(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return exit_;
}

RunResult run_sootfit(const std::vector<std::string>& args, const std::filesystem::path& dir,
                      const ChildOptions& options) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  RunResult r;
  const auto start = std::chrono::steady_clock::now();
  {
    Child child(args, out, err, options);
    if (const auto e = child.wait_for(std::chrono::minutes(10))) {
      r.exit_code = e->exit_code;
      r.max_rss_kb = e->max_rss_kb;
    }
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace sootfit::test
