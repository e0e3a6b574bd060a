// Covariance of the fitted (scaled) parameters at the optimum, and the
// identifiability analysis when the Jacobian is rank deficient.
#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

// The Jacobian computed once, served to Ceres as the residual block of all curves.
class FixedJacobianCost final : public ceres::CostFunction {
 public:
  FixedJacobianCost(const Eigen::VectorXd& r, const Eigen::MatrixXd& J) : r_(r), J_(J) {
    set_num_residuals(static_cast<int>(r.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(J.cols()));
  }
  bool Evaluate(double const* const*, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd>(residuals, r_.size()) = r_;
    if (jacobians && jacobians[0]) {
      using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      Eigen::Map<RowMajor>(jacobians[0], J_.rows(), J_.cols()) = J_;
    }
    return true;
  }

 private:
  Eigen::VectorXd r_;
  Eigen::MatrixXd J_;
};

// Relative singular value below which a direction counts as undetermined
// (Ceres' DENSE_SVD default min_reciprocal_condition_number is 1e-14 on J^T J).
constexpr double kRankTolerance = 1e-7;

}  // namespace

CovarianceResult covariance_at(Objective& objective, const Eigen::VectorXd& u, double step) {
  const Eigen::VectorXd r = objective.evaluate(u).residuals;
  const Eigen::MatrixXd J = objective.jacobian(u, step);
  return covariance_of(u, r, J, objective.model().parameters().names());
}

CovarianceResult covariance_of(const Eigen::VectorXd& u, const Eigen::VectorXd& r, const Eigen::MatrixXd& J,
                               const std::vector<std::string>& names) {
  const Eigen::Index n = u.size();
  CovarianceResult out;
  out.scaled = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  out.identifiable.assign(static_cast<std::size_t>(n), true);

  // The singular values tell whether J has full rank; only then is Ceres'
  // DENSE_SVD covariance asked (it refuses rank-deficient problems).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  const double s_max = s.size() ? s[0] : 0.0;
  const bool full_rank = s.size() == n && s_max > 0 && s[n - 1] > kRankTolerance * s_max;
  if (full_rank) {
    Eigen::VectorXd x = u;
    ceres::Problem problem;
    problem.AddResidualBlock(new FixedJacobianCost(r, J), nullptr, x.data());
    ceres::Covariance::Options options;
    options.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance covariance(options);
    const std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
    if (covariance.Compute(blocks, &problem)) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
      covariance.GetCovarianceBlock(x.data(), x.data(), c.data());
      out.scaled = c;
      out.method = "ceres DENSE_SVD";
      return out;
    }
  }

  // Rank deficient: the right singular vectors of the small singular values
  // span what the data cannot tell apart; their large components are the culprits.
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (s_max > 0 && s[k] > kRankTolerance * s_max) continue;
    const Eigen::VectorXd v = svd.matrixV().col(k);
    std::string culprits;
    for (Eigen::Index p = 0; p < n; ++p) {
      if (std::abs(v[p]) > 0.3) {
        out.identifiable[static_cast<std::size_t>(p)] = false;
        culprits += (culprits.empty() ? "" : ", ") + names[static_cast<std::size_t>(p)];
      }
    }
    out.warnings.push_back("not identifiable from these data: " + culprits +
                           " (the curve does not change along a combination of them)");
  }
  for (Eigen::Index k = s.size(); k < n; ++k) {  // more parameters than residuals
    for (Eigen::Index p = 0; p < n; ++p) {
      if (std::abs(svd.matrixV()(p, k)) > 0.3) out.identifiable[static_cast<std::size_t>(p)] = false;
    }
  }
  std::vector<Eigen::Index> kept;
  for (Eigen::Index p = 0; p < n; ++p) {
    if (out.identifiable[static_cast<std::size_t>(p)]) kept.push_back(p);
  }
  out.method = "SVD of the Jacobian (rank deficient; covariance of the identifiable parameters)";
  if (kept.empty()) return out;
  Eigen::MatrixXd Jk(J.rows(), static_cast<Eigen::Index>(kept.size()));
  for (std::size_t c = 0; c < kept.size(); ++c) Jk.col(static_cast<Eigen::Index>(c)) = J.col(kept[c]);
  const Eigen::MatrixXd ck = (Jk.transpose() * Jk).completeOrthogonalDecomposition().pseudoInverse();
  for (std::size_t a = 0; a < kept.size(); ++a) {
    for (std::size_t b = 0; b < kept.size(); ++b) out.scaled(kept[a], kept[b]) = ck(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
  }
  return out;
}

}  // namespace sootfit::fit
