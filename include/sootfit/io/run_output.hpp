#pragma once
// The files `sootfit simulate` writes: curve.csv, events.csv, summary.json.
#include <string>

#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"

namespace sootfit::io {

// Header time_s,tip_z_m,force_tip_N,force_apparent_N (+ base_z_m when coupled).
void write_curve_csv(const std::string& path, const std::vector<afm::CurveSample>& curve, bool coupled);
// The quasi-static curve, one row per equilibrium: base_z_m,tip_z_m,
// force_tip_N,force_apparent_N,relax_steps, then relaxed (0: the relaxation
// ran out of max_relax_steps) and event (the snap this row ends, 0: none).
void write_quasi_static_curve_csv(const std::string& path, const std::vector<afm::CurveSample>& curve);
// The quasi-static snaps, one row each (afm::SnapEvent).
void write_snap_events_csv(const std::string& path, const std::vector<afm::SnapEvent>& events);
// Header time_s,particle_i,particle_j,energy_J: one row per neck rupture.
void write_events_csv(const std::string& path, const std::vector<dem::NeckBreak>& breaks);
// What was run and how: steps, dt and its choice, particles, necks, timing,
// active interactions, the curve's main features.
nlohmann::json run_summary(const afm::Scene& scene, const afm::Experiment& experiment,
                           const afm::ExperimentResult& result);

}  // namespace sootfit::io
