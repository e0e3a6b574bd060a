#include "sootfit/io/run_output.hpp"

#include <algorithm>
#include <iomanip>

#include "sootfit/core/atomic_file.hpp"

namespace sootfit::io {

void write_curve_csv(const std::string& path, const std::vector<afm::CurveSample>& curve, bool coupled) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "time_s,tip_z_m,force_tip_N,force_apparent_N" << (coupled ? ",base_z_m" : "") << "\n";
    out << std::setprecision(17);
    for (const afm::CurveSample& s : curve) {
      out << s.time_s << ',' << s.tip_z_m << ',' << s.force_tip_N << ',' << s.force_apparent_N;
      if (coupled) out << ',' << s.base_z_m;
      out << '\n';
    }
  });
}

void write_events_csv(const std::string& path, const std::vector<dem::NeckBreak>& breaks) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "time_s,particle_i,particle_j,energy_J\n" << std::setprecision(17);
    for (const dem::NeckBreak& b : breaks) out << b.time_s << ',' << b.i << ',' << b.j << ',' << b.energy_J << '\n';
  });
}

nlohmann::json run_summary(const afm::Scene& scene, const afm::Experiment& experiment,
                           const afm::ExperimentResult& result) {
  const dem::Simulation& sim = experiment.simulation();
  const dem::TimeStepEstimate& e = sim.time_step_estimate();
  nlohmann::json j;
  j["scene"] = scene.path;
  j["complete"] = result.complete;
  j["steps"] = result.steps_done;
  j["steps_planned"] = scene.steps;
  j["simulated_time_s"] = sim.time_s();
  j["dt_s"] = sim.dt_s();
  j["dt_choice"] = {{"automatic", sim.dt_automatic()},
                    {"stability_limit_s", e.dt_stability_limit_s},
                    {"limit_set_by", e.limit_source},
                    {"coordination", e.coordination},
                    {"recommended_s", e.dt_recommended_s},
                    {"fastest_spring", e.omega_source},
                    {"omega_max_rad_s", e.omega_max_rad_s},
                    {"strongest_damping", e.damping_source},
                    {"damping_rate_max_1_s", e.damping_rate_max_1_s}};
  j["particles"] = sim.state().size();
  j["radius_m"] = scene.dem.particles.radius_m;
  j["necks"] = {{"candidates", scene.neck_summary.candidates},
                {"dropped_loop_closing", scene.neck_summary.dropped_loop_closing},
                {"kept", scene.neck_summary.kept},
                {"rest_length", scene.dem.necks ? nlohmann::json(scene.neck_summary.rest_length) : nlohmann::json()},
                {"max_initial_energy_J", scene.neck_summary.max_initial_energy_J},
                {"overstressed_at_start", scene.neck_summary.overstressed_at_start},
                {"broken", result.breaks.size()},
                {"intact", sim.necks() ? sim.necks()->necks().size() : 0}};
  j["wall_seconds"] = result.wall_seconds;
  j["particle_steps_per_second"] =
      result.wall_seconds > 0 ? static_cast<double>(result.steps_done * sim.state().size()) / result.wall_seconds : 0.0;
  j["interactions"] = sim.active_interactions();
  j["pair_list_builds"] = sim.pair_list() ? sim.pair_list()->builds() : 0;
  j["warnings"] = scene.warnings;
  if (scene.protocol) {
    j["probe_particle"] = scene.probe_particle;
    j["tip_speed_m_s"] = scene.protocol->approach_speed_m_s();
    j["cantilever_mode"] = scene.cantilever.mode == afm::CantileverMode::Filter    ? "filter"
                           : scene.cantilever.mode == afm::CantileverMode::Coupled ? "coupled"
                                                                                  : "none";
  }
  if (!result.curve.empty()) {
    const auto [lo, hi] = std::minmax_element(result.curve.begin(), result.curve.end(), [](const auto& a, const auto& b) {
      return a.force_apparent_N < b.force_apparent_N;
    });
    j["max_compression_force_N"] = hi->force_apparent_N;
    j["max_pull_force_N"] = -lo->force_apparent_N;
  }
  return j;
}

}  // namespace sootfit::io
