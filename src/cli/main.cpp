// sootfit: DEM simulation of soot aggregates under an AFM tip, and fitting of
// its parameters to measured force curves.
#include <hdf5.h>

#include <iostream>
#include <optional>
#include <vector>

#include "commands.hpp"
#include "sootfit/core/errors.hpp"
#ifdef SOOTFIT_MPI
#include "sootfit/mpi/mpi_runs.hpp"
#endif

int main(int argc, char** argv) {
#ifdef SOOTFIT_MPI
  // Under mpirun: rank 0 runs the command below and farms its forward runs
  // out to the others, which serve runs until it ends (mpi_runs.hpp).
  std::optional<sootfit::mpi::Session> mpi;
  if (sootfit::mpi::launched_by_mpirun()) {
    mpi.emplace(argc, argv, &sootfit::cli::stop_requested());
    if (mpi->rank() > 0) return mpi->serve();
  }
#endif
  // First: a SIGINT or SIGTERM from now on ends the run with 130 (commands.hpp).
  sootfit::cli::install_stop_handlers();
  // The HDF5 writers close every file themselves. Without this, HDF5 closes
  // at exit whatever it still holds, and after a close that failed (a full
  // disk) HDF5 1.10 crashes there, turning a clean error into a segfault.
  H5dont_atexit();
  CLI::App app{"sootfit: DEM simulation of soot aggregates under an AFM tip, fitted to measured force curves"};
  app.require_subcommand(1);
  std::vector<sootfit::cli::Command> commands = {sootfit::cli::add_simulate(app), sootfit::cli::add_fit(app),
                                                 sootfit::cli::add_study(app),
                                                 sootfit::cli::add_synth(app), sootfit::cli::add_recover(app), sootfit::cli::add_aggregate(app), sootfit::cli::add_deposit(app),
                                                 sootfit::cli::add_curves(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (const auto& command : commands) {
      const int code = command();
      if (code >= 0) return code;
    }
  } catch (const sootfit::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const sootfit::InstabilityError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
