// Ceres stage: the forward model as one residual block per measured curve,
// with central differences in scaled parameters computed in parallel.
#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <optional>

#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

// Shares forward runs between the residual blocks: Ceres evaluates every
// block at the same point, and one batch of runs serves all of them. Ceres
// sees only the free parameters x; the held ones keep their values in `base`.
class Bridge {
 public:
  Bridge(Objective& objective, double step, const Eigen::VectorXd& base, const std::vector<bool>& held)
      : objective_(objective), step_(step), base_(base), held_(held) {
    for (Eigen::Index k = 0; k < base.size(); ++k) {
      if (!is_held(k)) free_.push_back(k);
    }
  }

  Eigen::Index free_count() const { return static_cast<Eigen::Index>(free_.size()); }
  Eigen::VectorXd free_part(const Eigen::VectorXd& u) const {
    Eigen::VectorXd x(free_count());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = u[free_[static_cast<std::size_t>(i)]];
    return x;
  }
  Eigen::VectorXd full(const Eigen::VectorXd& x) const {
    Eigen::VectorXd u = base_;
    for (Eigen::Index i = 0; i < x.size(); ++i) u[free_[static_cast<std::size_t>(i)]] = x[i];
    return u;
  }

  // The residuals at x. An ensemble's are whitened with the covariance of the
  // iteration's linearisation point (Sigma held fixed within an iteration).
  const Eigen::VectorXd& residuals(const Eigen::VectorXd& x) {
    if (!(has_r_ && x == r_at_)) {
      const Evaluation e = objective_.evaluate(full(x));
      r_ = centre_ ? objective_.whiten(e, &*centre_).residuals : e.residuals;
      r_at_ = x;
      has_r_ = true;
      last_ = e;
    }
    return r_;
  }
  // A new iteration at x: an ensemble's covariance is taken at x from now on.
  void linearise(const Eigen::VectorXd& x) {
    if (!objective_.ensemble()) return;
    if (!(has_r_ && x == r_at_)) residuals(x);
    if (!(centre_ && centre_->scaled == full(x))) {
      centre_ = last_;
      r_ = last_.residuals;
      has_j_ = false;
    }
  }
  const Eigen::MatrixXd& jacobian(const Eigen::VectorXd& x) {
    if (!(has_j_ && x == j_at_)) {
      const Eigen::MatrixXd J = objective_.jacobian(full(x), step_, held_);
      j_.resize(J.rows(), free_count());
      for (Eigen::Index i = 0; i < j_.cols(); ++i) j_.col(i) = J.col(free_[static_cast<std::size_t>(i)]);
      j_at_ = x;
      has_j_ = true;
    }
    return j_;
  }
  Objective& objective() { return objective_; }

 private:
  bool is_held(Eigen::Index k) const { return static_cast<std::size_t>(k) < held_.size() && held_[static_cast<std::size_t>(k)]; }

  Objective& objective_;
  double step_;
  Eigen::VectorXd base_;
  std::vector<bool> held_;
  std::vector<Eigen::Index> free_;
  Eigen::VectorXd r_at_, j_at_, r_;
  Eigen::MatrixXd j_;
  bool has_r_ = false, has_j_ = false;
  Evaluation last_;                  // the evaluation behind r_
  std::optional<Evaluation> centre_;  // an ensemble's linearisation point
};

class CurveCost final : public ceres::CostFunction {
 public:
  CurveCost(Bridge& bridge, std::size_t curve, int n_parameters) : bridge_(bridge), curve_(curve) {
    set_num_residuals(static_cast<int>(bridge.objective().model().residual_count(curve)));
    mutable_parameter_block_sizes()->push_back(n_parameters);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int n = parameter_block_sizes()[0];
    const Eigen::VectorXd u = Eigen::Map<const Eigen::VectorXd>(parameters[0], n);
    const Eigen::Index offset = static_cast<Eigen::Index>(bridge_.objective().curve_offset(curve_));
    const Eigen::Index m = num_residuals();
    if (jacobians && jacobians[0]) bridge_.linearise(u);
    Eigen::Map<Eigen::VectorXd>(residuals, m) = bridge_.residuals(u).segment(offset, m);
    if (jacobians && jacobians[0]) {
      using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      Eigen::Map<RowMajor>(jacobians[0], m, n) = bridge_.jacobian(u).middleRows(offset, m);
    }
    return true;
  }

 private:
  Bridge& bridge_;
  std::size_t curve_;
};

// Stops Ceres when the run is interrupted or the evaluation budget is spent.
class BudgetCallback final : public ceres::IterationCallback {
 public:
  BudgetCallback(const Objective& objective, long max_evaluations, StageResult& result)
      : objective_(objective), limit_(objective.evaluations() + max_evaluations), result_(result) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (objective_.stop_requested()) {
      result_.interrupted = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    if (objective_.evaluations() >= limit_) {
      result_.budget_exhausted = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const Objective& objective_;
  long limit_;
  StageResult& result_;
};

ceres::LossFunction* make_loss(const ResidualSpec& r) {
  if (r.loss == "huber") return new ceres::HuberLoss(r.loss_scale);
  if (r.loss == "cauchy") return new ceres::CauchyLoss(r.loss_scale);
  if (r.loss == "soft_l1") return new ceres::SoftLOneLoss(r.loss_scale);
  return nullptr;
}

}  // namespace

double robust_loss(const std::string& loss, double a, double s) {
  const double b = a * a;
  if (loss == "huber") return s <= b ? s : 2.0 * a * std::sqrt(s) - b;
  if (loss == "cauchy") return b * std::log1p(s / b);
  if (loss == "soft_l1") return 2.0 * b * (std::sqrt(1.0 + s / b) - 1.0);
  return s;
}

StageResult run_ceres_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start, const std::vector<bool>& held) {
  StageResult result;
  result.method = "ceres";
  const long evaluations_before = objective.evaluations();
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd lo = params.lower_scaled(), hi = params.upper_scaled();

  Bridge bridge(objective, stage.relative_step, start.cwiseMax(lo).cwiseMin(hi), held);
  const int n = static_cast<int>(bridge.free_count());
  Eigen::VectorXd x = bridge.free_part(start.cwiseMax(lo).cwiseMin(hi));
  const Eigen::VectorXd x_lo = bridge.free_part(lo), x_hi = bridge.free_part(hi);
  ceres::Problem problem;
  for (std::size_t k = 0; k < objective.model().curves(); ++k) {
    problem.AddResidualBlock(new CurveCost(bridge, k, n), make_loss(residual), x.data());
  }
  for (int k = 0; k < n; ++k) {
    problem.SetParameterLowerBound(x.data(), k, x_lo[k]);
    problem.SetParameterUpperBound(x.data(), k, x_hi[k]);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = stage.max_iterations;
  options.function_tolerance = stage.tolerance;
  options.parameter_tolerance = stage.tolerance;
  options.gradient_tolerance = 1e-10;
  options.num_threads = 1;  // the forward runs of one step run in parallel instead
  options.logging_type = ceres::SILENT;
  if (stage.max_seconds > 0) options.max_solver_time_in_seconds = stage.max_seconds;
  BudgetCallback budget(objective, stage.max_evaluations, result);
  options.callbacks.push_back(&budget);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  result.best_scaled = objective.best().scaled;
  result.local_best_scaled = objective.best_since(evaluations_before).scaled;
  result.evaluations = objective.evaluations() - evaluations_before;
  if (result.interrupted) {
    result.termination = "interrupted";
  } else if (result.budget_exhausted) {
    result.termination = "evaluation budget of " + std::to_string(stage.max_evaluations) + " forward runs reached";
  } else {
    result.termination = summary.message;
    result.budget_exhausted = summary.termination_type == ceres::NO_CONVERGENCE;
  }
  return result;
}

}  // namespace sootfit::fit
