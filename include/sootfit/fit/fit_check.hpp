#pragma once
// `sootfit fit --check`: a fit configuration explained before it runs. It
// reads everything, runs one forward run per curve at the start values, and
// reports the cost of a run, the projected time of the whole fit for its
// budget, and what would make the fit meaningless.
#include <string>
#include <vector>

#include "sootfit/fit/fit_config.hpp"

namespace sootfit::fit {

struct CurveCheck {
  std::string file;
  double wall_seconds = 0.0;        // one forward run
  std::uint64_t steps = 0;          // integration steps of that run
  double outside_fraction = 0.0;    // measured points beyond the model's axis range
  int breaks_before_tip = 0;        // necks broken before the tip force rises
};

struct FitCheck {
  std::vector<CurveCheck> curves;
  long budget_runs = 0;             // evaluations the pipeline and covariance may take
  long runs_per_evaluation = 1;     // forward runs of each: the curves, or an ensemble's scene groups x members
  int threads = 1;
  double projected_seconds = 0.0;   // the whole fit if it spends its budget
  std::vector<std::string> warnings;
};

// threads: as for run_fit (0: the configuration's, else all cores).
FitCheck check_fit(const FitConfig& config, int threads);

// The tip "arrives" at the first sample where the tip force exceeds this
// fraction of its largest magnitude over the run.
inline constexpr double kTipArrivalFraction = 0.01;

}  // namespace sootfit::fit
