#pragma once
// What a fit found, in physical units: the input of every report writer.
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sootfit::fit {

inline constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

struct ParameterResult {
  std::string name;            // dotted scene key, e.g. "contact.sliding.mu"
  std::string unit;            // e.g. "N/m", "" for dimensionless
  std::string scale;           // "log" or "linear": how the optimiser saw it
  double value = kUnknown;
  double stderr_ = kUnknown;   // standard error (NaN when not identifiable)
  double ci95_lower = kUnknown;
  double ci95_upper = kUnknown;
  double initial = kUnknown;
  double lower = kUnknown;
  double upper = kUnknown;
  bool at_bound = false;
  bool identifiable = true;    // false: the data do not determine it
};

struct FitStatistics {
  std::string method;          // the pipeline, e.g. "GN_DIRECT_L -> ceres"
  std::string residual;        // "pointwise" or "features"
  long n_evaluations = 0;      // forward-model runs
  long n_data = 0;
  long n_variables = 0;
  double chi_square = kUnknown;
  double reduced_chi_square = kUnknown;
  double aic = kUnknown;
  double bic = kUnknown;
  double wall_seconds = 0.0;
  std::string termination;     // why it stopped
  bool complete = true;        // false: interrupted or out of budget, best point so far
};

// One measured curve against the fitted model, on the residual's grid.
struct CurveComparison {
  std::string name;            // the curve file
  std::string axis_label;      // e.g. "displacement_m" or "time_s"
  std::vector<double> axis;
  std::vector<double> measured_N;
  std::vector<double> fitted_N;
  std::vector<double> residual;  // (fitted - measured) / sigma
  double sigma_N = kUnknown;     // noise level used
  bool sigma_estimated = false;
  std::string calibration;       // an instrument curve's calibration with provenance and preprocessing, else ""
};

// Features of a curve (feature residual): measured and fitted, with scales.
struct FeatureComparison {
  std::string curve;
  std::string name;            // e.g. "max_pull_force_N"
  double measured = kUnknown;
  double fitted = kUnknown;
  double sigma = kUnknown;
};

struct FitResult {
  std::string config;          // the fit configuration file
  std::vector<ParameterResult> parameters;
  FitStatistics statistics;
  Eigen::MatrixXd correlation;           // parameters x parameters (NaN where unknown)
  std::vector<CurveComparison> curves;
  std::vector<FeatureComparison> features;
  std::vector<std::string> warnings;
  // One row per forward evaluation: the physical parameter values and the objective (chi-square).
  std::vector<std::vector<double>> history_parameters;
  std::vector<double> history_chi_square;
};

}  // namespace sootfit::fit
