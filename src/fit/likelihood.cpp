#include "sootfit/fit/likelihood.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <stdexcept>

namespace sootfit::fit {

double shrinkage_weight(int members, int features) {
  return std::min(1.0, static_cast<double>(features) / static_cast<double>(members));
}

namespace {

int largest_curve_width(const FeatureColumns& columns) {
  std::map<int, int> width;
  int largest = 0;
  for (int c : columns.curve) largest = std::max(largest, ++width[c]);
  return largest;
}

}  // namespace

EnsembleGaussian ensemble_gaussian(const Eigen::MatrixXd& f, const FeatureColumns& columns) {
  const Eigen::Index m = f.rows(), d = f.cols();
  if (m < 2) throw std::invalid_argument("ensemble_gaussian: needs at least 2 members, got " + std::to_string(m));
  if (columns.curve.size() != static_cast<std::size_t>(d) || columns.feature.size() != static_cast<std::size_t>(d))
    throw std::invalid_argument("ensemble_gaussian: one column label per feature column expected");
  EnsembleGaussian g;
  g.members = static_cast<int>(m);
  g.mean = f.colwise().mean().transpose();
  const Eigen::MatrixXd centred = f.rowwise() - g.mean.transpose();
  const Eigen::MatrixXd s = centred.transpose() * centred / static_cast<double>(m - 1);
  const double lambda = shrinkage_weight(g.members, largest_curve_width(columns));
  const double own = 1.0 + 1.0 / static_cast<double>(m), shared = 1.0 / static_cast<double>(m);
  g.geometric.resize(d, d);
  for (Eigen::Index a = 0; a < d; ++a) {
    for (Eigen::Index b = 0; b < d; ++b) {
      const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
      const double shrunk = columns.feature[ua] == columns.feature[ub] ? s(a, b) : (1.0 - lambda) * s(a, b);
      g.geometric(a, b) = (columns.curve[ua] == columns.curve[ub] ? own : shared) * shrunk;
    }
  }
  if (!columns.measurement_variance.empty() && columns.measurement_variance.size() != static_cast<std::size_t>(d))
    throw std::invalid_argument("ensemble_gaussian: one measurement variance per feature column expected");
  g.covariance = g.geometric;
  for (Eigen::Index a = 0; a < d; ++a)
    g.covariance(a, a) += columns.measurement_variance.empty() ? 1.0 : columns.measurement_variance[static_cast<std::size_t>(a)];
  const Eigen::LLT<Eigen::MatrixXd> llt(g.covariance);
  g.cholesky = llt.matrixL();
  g.log_det = 2.0 * g.cholesky.diagonal().array().log().sum();
  return g;
}

EnsembleGaussian ensemble_gaussian(const Eigen::MatrixXd& f) {
  FeatureColumns columns;
  for (Eigen::Index i = 0; i < f.cols(); ++i) {
    columns.curve.push_back(0);
    columns.feature.push_back(std::to_string(i));
  }
  return ensemble_gaussian(f, columns);
}

EnsembleGaussian moments_gaussian(const Eigen::MatrixXd& y, int members, const Eigen::VectorXd& measurement_variance) {
  const Eigen::Index n = y.rows(), d = y.cols();
  if (n < 2) throw std::invalid_argument("moments_gaussian: needs at least 2 measured curves, got " + std::to_string(n));
  if (members < 1) throw std::invalid_argument("moments_gaussian: needs at least 1 member");
  if (measurement_variance.size() != d)
    throw std::invalid_argument("moments_gaussian: one measurement variance per feature column expected");
  EnsembleGaussian g;
  g.members = members;
  g.mean = y.colwise().mean().transpose();  // here: the measured mean y_bar
  const Eigen::MatrixXd centred = y.rowwise() - g.mean.transpose();
  const Eigen::MatrixXd s = centred.transpose() * centred / static_cast<double>(n - 1);
  const double lambda = shrinkage_weight(static_cast<int>(n), static_cast<int>(d));
  Eigen::MatrixXd one = (1.0 - lambda) * s;
  for (Eigen::Index a = 0; a < d; ++a) one(a, a) = std::max(s(a, a), measurement_variance[a]);
  const double factor = 1.0 / static_cast<double>(n) + 1.0 / static_cast<double>(members);
  g.covariance = factor * one;
  g.geometric = g.covariance;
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
