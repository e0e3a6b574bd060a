#pragma once
// The "error against run time" study (`sootfit study`).
//
// Fidelity: for one scene, each fidelity knob is swept on its own around the
// scene's settings, and every setting's apparent-force curve is compared with
// that knob's reference (its finest setting):
//   dt_fraction         time.dt_s as a fraction of the stability limit
//                       (time.steps and output.sample_every_steps scaled so that
//                       the simulated span and the sampling in time stay the
//                       same); reference: the smallest fraction.
//   speed_factor        the tip speed times the factor, every protocol time
//                       (dwell, turnaround, t_rev, duration) divided by it and the
//                       smooth-reversal sharpness multiplied by it, so that the
//                       tip path z(t v / v_ref) is the same; time.steps and
//                       output.sample_every_steps divided by it; reference: the
//                       smallest factor (the scene's speed for factor 1).
//   cutoff_gap_R        hamaker.cutoff_gap_m in units of the particle radius;
//                       reference: the largest.
//   filter_every_steps  cantilever.filter_every_steps (filter mode only);
//                       reference: the smallest.
// Errors are those of force_apparent_N, on the reference's samples, relative
// to the reference's peak |force|. The speed knob compares at equal tip
// displacement: both curves are put on the time at the reference speed,
// t v / v_ref, on which the tip heights coincide (the legs of the path and a
// dwell stay apart, unlike on tip_z itself); the other knobs compare on time.
//
// Pipelines: synthetic recovery (run_recovery) of one fit configuration with
// its optimiser pipeline replaced by each candidate pipeline in turn.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/recovery.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

// ---- fidelity ----

struct FidelityOptions {
  std::vector<io::SceneOverride> overrides;  // applied to the scene first (--set)
  std::vector<double> dt_fractions{0.05, 0.1, 0.2, 0.35, 0.5, 0.7};
  bool include_scene_dt = true;              // add the scene's own dt to the dt sweep
  std::vector<double> speed_factors{1, 2, 4, 8};
  std::vector<double> cutoff_multiples{1.0, 0.5, 0.25, 0.1};
  std::vector<int> filter_every_steps{1, 4, 16, 64};
  // Quasi-static scenes (which have no speed and no filter): factors on the
  // scene's protocol.step_m, force_tolerance_N and min_step_m.
  std::vector<double> step_factors{0.25, 0.5, 1, 2};
  std::vector<double> force_tolerance_factors{0.1, 0.3, 1, 3};
  std::vector<double> min_step_factors{0.25, 0.5, 1, 2};
  double tolerance = 0.02;                   // recommendation: max error below this fraction of the peak
  double timing_tolerance = 0.1;             // recommendation: CPU times within this fraction count as equal
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const std::string&)> log;  // one line per run
  std::function<void(std::uint64_t, std::uint64_t, double, double)> progress;  // within a run
};

struct FidelityRow {
  std::string knob;
  double value = 0.0;
  std::string setting;          // what the value means, e.g. "dt = 3.1e-15 s"
  bool reference = false;
  bool scene_value = false;     // the scene's own setting
  double wall_seconds = 0.0;    // Experiment construction + run
  double cpu_seconds = 0.0;     // the same in CPU time of the process (the run is single-threaded)
  std::uint64_t steps = 0;
  double rms_error_rel = 0.0;   // NaN when the run failed
  double max_error_rel = 0.0;
  double peak_force_N = 0.0;    // of the knob's reference
  std::string failure;          // e.g. the InstabilityError message
};

struct FidelityStudy {
  std::string scene;
  std::vector<std::string> overrides;  // as given
  double dt_stability_limit_s = 0.0;
  double scene_dt_s = 0.0;
  double tolerance = 0.02;
  double timing_tolerance = 0.1;
  std::vector<FidelityRow> rows;       // knob by knob, values ascending
  std::vector<std::string> notes;
  bool complete = true;
};

FidelityStudy run_fidelity_study(const std::string& scene_path, const FidelityOptions& options);

// The cheapest row of `knob` (least CPU time: the wall time of a shared
// machine follows its load) whose max error is below the tolerance, or
// nullptr; rows within the timing tolerance of the cheapest count as equally
// cheap, and the most accurate of them is taken.
const FidelityRow* recommended(const FidelityStudy& study, const std::string& knob);
std::vector<std::string> study_knobs(const FidelityStudy& study);

std::string fidelity_csv(const FidelityStudy& study);       // knob,value,wall_seconds,steps,rms_error_rel,max_error_rel
std::string fidelity_markdown(const FidelityStudy& study);  // a table per knob and the recommendation line
// study.csv, study.md and study.png (gnuplot) in dir, each written atomically.
void write_fidelity_report(const std::string& dir, const FidelityStudy& study);

// The RMS and maximum of |test - reference| on the reference's samples
// (test interpolated, flat beyond its ends), relative to the reference's
// peak |force|. Axes must be non-decreasing. Reference samples within
// `skip_within` of an axis position in `skip_near` (the snaps of a
// quasi-static curve, whose located position moves by up to a step from one
// setting to the next) are left out.
struct CurveError {
  double rms_rel = 0.0;
  double max_rel = 0.0;
  double peak_N = 0.0;
};
CurveError curve_error(const std::vector<double>& ref_axis, const std::vector<double>& ref_force,
                       const std::vector<double>& axis, const std::vector<double>& force,
                       const std::vector<double>& skip_near = {}, double skip_within = 0.0);

// ---- pipelines ----

struct PipelineSpec {
  std::string name;  // e.g. "GN_DIRECT_L+ceres"
  std::vector<StageSpec> stages;
};

struct PipelineBudgets {
  long global_evaluations = 60;   // GN_* stages
  long local_evaluations = 150;   // LN_* stages
  long ceres_evaluations = 200;
  int ceres_iterations = 30;
  double relative_step = 0.0;     // ceres; 0: the configuration's ceres stage's, else 0.01
};

// ceres; LN_BOBYQA; LN_SBPLX; GN_DIRECT_L+ceres; GN_CRS2_LM+LN_BOBYQA.
std::vector<PipelineSpec> default_pipelines(const FitConfig& config, const PipelineBudgets& budgets);

struct PipelineRow {
  PipelineSpec pipeline;
  RecoveryResult recovery;
  double mean_relative_error = 0.0;  // mean over the parameters of the mean over seeds
  double coverage = 0.0;             // mean over the parameters
  double mean_evaluations = 0.0;     // per fit
  double mean_wall_seconds = 0.0;    // per fit
};

struct PipelineStudy {
  std::string config;
  double noise_N = 0.0;
  int seeds = 0;
  std::vector<PipelineRow> rows;
  bool complete = true;
};

// options.work_dir holds the synthetic curves; options.log gets progress.
PipelineStudy run_pipeline_study(const FitConfig& config, const std::vector<PipelineSpec>& pipelines,
                                 const RecoveryOptions& options);

std::string pipelines_csv(const PipelineStudy& study);  // pipeline,stages,mean_relative_error,coverage,evaluations,wall_seconds
std::string pipelines_markdown(const PipelineStudy& study);
// pipelines.csv, pipelines.md and pipelines.png in dir.
void write_pipeline_report(const std::string& dir, const PipelineStudy& study);

}  // namespace sootfit::fit
