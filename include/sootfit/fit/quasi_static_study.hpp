#pragma once
// Validation of the quasi-static protocol (`sootfit study quasi_static`,
// README "The quasi-static protocol: validation"), checks b and c of its issue:
//
// b. Dynamics converge to the quasi-static limit. Each quasi-static scene is
//    run again with the dynamic linear protocol at tip speed v (the same
//    start, turnaround, dwell and final height; dynamic_document). The RMS of
//    (dynamic - quasi-static) apparent force, the dynamic curve interpolated
//    at the quasi-static rows on the base-height axis, approach and retract
//    branches apart, relative to the quasi-static peak |force|, must fall as
//    v falls, and be below 3 % at the slowest speed. The rows inside a
//    settling window (v times the settling time at each end of a branch,
//    where the tip's velocity jumps: the start, the turnaround, the stop;
//    and each snap up to v times the settling time after it, or after the
//    dynamic run's own jump when that comes later, as it does near a fold)
//    are left out of
//    that RMS: there the dynamic curve is a transient by construction (a
//    particle in flight, ringing, a dashpot passing the velocity jump on),
//    whose width in base travel is v times a fixed time and so vanishes as
//    v -> 0. The RMS over every row is reported beside it.
// c. The quasi-static curve converges numerically. Halving step_m,
//    force_tolerance_N and min_step_m (and max_step_m when the scene gives
//    it) changes the curve by less than 1 % of the peak force away from
//    events (rows more than one coarse step from every event's base height)
//    and moves each event by less than one coarse step.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"

namespace sootfit::fit {

// ---- the documents of the runs ----

// The dynamic counterpart of a quasi-static scene document: "profile":
// "linear" at approach_speed_m_s = retract_speed_m_s = v, with the same
// start_gap_m, indentation_m, dwell_s and final_height_m, the quasi-static
// keys removed and output.sample_every_steps set. A trigger force has no
// dynamic counterpart: InputError.
nlohmann::json dynamic_document(const nlohmann::json& quasi_static_doc, double speed_m_s,
                                std::uint64_t sample_every_steps, const std::string& file);

// The same quasi-static document with step_m, force_tolerance_N and
// min_step_m halved (the path's values, given or default), and max_step_m
// when the document gives it.
nlohmann::json refined_document(const nlohmann::json& quasi_static_doc, const afm::QuasiStaticPath& path,
                                const std::string& file);

// Samples every this many steps put the dynamic curve's samples at most
// `spacing_m` of base travel apart at speed v.
std::uint64_t sample_every_for(double spacing_m, double speed_m_s, double dt_s);

// ---- the comparisons ----

// check b: a dynamic curve against the quasi-static one.
struct DynamicComparison {
  double rms_approach_rel = 0.0;      // outside the settling windows
  double rms_retract_rel = 0.0;
  double rms_all_approach_rel = 0.0;  // every row
  double rms_all_retract_rel = 0.0;
  double max_rel = 0.0;               // largest |difference| outside the settling windows
  std::size_t rows = 0;               // quasi-static rows compared
  std::size_t rows_settling = 0;      // of them inside a settling window
  double peak_N = 0.0;                // the quasi-static peak |apparent force|
  // The larger of the two branches' RMS; one that is unknown (every row in a
  // window) gives way to the other, and both unknown is unknown.
  double worst_rel() const {
    if (std::isnan(rms_approach_rel)) return rms_retract_rel;
    if (std::isnan(rms_retract_rel)) return rms_approach_rel;
    return std::max(rms_approach_rel, rms_retract_rel);
  }
};
DynamicComparison compare_dynamic(const afm::ExperimentResult& quasi_static, const afm::ExperimentResult& dynamic,
                                  double speed_m_s, double settle_s);

// check c: the curve at half step and tolerance against the scene's.
struct RefinementComparison {
  double rms_away_rel = 0.0;          // on the coarse rows more than one coarse step from every event
  double max_away_rel = 0.0;
  std::size_t rows = 0;               // coarse rows compared
  std::size_t rows_near_events = 0;   // of them left out
  std::size_t events_coarse = 0, events_fine = 0, events_matched = 0;
  double max_event_shift_m = 0.0;     // of a matched event's base height
  double max_event_shift_steps = 0.0; // the same in coarse steps
  double peak_N = 0.0;                // the coarse curve's peak |apparent force|
};
// Events match by branch and kind, in order along the path.
RefinementComparison compare_refinement(const afm::ExperimentResult& coarse, const afm::ExperimentResult& fine,
                                        double coarse_step_m);

// ---- the study ----

struct QuasiStaticStudyOptions {
  std::vector<std::string> scenes;                  // quasi-static scene files
  std::vector<double> speeds_m_s{1.0, 0.3, 0.1, 0.03};
  double settle_s = 2e-9;                           // settling time of the dynamic transients (check b)
  double sample_spacing_fraction = 0.5;             // dynamic samples: this fraction of min_step_m of travel apart
  double tolerance_b = 0.03;                        // RMS at the slowest speed, of the peak force
  double tolerance_c = 0.01;                        // RMS change away from events, of the peak force
  double shift_tolerance_steps = 1.0;               // event shift, coarse steps
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const std::string&)> log;      // one line per run and progress within a run
  std::string command = "sootfit study quasi_static";  // how the study was made, for its report
};

struct QuasiStaticRunInfo {
  std::string label;          // e.g. "quasi-static", "v = 0.03 m/s", "half step"
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
  std::uint64_t steps = 0;    // dynamics or relaxation steps
  std::size_t rows = 0;
  std::size_t unrelaxed = 0;  // quasi-static rows that did not reach equilibrium
  std::string failure;        // e.g. an InstabilityError
};

struct DynamicRow {
  std::string scene;          // the scene's name (file stem)
  double speed_m_s = 0.0;
  DynamicComparison comparison;
  QuasiStaticRunInfo run;
};

struct RefinementRow {
  std::string scene;
  double step_m = 0.0, force_tolerance_N = 0.0, min_step_m = 0.0;
  RefinementComparison comparison;
  QuasiStaticRunInfo coarse, fine;
};

struct SceneInfo {
  std::string name, path;
  double peak_N = 0.0;
  double dt_s = 0.0;
  std::vector<std::string> events;   // "kind at base z (approach|retract)"
  QuasiStaticRunInfo quasi_static;
};

struct QuasiStaticStudy {
  QuasiStaticStudyOptions options;
  std::vector<SceneInfo> scenes;
  std::vector<DynamicRow> dynamic_rows;        // scene by scene, speeds as given
  std::vector<RefinementRow> refinement_rows;
  std::vector<std::string> notes;
  bool complete = true;
  double wall_seconds = 0.0;
};

QuasiStaticStudy run_quasi_static_study(const QuasiStaticStudyOptions& options);

// Check b passes for a scene when its worst-branch RMS falls with the speed
// and is below tolerance_b at the slowest; check c when the RMS change is
// below tolerance_c and every event matched and moved by less than the shift tolerance.
bool check_b_passes(const QuasiStaticStudy& study, const std::string& scene);
bool check_c_passes(const QuasiStaticStudy& study, const std::string& scene);

std::string quasi_static_study_csv(const QuasiStaticStudy& study);
std::string quasi_static_study_markdown(const QuasiStaticStudy& study);
// study.csv and study.md in dir, each written atomically.
void write_quasi_static_study(const std::string& dir, const QuasiStaticStudy& study);

}  // namespace sootfit::fit
