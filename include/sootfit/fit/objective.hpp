#pragma once
// The fit objective over scaled parameters: residuals of every curve, the
// record of every forward evaluation, and parallel batches of evaluations
// whose results do not depend on the number of threads.
#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/run_pool.hpp"

namespace sootfit::fit {

struct Evaluation {
  Eigen::VectorXd scaled;
  Eigen::VectorXd residuals;  // all curves, stacked (an ensemble's: whitened, likelihood.hpp)
  double chi_square;          // sum of squares
  double cost;                // what the optimisers minimise: sum of the robust loss of the squares (+ log_det)
  bool failed = false;        // the forward run became unstable (an ensemble: fewer than min_members ran)
  bool interrupted = false;   // cut short by a stop request: not a point of the fit
  // An ensemble: the sum over curves of ln det Sigma, each curve's member
  // features in units of their scales (one row per member), and which members
  // became unstable (their rows are NaN; the others make the likelihood).
  double log_det = 0.0;
  std::vector<Eigen::MatrixXd> member_features;
  std::vector<char> member_failed;
};

// An ensemble evaluation's residuals and ln det Sigma, from the members
// marked in `use` (all that ran when empty).
struct WhitenedResiduals {
  Eigen::VectorXd residuals;
  double log_det = 0.0;
  bool enough = true;  // at least min_members (and 2) members ran
};

class Objective {
 public:
  // threads 0: default_threads(); cache_folder empty: no evaluation cache.
  Objective(const ForwardModel& model, int threads, const std::atomic<bool>* stop, const std::string& cache_folder = {});

  // The objective value of residuals: sum of rho(r_i^2) with the configured robust loss.
  double cost_of(const Eigen::VectorXd& residuals) const;

  const ForwardModel& model() const { return model_; }
  std::size_t residual_count() const { return n_residuals_; }
  // The data the residuals stand for (the goodness of fit's count): the
  // residuals, or with the moments likelihood one per feature.
  std::size_t data_count() const;
  std::size_t curve_offset(std::size_t k) const { return offsets_[k]; }
  int threads() const { return pool_.threads(); }
  // Runs simulated and runs read from the evaluation cache so far.
  RunCounts run_counts() const { return pool_.counts(); }
  const RunCache* cache() const { return pool_.cache(); }
  // Curve k's model curve at theta (a run through the cache, not recorded).
  ModelCurve simulate(std::size_t k, const Eigen::VectorXd& theta, int member = -1) const;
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
  // parameters (held[k] true) are left zero and cost no run. An ensemble's
  // residuals are whitened with the covariance Sigma at `scaled` held fixed
  // (the evaluation there is taken from the history, or run in the batch).
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& scaled, double h, const std::vector<bool>& held = {});

  // Ensemble: e's residuals whitened with the covariance of `whitening`
  // (e's own when null), from the members in `use` (all when empty).
  WhitenedResiduals whiten(const Evaluation& e, const Evaluation* whitening = nullptr,
                           const std::vector<bool>& use = {}) const;
  bool ensemble() const { return model_.members() > 0; }
  // Forward runs per evaluation: curves, or scene groups times members.
  long runs_per_evaluation() const;
  // Per member: the recorded evaluations in which it became unstable.
  const std::vector<long>& member_failures() const { return member_failures_; }
  // The recorded evaluation at exactly `scaled` (the latest), or null.
  const Evaluation* find(const Eigen::VectorXd& scaled) const;
  // Jacobian from recorded runs: the evaluations at `scaled` and at
  // scaled +- h e_k (k not held) must be in the history (jacobian() made
  // them); ensemble residuals from the members in `use` only.
  Eigen::MatrixXd recorded_jacobian(const Eigen::VectorXd& scaled, double h, const std::vector<bool>& use,
                                    Eigen::VectorXd& residuals) const;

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
  mutable RunPool pool_;
  const std::atomic<bool>* stop_;
  std::size_t n_residuals_ = 0;
  std::vector<std::size_t> offsets_;
  std::vector<Evaluation> history_;
  std::size_t best_ = 0;
  long failures_ = 0;
  std::function<void(const Objective&)> on_batch_;
  std::vector<long> member_failures_;
  // The wall time of the last run of each (scene group, member): the batch's
  // runs are handed out longest first.
  mutable std::vector<double> slot_seconds_;
  mutable std::mutex slot_mutex_;

  // Runs the points, without recording them.
  std::vector<RunOutcome> run_batch(const std::vector<Eigen::VectorXd>& points) const;
  std::vector<Evaluation> run_points(const std::vector<Eigen::VectorXd>& points) const;
  std::vector<Evaluation> run_ensemble_points(const std::vector<Eigen::VectorXd>& points) const;
  void finish(Evaluation& e) const;  // chi_square and cost from the residuals (and log_det)
};

}  // namespace sootfit::fit
