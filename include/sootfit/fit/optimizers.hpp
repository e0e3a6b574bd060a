#pragma once
// The optimiser stages of a fit pipeline (Ceres least squares, NLopt local
// and global searches) and the covariance at the optimum.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/objective.hpp"

namespace sootfit::fit {

struct StageResult {
  std::string method;
  Eigen::VectorXd best_scaled;        // the best point of the whole fit so far
  Eigen::VectorXd local_best_scaled;  // the best point of this stage's own evaluations
  std::string termination;   // why it stopped, in words
  bool budget_exhausted = false;
  bool interrupted = false;
  long evaluations = 0;
};

// Robust loss rho(s) of a squared residual s with scale a, as in Ceres.
double robust_loss(const std::string& loss, double scale, double s);

// held[k] true keeps parameter k at its start value (profile likelihood).
StageResult run_ceres_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start, const std::vector<bool>& held = {});
StageResult run_nlopt_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start);

// Multistart: stage.starts local fits (stage.local), the first from `start`,
// the others from a space-filling design over the bounds; the distinct
// minima they reach are returned in `minima`, best first.
struct LocalMinimum {
  Eigen::VectorXd scaled;
  double chi_square;
  int starts;
};
struct MultistartResult {
  StageResult stage;
  std::vector<LocalMinimum> minima;
};
MultistartResult run_multistart_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                                      const Eigen::VectorXd& start);

// Grid: the objective at every node of a regular grid over the scaled
// bounds (stage.points_per_axis per parameter, bounds included; its size
// stage.max_evaluations = points_per_axis^p, which the configuration reader
// sets), the nodes in parallel batches; the best point is the best of the
// whole fit so far.
StageResult run_grid_stage(Objective& objective, const StageSpec& stage);

// Runs the stage's method: Ceres or NLopt (a multistart and a grid have their own entries).
StageResult run_local_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start);

// Profile likelihood: for each parameter, the values on either side of the
// optimum where the cost, minimised over the other parameters (Ceres, the
// parameter held), exceeds the optimum's by `threshold` (3.84 for a 95 %
// interval of one parameter, times the covariance scale when it is applied).
struct ProfileSpec {
  double threshold = 3.84;
  double relative_step = 0.01;   // Ceres' central-difference step
  int max_iterations = 20;       // per profile point
  int max_points = 8;            // profile points per side
};
struct ProfileInterval {
  double lower_scaled = 0.0, upper_scaled = 0.0;  // NaN: not found within max_points
  bool open_below = false, open_above = false;    // the bound is reached before the threshold
  long runs = 0;
  double lowest_cost = 0.0;                       // below the optimum's: the fit had not converged
};
// sd_scaled: the Wald standard errors in scaled units (first trial steps;
// NaN entries start from a tenth of the bound width).
std::vector<ProfileInterval> profile_intervals(Objective& objective, const ResidualSpec& residual,
                                               const Eigen::VectorXd& best, const Eigen::VectorXd& sd_scaled,
                                               const ProfileSpec& spec);

// Profile intervals from a grid stage's recorded evaluations: per parameter,
// the lowest cost over the other parameters at each node value (and the
// best point at its own value); the interval spans the profile points whose
// cost lies within `threshold` of the best point's, each end where the root
// of the rise above the best cost, interpolated linearly between the points
// on either side, reaches the root of the threshold (open at a bound it does
// not cross before). No forward runs: the grid has made them.
struct GridRecord {
  long first = 0;          // the grid's first evaluation in the objective's history
  long count = 0;          // its evaluations (all nodes, unless interrupted)
  long size = 0;           // its nodes
  int points_per_axis = 0;
};
std::vector<ProfileInterval> grid_profile_intervals(const Objective& objective, const GridRecord& grid,
                                                    const Evaluation& best, double threshold);
// The same from the grid's nodes and costs (+inf: a failed run) and the best point.
struct GridProfileInput {
  Eigen::VectorXd lower, upper;  // the scaled bounds the grid spans
  int points_per_axis = 0;
  std::vector<Eigen::VectorXd> nodes;
  std::vector<double> costs;
  Eigen::VectorXd best;
  double best_cost = 0.0;
  double threshold = 3.84;
};
std::vector<ProfileInterval> grid_profile(const GridProfileInput& in);

struct CovarianceResult {
  Eigen::MatrixXd scaled;            // covariance of the scaled parameters (NaN rows/cols: not identifiable)
  std::vector<bool> identifiable;
  std::string method;                // "ceres DENSE_SVD" or "SVD of the Jacobian (rank deficient)"
  std::vector<std::string> warnings;
};

// Covariance at u: Ceres' DENSE_SVD covariance of the residual blocks; when
// the Jacobian is rank deficient, the parameters spanning its null space are
// named as not identifiable and the covariance of the others is returned.
CovarianceResult covariance_at(Objective& objective, const Eigen::VectorXd& u, double step);
// The same from residuals r and their Jacobian J at u (names: the parameters').
CovarianceResult covariance_of(const Eigen::VectorXd& u, const Eigen::VectorXd& r, const Eigen::MatrixXd& J,
                               const std::vector<std::string>& names);

}  // namespace sootfit::fit
