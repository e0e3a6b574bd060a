// sootfit simulate SCENE [-o DIR]: runs one scene and writes its outputs.
#include <filesystem>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/io/run_output.hpp"
#include "sootfit/io/scene_reader.hpp"
#include "sootfit/io/trajectory.hpp"

namespace sootfit::cli {

namespace {

struct SimulateOptions {
  std::string scene;
  std::string out_dir;
  std::vector<std::string> sets;
  bool quiet = false;
};

// An unstable run still says what happened: summary.json with the message.
void write_unstable_summary(const std::filesystem::path& dir, const std::string& scene, const std::string& message) {
  const nlohmann::json summary = {{"scene", scene}, {"complete", false}, {"unstable", true}, {"error", message}};
  write_file_atomic((dir / "summary.json").string(), summary.dump(2) + "\n");
}

int run_simulate(const SimulateOptions& o) {
  std::vector<io::SceneOverride> overrides;
  for (const std::string& s : o.sets) overrides.push_back(io::SceneOverride::parse(s));
  const afm::Scene scene = io::read_scene(o.scene, overrides);
  for (const std::string& w : scene.warnings) std::cerr << "warning: " << o.scene << ": " << w << "\n";

  const std::string dir =
      o.out_dir.empty() ? (std::filesystem::path("out") / std::filesystem::path(o.scene).stem()).string() : o.out_dir;
  const FolderLock lock = lock_output_folder(dir);

  const std::filesystem::path d(dir);
  std::optional<afm::Experiment> made;
  try {
    made.emplace(scene);
  } catch (const InstabilityError& e) {
    write_unstable_summary(d, o.scene, e.what());
    throw;
  }
  afm::Experiment& experiment = *made;
  afm::RunOptions run;
  if (!o.quiet) {
    run.progress = [](std::uint64_t step, std::uint64_t total, double t, double wall) {
      print_progress("simulate", step, total, t, wall);
    };
    run.quasi_static_progress = [](const afm::QuasiStaticProgress& p) { print_quasi_static_progress("simulate", p); };
  }
  run.stop = &stop_requested();
  std::optional<io::TrajectoryWriter> trajectory;
  if (scene.output.trajectory_every_steps > 0) {
    const dem::NeckModel* necks = experiment.simulation().necks();
    trajectory.emplace((d / "trajectory.h5").string(),
                       io::TrajectoryInfo{scene.dem.positions_m.size(), scene.dem.particles.radius_m,
                                          necks ? necks->bonded_pairs() : std::vector<dem::PairIndex>{}, SOOTFIT_VERSION});
    run.frame = [&trajectory](std::uint64_t step, const dem::Simulation& sim, const dem::Vec3& tip) {
      trajectory->append(step, sim.time_s(), sim.state().x, tip);
    };
  }
  afm::ExperimentResult result;
  try {
    result = experiment.run(run);
  } catch (const InstabilityError& e) {
    write_unstable_summary(d, o.scene, e.what());
    throw;
  }
  if (trajectory) trajectory->close();

  if (result.quasi_static) {
    io::write_quasi_static_curve_csv((d / "curve.csv").string(), result.curve);
    io::write_snap_events_csv((d / "events.csv").string(), result.events);
    io::write_events_csv((d / "ruptures.csv").string(), result.breaks);
  } else {
    if (scene.tip) {
      io::write_curve_csv((d / "curve.csv").string(), result.curve,
                          scene.cantilever.mode == afm::CantileverMode::Coupled);
    }
    io::write_events_csv((d / "events.csv").string(), result.breaks);
  }
  const nlohmann::json summary = io::run_summary(scene, experiment, result);
  write_file_atomic((d / "summary.json").string(), summary.dump(2) + "\n");

  std::cout << "simulated " << result.steps_done << " steps of " << scene.dem.positions_m.size() << " particles ("
            << summary["particle_steps_per_second"].get<double>() / 1e6 << " million particle-steps/s), "
            << result.breaks.size() << " neck ruptures\n";
  if (result.quasi_static) {
    std::cout << "quasi-static: " << result.curve.size() << " equilibria, " << result.events.size() << " snaps, "
              << summary["quasi_static"]["relax_steps_per_equilibrium"].get<double>() << " relaxation steps per equilibrium\n";
    for (const std::string& w : result.warnings) std::cerr << "warning: " << w << "\n";
    if (result.unrelaxed_steps > 0) {
      std::cerr << "warning: " << result.unrelaxed_steps
                << " equilibria were not reached within max_relax_steps (curve.csv column relaxed = 0)\n";
    }
  }
  if (summary.contains("max_pull_force_N")) {
    std::cout << "max compression " << summary["max_compression_force_N"].get<double>() * 1e9 << " nN, max pull "
              << summary["max_pull_force_N"].get<double>() * 1e9 << " nN\n";
  }
  std::cout << "outputs in " << dir << "\n";
  if (!result.complete) {
    std::cerr << "simulate: interrupted; the outputs hold the run up to step " << result.steps_done
              << " (summary.json: \"complete\": false)\n";
    return 130;
  }
  return 0;
}

}  // namespace

Command add_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("simulate", "Run one scene: a DEM simulation of an AFM experiment (or any scene)");
  sub->add_option("scene", o->scene, "Scene file (JSON; format in data/scenes/README.md)")->required();
  sub->add_option("-o,--out", o->out_dir, "Output folder (default: out/<scene name>)");
  sub->add_option("--set", o->sets, "Override a scene value: dotted.key=value (repeatable)");
  sub->add_flag("-q,--quiet", o->quiet, "No progress lines on stderr");
  sub->footer(
      "Writes DIR/curve.csv (time_s,tip_z_m,force_tip_N,force_apparent_N[,base_z_m]) when the scene has a tip,\n"
      "DIR/events.csv (neck ruptures) and DIR/summary.json. The quasi-static protocol writes instead\n"
      "DIR/curve.csv (base_z_m,tip_z_m,force_tip_N,force_apparent_N,relax_steps,relaxed,event), one row per\n"
      "equilibrium, DIR/events.csv (one row per snap) and DIR/ruptures.csv (neck ruptures). Exit codes: 0 done, 2 bad input,\n"
      "3 unstable simulation, 130 interrupted (outputs hold what was reached).");
  return [sub, o]() { return sub->parsed() ? run_simulate(*o) : -1; };
}

}  // namespace sootfit::cli
