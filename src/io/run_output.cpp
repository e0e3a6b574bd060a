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

void write_quasi_static_curve_csv(const std::string& path, const std::vector<afm::CurveSample>& curve) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "base_z_m,tip_z_m,force_tip_N,force_apparent_N,relax_steps,relaxed,event\n" << std::setprecision(17);
    for (const afm::CurveSample& s : curve) {
      out << s.base_z_m << ',' << s.tip_z_m << ',' << s.force_tip_N << ',' << s.force_apparent_N << ',' << s.relax_steps
          << ',' << (s.relaxed ? 1 : 0) << ',' << s.event << '\n';
    }
  });
}

void write_snap_events_csv(const std::string& path, const std::vector<afm::SnapEvent>& events) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "event,kind,base_z_m,step_m,row_before,row_after,force_apparent_before_N,force_apparent_after_N,"
           "energy_released_J,necks_broken\n"
        << std::setprecision(17);
    for (const afm::SnapEvent& e : events) {
      out << e.id << ',' << e.kind << ',' << e.base_z_m << ',' << e.step_m << ',' << e.row_before << ',' << e.row_after
          << ',' << e.force_apparent_before_N << ',' << e.force_apparent_after_N << ',' << e.energy_released_J << ','
          << e.necks_broken << '\n';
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
                {"selection", scene.neck_summary.from_list ? "list" : "forest"},
                {"kept", scene.neck_summary.kept},
                {"rest_length", scene.dem.necks ? nlohmann::json(scene.neck_summary.rest_length) : nlohmann::json()},
                {"max_initial_energy_J", scene.neck_summary.max_initial_energy_J},
                {"overstressed_at_start", scene.neck_summary.overstressed_at_start},
                {"broken", result.breaks.size()},
                {"intact", sim.necks() ? sim.necks()->necks().size() : 0}};
  // Only a forest selection drops loop-closing pairs; an explicit list keeps what it names.
  if (!scene.neck_summary.from_list) j["necks"]["dropped_loop_closing"] = scene.neck_summary.dropped_loop_closing;
  j["wall_seconds"] = result.wall_seconds;
  j["particle_steps_per_second"] =
      result.wall_seconds > 0 ? static_cast<double>(result.steps_done * sim.state().size()) / result.wall_seconds : 0.0;
  j["interactions"] = sim.active_interactions();
  j["pair_list_builds"] = sim.pair_list() ? sim.pair_list()->builds() : 0;
  j["warnings"] = scene.warnings;
  if (scene.quasi_static) {
    const afm::QuasiStaticPath& q = *scene.quasi_static;
    std::uint64_t relax_steps = 0, most = 0;
    for (const afm::CurveSample& s : result.curve) {
      relax_steps += s.relax_steps;
      most = std::max(most, s.relax_steps);
    }
    const double rows = static_cast<double>(std::max<std::size_t>(result.curve.size(), 1));
    j["quasi_static"] = {{"equilibria", result.curve.size()},
                         {"snaps", result.events.size()},
                         {"unrelaxed_steps", result.unrelaxed_steps},
                         {"relax_steps_total", relax_steps},
                         {"relax_steps_per_equilibrium", static_cast<double>(relax_steps) / rows},
                         {"relax_steps_most", most},
                         {"step_m", q.step_m},
                         {"min_step_m", q.min_step_m},
                         {"max_step_m", q.max_step_m},
                         {"force_tolerance_N", q.force_tolerance_N},
                         {"max_relax_steps", q.max_relax_steps},
                         {"active_set", q.active_set},
                         {"relax_moving_share", result.relaxation_steps > 0
                                                    ? static_cast<double>(result.relaxation_particle_steps) /
                                                          (static_cast<double>(result.relaxation_steps) *
                                                           static_cast<double>(sim.state().size()))
                                                    : 1.0}};
    nlohmann::json warnings = j["warnings"];
    for (const std::string& w : result.warnings) warnings.push_back(w);
    if (result.unrelaxed_steps > 0) {
      warnings.push_back(std::to_string(result.unrelaxed_steps) +
                         " equilibria were not reached within max_relax_steps (curve.csv column relaxed = 0): raise "
                         "max_relax_steps or force_tolerance_N");
    }
    j["warnings"] = warnings;
  }
  if (scene.protocol) {
    j["probe_particle"] = scene.probe_particle;
    if (scene.quasi_static) j["protocol"] = "quasi_static";
    else j["tip_speed_m_s"] = scene.protocol->approach_speed_m_s();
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
