#pragma once
// The command-line front end: each subcommand registers its options on the
// CLI11 app and returns the function that runs it.
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/folder_lock.hpp"

namespace sootfit::cli {

using Command = std::function<int()>;

Command add_simulate(CLI::App& app);
Command add_fit(CLI::App& app);
Command add_synth(CLI::App& app);
Command add_recover(CLI::App& app);
Command add_aggregate(CLI::App& app);
Command add_study(CLI::App& app);
Command add_deposit(CLI::App& app);
Command add_curves(CLI::App& app);

// Set by SIGINT / SIGTERM; long runs poll it and stop with what they have.
// main installs the handlers first thing, so that a signal that comes while
// the inputs are read still ends the run with exit code 130.
std::atomic<bool>& stop_requested();
void install_stop_handlers();
// For commands that do not poll stop_requested (aggregate, synth): gives the
// signals their default action back (the process then ends at once), and
// returns true when a stop was requested already (exit with 130).
bool stop_polling_ends();

// Creates an output folder (and its parents) before any work is done; throws
// std::runtime_error "cannot create the output folder DIR: REASON".
void create_output_folder(const std::string& dir);
// create_output_folder, then its lock (core/folder_lock.hpp): one run at a
// time writes a folder; a second one stops with exit code 2.
FolderLock lock_output_folder(const std::string& dir);
// The same for the folder an output file goes into (none for a bare name).
void create_folder_of(const std::string& file);

// The summary written beside an output file OUT of `aggregate` and
// `deposit`: <OUT folder>/<OUT name without extension>.summary.json.
std::filesystem::path summary_path_for(const std::string& out);

// Progress line on stderr: steps, simulated time, elapsed and ETA.
void print_progress(const std::string& what, std::uint64_t step, std::uint64_t total, double time_s, double wall_s);
// One progress line of a quasi-static run: base travel, equilibria, snaps, relaxation steps, ETA.
void print_quasi_static_progress(const std::string& what, const afm::QuasiStaticProgress& p);

}  // namespace sootfit::cli
