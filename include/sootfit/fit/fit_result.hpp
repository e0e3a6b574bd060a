#pragma once
// What a fit found, in physical units: the input of every report writer.
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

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
  // Profile-likelihood 95 % interval (optimizer.intervals = "profile"): where
  // chi-square, minimised over the other parameters, rises by the threshold.
  double profile_lower = kUnknown;
  double profile_upper = kUnknown;
  std::string profile_note;    // e.g. "open below: reaches the lower bound"
  long profile_runs = 0;       // forward runs the profile of this parameter cost
};

// One distinct local minimum found by a multistart stage.
struct Minimum {
  std::vector<double> values;  // physical parameter values, in parameter order
  double chi_square = kUnknown;
  int starts = 0;              // how many local fits ended there
};

struct FitStatistics {
  std::string method;          // the pipeline, e.g. "GN_DIRECT_L -> ceres"
  std::string residual;        // "pointwise" or "features"
  long n_evaluations = 0;      // evaluations of the objective (points)
  long n_forward_runs = 0;     // simulations they took: per evaluation every scene group (curves with equal scene_overrides share one), times an ensemble's members
  long n_cached_runs = 0;      // runs read from the evaluation cache instead of simulated (a resumed fit)
  long n_data = 0;
  long n_variables = 0;
  double chi_square = kUnknown;
  double reduced_chi_square = kUnknown;
  double goodness_of_fit_p = kUnknown;  // P(chi-square >= observed) for N - p degrees of freedom
  std::string goodness_of_fit_note;     // what the p-value means here (e.g. with estimated noise)
  bool covariance_scaled = false;       // errors multiplied by sqrt(reduced chi-square), as lmfit's scale_covar
  double covariance_scale = 1.0;        // the factor applied to the covariance
  std::string intervals = "wald";       // "wald" or "profile" (both reported)
  long profile_runs = 0;
  double aic = kUnknown;
  double bic = kUnknown;
  double wall_seconds = 0.0;
  std::string termination;     // why it stopped
  bool complete = true;        // false: interrupted or out of budget, best point so far
};

// Where the features lie on a curve (indices into it), for plots: the pulling
// minimum before each rupture and the top it rises to, the strongest pull,
// and the detachment span.
struct FeatureMarks {
  struct Rupture {
    std::size_t low, top;
  };
  std::vector<Rupture> ruptures;
  std::size_t max_pull = 0;
  bool pulls = false;  // some point pulls (f < 0): the span below is defined
  std::size_t detachment_first = 0, detachment_last = 0;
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
  // The part of the measured axis the model's run covers (beyond it the
  // model's end force is compared, which tells nothing).
  double covered_from = kUnknown, covered_to = kUnknown;
  // A features fit: where the features lie on the measured and fitted curves.
  bool features = false;
  FeatureMarks measured_marks, fitted_marks;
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

// An ensemble fit (fits/README.md, "ensemble"): the members' features at the
// reported point, and what the ensemble adds to the uncertainty.
struct EnsembleFeatureResult {
  std::string curve;
  std::string name;
  std::vector<double> members;       // each member's value (NaN: it became unstable there)
  double measured = kUnknown;
  double mean = kUnknown;            // over the members that ran
  double geometric_sd = kUnknown;    // sqrt of Sigma_geo's diagonal (likelihood.hpp), in the feature's unit
  double measurement_sd = kUnknown;  // the feature's scale s (Sigma_meas)
  double total_sd = kUnknown;        // sqrt of Sigma's diagonal
};

// Population mode: a feature over the measured curves and over the ensemble.
struct PopulationFeature {
  std::string name;
  int curves = 0;
  double measured_mean = kUnknown, measured_sd = kUnknown;
  double ensemble_mean = kUnknown, ensemble_sd = kUnknown;  // ensemble_sd: sqrt(Sigma_ii), measurement included
};

// A parameter's 95 % Wald interval with the first half of the members (M)
// and with all of them (2M), from the same covariance runs.
struct MemberCountInterval {
  std::string name;
  double lower_m = kUnknown, upper_m = kUnknown;
  double lower_2m = kUnknown, upper_2m = kUnknown;
};

struct EnsembleResult {
  bool enabled = false;
  std::vector<std::string> members;    // names, in member order
  std::vector<int> probe_particles;
  int min_members = 0;
  std::vector<std::string> unstable;   // members that became unstable, with in how many evaluations
  long runs_per_evaluation = 0;        // scene groups x members
  double log_det = kUnknown;           // ln det Sigma of all curves' features (in units of their scales)
  std::string feature_transform = "none";  // the residual's: "none" (f / s) or "asinh" (asinh(f / s))
  std::string likelihood = "gaussian";     // ensemble.likelihood: "gaussian" or "moments"
  double shrinkage = kUnknown;         // lambda of likelihood.hpp at the reported point
  std::string cache_folder;            // generated members: where they are kept
  std::vector<EnsembleFeatureResult> features;
  std::vector<PopulationFeature> population;     // with more than one measured curve
  int members_m = 0;                             // M of the member-count table (2M = all members)
  std::vector<MemberCountInterval> member_count;  // empty without a covariance or with fewer than 4 members
};

struct FitResult {
  std::string config;          // the fit configuration file
  std::vector<ParameterResult> parameters;
  FitStatistics statistics;
  Eigen::MatrixXd correlation;           // parameters x parameters (NaN where unknown)
  std::vector<CurveComparison> curves;
  std::vector<FeatureComparison> features;
  std::vector<std::string> warnings;
  std::vector<Minimum> minima;           // multistart stages: distinct minima, best first
  EnsembleResult ensemble;
  // The scene of each curve at the reported point, its aggregate file as an
  // absolute path (the report writer makes it relative to the report folder).
  std::vector<nlohmann::json> best_scenes;
  // The stages in evaluation order: each one's name and its first evaluation
  // (0-based index into the history); the covariance and profile runs count as stages.
  struct Stage {
    std::string name;
    long first_evaluation = 0;
  };
  std::vector<Stage> stages;
  long reported_evaluation = -1;   // the history index of the reported point
  // One row per forward evaluation: the physical parameter values and the objective (chi-square).
  std::vector<std::vector<double>> history_parameters;
  std::vector<double> history_chi_square;
  std::vector<double> history_cost;  // what the optimisers minimised (an ensemble: chi-square + ln det Sigma; a robust loss); empty: chi-square
};

}  // namespace sootfit::fit
