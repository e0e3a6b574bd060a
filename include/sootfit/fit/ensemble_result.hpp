#pragma once
// What an ensemble fit reports about its members at the reported point:
// every member's features, the geometric and total spread of each, the
// population comparison with several measured curves, and which members
// became unstable (fit_result.hpp, EnsembleResult).
#include "sootfit/fit/fit_result.hpp"
#include "sootfit/fit/objective.hpp"

namespace sootfit::fit {

// From the recorded evaluation `best` (no forward run); the member-count
// table is filled by the fitter, which has the covariance.
EnsembleResult ensemble_result(const Objective& objective, const Evaluation& best);

// Mean and sample standard deviation (n - 1) of the finite values; NaN when
// fewer than 1 (mean) or 2 (sd) are finite.
double finite_mean(const std::vector<double>& values);
double finite_sd(const std::vector<double>& values);

}  // namespace sootfit::fit
