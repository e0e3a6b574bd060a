#include <signal.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "commands.hpp"

namespace sootfit::cli {

std::atomic<bool>& stop_requested() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
extern "C" void on_stop_signal(int) { stop_requested().store(true); }
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  // A parent may have started us with them blocked: then a signal sent
  // before now is pending, and is handled here.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
}

bool stop_polling_ends() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return stop_requested().load();
}

void create_output_folder(const std::string& dir) {
  if (dir.empty()) return;  // the current folder
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + dir + ": " + ec.message());
}

FolderLock lock_output_folder(const std::string& dir) {
  create_output_folder(dir);
  return FolderLock(dir);
}

void create_folder_of(const std::string& file) {
  create_output_folder(std::filesystem::path(file).parent_path().string());
}

std::filesystem::path summary_path_for(const std::string& out) {
  const std::filesystem::path out_path(out);
  return out_path.parent_path() / (out_path.stem().string() + ".summary.json");
}

void print_progress(const std::string& what, std::uint64_t step, std::uint64_t total, double time_s, double wall_s) {
  const double fraction = total > 0 ? static_cast<double>(step) / static_cast<double>(total) : 1.0;
  const double eta = fraction > 0 ? wall_s * (1.0 - fraction) / fraction : 0.0;
  std::fprintf(stderr, "%s: step %llu/%llu (%.1f %%), t = %.4g s, %.1f s elapsed, ETA %.1f s\n", what.c_str(),
               static_cast<unsigned long long>(step), static_cast<unsigned long long>(total), 100.0 * fraction, time_s,
               wall_s, eta);
}

void print_quasi_static_progress(const std::string& what, const afm::QuasiStaticProgress& p) {
  const double fraction = p.planned_m > 0 ? std::min(p.travelled_m / p.planned_m, 1.0) : 1.0;
  const double eta = fraction > 0 ? p.wall_s * (1.0 - fraction) / fraction : 0.0;
  std::fprintf(stderr,
               "%s: base travel %.4g of at most %.4g um (%.1f %%), %zu equilibria, %zu snaps, %llu relaxation steps, "
               "%.1f s elapsed, ETA at most %.1f s\n",
               what.c_str(), p.travelled_m * 1e6, p.planned_m * 1e6, 100.0 * fraction, p.equilibria, p.snaps,
               static_cast<unsigned long long>(p.relax_steps), p.wall_s, eta);
}

}  // namespace sootfit::cli
