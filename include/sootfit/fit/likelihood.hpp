#pragma once
// The Gaussian likelihood of measured curve features given an ensemble
// (fits/README.md, "Ensemble likelihood"). Features enter in units of their
// measurement scales s_i (residual.feature_sigmas or the defaults), so that
// Sigma_meas = I. Over the M members' feature vectors f_m:
//
//   mu      = (1/M) sum f_m
//   S       = 1/(M-1) sum (f_m - mu)(f_m - mu)^T            (sample covariance)
//   S_lambda = (1 - lambda) S + lambda diag(S),  lambda = min(1, d / M)
//   Sigma   = I + (1 + 1/M) S_lambda
//
// d the number of features. lambda shrinks the sample covariance towards its
// diagonal when few members estimate many covariances (the floor for small
// member counts: at M <= d only the variances are kept, and S_lambda is of
// full rank whenever every variance is), and (1 + 1/M) adds the variance of
// the ensemble mean itself. The residual is r = L^{-1} (mu - y), Sigma = L L^T,
// and the cost is r^T r + ln det Sigma (-2 ln likelihood up to d ln 2 pi).
//
// Several curves are one Gaussian over all their features side by side,
// because their model means come from the same members: each curve's
// geometric draw is its own (different aggregates under the tip), but the
// error of the M-member mean is shared. With T_lambda the shrunk sample
// covariance of the stacked member vectors (covariances between two
// different features shrunk by 1 - lambda, those of one feature, in any two
// curves, kept):
//
//   Sigma_jk = delta_jk (I + T_lambda,jj) + (1/M) T_lambda,jk
//
// One curve gives the formula above. N curves of one sample compare their
// mean with the ensemble's to within Sigma/N + S/M, not Sigma (1 + 1/M) / N.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sootfit::fit {

struct EnsembleGaussian {
  Eigen::VectorXd mean;        // mu
  Eigen::MatrixXd geometric;   // (1 + 1/M) S_lambda (several curves: the blocks above)
  Eigen::MatrixXd covariance;  // Sigma = I + geometric
  Eigen::MatrixXd cholesky;    // lower L, Sigma = L L^T
  double log_det = 0.0;        // ln det Sigma
  int members = 0;
};

// The shrinkage weight lambda for M members and d features.
double shrinkage_weight(int members, int features);

// What each column of a stacked member matrix holds.
struct FeatureColumns {
  std::vector<int> curve;            // the curve it belongs to
  std::vector<std::string> feature;  // the feature's name
  // Sigma_meas's diagonal in these units; empty: 1 each (features in units
  // of their measurement scales).
  std::vector<double> measurement_variance;
};

// members: one row per member (features in units of their scales), at least
// 2 rows; columns: one entry per column of members. lambda uses the largest
// number of features of one curve.
EnsembleGaussian ensemble_gaussian(const Eigen::MatrixXd& members, const FeatureColumns& columns);

// One curve, its columns distinct features.
EnsembleGaussian ensemble_gaussian(const Eigen::MatrixXd& members);

// The moments likelihood (ensemble.likelihood "moments", population mode):
// the mean of the N measured curves' features, y_bar, against the members'
// mean mu, with the covariance of their difference taken from the measured
// curves' own scatter S_y (shrunk to its diagonal by lambda = min(1, d / N),
// each variance at least the measurement variance):
//
//   Sigma_D = (1/N + 1/M) S_y,lambda,   r = L^{-1} (mu - y_bar)
//
// Under the model both the curves and the members are draws of one
// population, so S_y estimates the scatter of either mean (the method of
// simulated moments, with the simulation's share 1/M). Sigma_D does not
// depend on the parameters: the cost is r^T r alone, and the members'
// own, noisy, sample covariance does not enter it.
// measured: one row per curve (at least 2), all in one set of feature
// scales; measurement_variance: one entry per column (the floor).
EnsembleGaussian moments_gaussian(const Eigen::MatrixXd& measured, int members,
                                  const Eigen::VectorXd& measurement_variance);

// r = L^{-1} (mean - measured).
Eigen::VectorXd whitened_residual(const EnsembleGaussian& g, const Eigen::VectorXd& mean,
                                  const Eigen::VectorXd& measured);

}  // namespace sootfit::fit
