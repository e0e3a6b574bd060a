#pragma once
// The fit objective over scaled parameters: residuals of every curve, the
// record of every forward evaluation, and parallel batches of evaluations
// whose results do not depend on the number of threads.
#include <atomic>
#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sootfit/fit/forward_model.hpp"

namespace sootfit::fit {

// Runs tasks 0..n-1 on up to `threads` threads; results are stored by index.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& task);

struct Evaluation {
  Eigen::VectorXd scaled;
  Eigen::VectorXd residuals;  // all curves, stacked
  double chi_square;          // sum of squares
  double cost;                // what the optimisers minimise: sum of the robust loss of the squares
  bool failed = false;        // the forward run became unstable
  bool interrupted = false;   // cut short by a stop request: not a point of the fit
};

class Objective {
 public:
  Objective(const ForwardModel& model, int threads, const std::atomic<bool>* stop);

  // The objective value of residuals: sum of rho(r_i^2) with the configured robust loss.
  double cost_of(const Eigen::VectorXd& residuals) const;

  const ForwardModel& model() const { return model_; }
  std::size_t residual_count() const { return n_residuals_; }
  std::size_t curve_offset(std::size_t k) const { return offsets_[k]; }
  int threads() const { return threads_; }
  bool stop_requested() const { return stop_ && stop_->load(); }

  // Evaluates points in parallel (each curve of each point is one task),
  // records them in the order given, and returns them.
  std::vector<Evaluation> evaluate(const std::vector<Eigen::VectorXd>& scaled_points);
  Evaluation evaluate(const Eigen::VectorXd& scaled) { return evaluate(std::vector{scaled}).front(); }
  // Evaluates without recording (callers that record themselves in a fixed order).
  Evaluation compute(const Eigen::VectorXd& scaled) const;
  void record(const Evaluation& e);

  // Jacobian of all residuals by central differences with step h in scaled
  // units: the 2n perturbed runs go in one parallel batch. Columns of held
  // parameters (held[k] true) are left zero and cost no run.
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& scaled, double h, const std::vector<bool>& held = {});

  long evaluations() const { return static_cast<long>(history_.size()); }
  long failures() const { return failures_; }
  const std::vector<Evaluation>& history() const { return history_; }
  // The best point so far (lowest cost, first in record order on ties).
  const Evaluation& best() const { return history_[best_]; }
  long best_index() const { return static_cast<long>(best_); }
  // The best point among the evaluations recorded from index `first` on
  // (one local fit of a multistart or a profile); the overall best when none.
  const Evaluation& best_since(long first) const;

  // Called after every recorded batch of evaluations (progress lines).
  void on_batch(std::function<void(const Objective&)> callback) { on_batch_ = std::move(callback); }

 private:
  const ForwardModel& model_;
  int threads_;
  const std::atomic<bool>* stop_;
  std::size_t n_residuals_ = 0;
  std::vector<std::size_t> offsets_;
  std::vector<Evaluation> history_;
  std::size_t best_ = 0;
  long failures_ = 0;
  std::function<void(const Objective&)> on_batch_;
};

}  // namespace sootfit::fit
