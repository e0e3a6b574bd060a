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
  Eigen::VectorXd best_scaled;
  std::string termination;   // why it stopped, in words
  bool budget_exhausted = false;
  bool interrupted = false;
  long evaluations = 0;
};

// Robust loss rho(s) of a squared residual s with scale a, as in Ceres.
double robust_loss(const std::string& loss, double scale, double s);

StageResult run_ceres_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start);
StageResult run_nlopt_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start);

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

}  // namespace sootfit::fit
