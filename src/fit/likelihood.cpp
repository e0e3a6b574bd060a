#include "sootfit/fit/likelihood.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sootfit::fit {

double shrinkage_weight(int members, int features) {
  return std::min(1.0, static_cast<double>(features) / static_cast<double>(members));
}

EnsembleGaussian ensemble_gaussian(const Eigen::MatrixXd& f) {
  const Eigen::Index m = f.rows(), d = f.cols();
  if (m < 2) throw std::invalid_argument("ensemble_gaussian: needs at least 2 members, got " + std::to_string(m));
  EnsembleGaussian g;
  g.members = static_cast<int>(m);
  g.mean = f.colwise().mean().transpose();
  const Eigen::MatrixXd centred = f.rowwise() - g.mean.transpose();
  const Eigen::MatrixXd s = centred.transpose() * centred / static_cast<double>(m - 1);
  const double lambda = shrinkage_weight(g.members, static_cast<int>(d));
  Eigen::MatrixXd shrunk = (1.0 - lambda) * s;
  shrunk.diagonal() = s.diagonal();
  g.geometric = (1.0 + 1.0 / static_cast<double>(m)) * shrunk;
  g.covariance = Eigen::MatrixXd::Identity(d, d) + g.geometric;
  const Eigen::LLT<Eigen::MatrixXd> llt(g.covariance);
  g.cholesky = llt.matrixL();
  g.log_det = 2.0 * g.cholesky.diagonal().array().log().sum();
  return g;
}

Eigen::VectorXd whitened_residual(const EnsembleGaussian& g, const Eigen::VectorXd& mean,
                                  const Eigen::VectorXd& measured) {
  return g.cholesky.triangularView<Eigen::Lower>().solve(mean - measured);
}

}  // namespace sootfit::fit
