// Ceres stage: the forward model as one residual block per measured curve,
// with central differences in scaled parameters computed in parallel.
#include <ceres/ceres.h>

#include <cmath>
#include <memory>

#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

// Shares forward runs between the residual blocks: Ceres evaluates every
// block at the same point, and one batch of runs serves all of them.
class Bridge {
 public:
  Bridge(Objective& objective, double step) : objective_(objective), step_(step) {}

  const Eigen::VectorXd& residuals(const Eigen::VectorXd& u) {
    if (!(has_r_ && u == r_at_)) {
      r_ = objective_.evaluate(u).residuals;
      r_at_ = u;
      has_r_ = true;
    }
    return r_;
  }
  const Eigen::MatrixXd& jacobian(const Eigen::VectorXd& u) {
    if (!(has_j_ && u == j_at_)) {
      j_ = objective_.jacobian(u, step_);
      j_at_ = u;
      has_j_ = true;
    }
    return j_;
  }
  Objective& objective() { return objective_; }

 private:
  Objective& objective_;
  double step_;
  Eigen::VectorXd r_at_, j_at_, r_;
  Eigen::MatrixXd j_;
  bool has_r_ = false, has_j_ = false;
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
                            const Eigen::VectorXd& start) {
  StageResult result;
  result.method = "ceres";
  const long evaluations_before = objective.evaluations();
  const int n = static_cast<int>(start.size());
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd lo = params.lower_scaled(), hi = params.upper_scaled();
  Eigen::VectorXd u = start.cwiseMax(lo).cwiseMin(hi);

  Bridge bridge(objective, stage.relative_step);
  ceres::Problem problem;
  for (std::size_t k = 0; k < objective.model().curves(); ++k) {
    problem.AddResidualBlock(new CurveCost(bridge, k, n), make_loss(residual), u.data());
  }
  for (int k = 0; k < n; ++k) {
    problem.SetParameterLowerBound(u.data(), k, lo[k]);
    problem.SetParameterUpperBound(u.data(), k, hi[k]);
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
