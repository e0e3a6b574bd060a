#include "sootfit/fit/objective.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "sootfit/core/errors.hpp"
#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& task) {
  const std::size_t workers = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(threads, 1)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) task(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) {
    pool.emplace_back([&]() {
      for (std::size_t i = next++; i < n; i = next++) {
        try {
          task(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
        }
      }
    });
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

Objective::Objective(const ForwardModel& model, int threads, const std::atomic<bool>* stop)
    : model_(model),
      threads_(threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))),
      stop_(stop) {
  for (std::size_t k = 0; k < model.curves(); ++k) {
    offsets_.push_back(n_residuals_);
    n_residuals_ += model.residual_count(k);
  }
}

namespace {

// A failed (unstable) forward run counts as a very poor fit.
constexpr double kFailedResidual = 1e6;

}  // namespace

std::vector<Evaluation> Objective::evaluate(const std::vector<Eigen::VectorXd>& points) {
  const std::size_t n_curves = model_.curves();
  std::vector<Evaluation> out(points.size());
  std::vector<char> failed(points.size() * n_curves, 0);
  std::vector<char> interrupted(points.size() * n_curves, 0);
  for (std::size_t p = 0; p < points.size(); ++p) {
    out[p].scaled = points[p];
    out[p].residuals = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_residuals_));
  }
  const ParameterSet& params = model_.parameters();
  parallel_for(points.size() * n_curves, threads_, [&](std::size_t task) {
    const std::size_t p = task / n_curves, k = task % n_curves;
    const Eigen::Index n = static_cast<Eigen::Index>(model_.residual_count(k));
    try {
      const ModelCurve curve = model_.simulate(k, params.physical(points[p]), stop_);
      out[p].residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n) = model_.residuals(k, curve);
    } catch (const Interrupted&) {
      out[p].residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n).setConstant(kFailedResidual);
      interrupted[task] = 1;
    } catch (const InstabilityError&) {
      out[p].residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n).setConstant(kFailedResidual);
      failed[task] = 1;
    }
  });
  for (std::size_t p = 0; p < points.size(); ++p) {
    bool cut_short = false;
    for (std::size_t k = 0; k < n_curves; ++k) {
      out[p].failed = out[p].failed || failed[p * n_curves + k];
      cut_short = cut_short || interrupted[p * n_curves + k];
    }
    out[p].interrupted = cut_short;
    out[p].chi_square = out[p].residuals.squaredNorm();
    out[p].cost = cost_of(out[p].residuals);
    record(out[p]);
  }
  if (on_batch_) on_batch_(*this);
  return out;
}

Evaluation Objective::compute(const Eigen::VectorXd& scaled) const {
  Evaluation e;
  e.scaled = scaled;
  e.residuals = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_residuals_));
  const Eigen::VectorXd theta = model_.parameters().physical(scaled);
  for (std::size_t k = 0; k < model_.curves(); ++k) {
    const Eigen::Index n = static_cast<Eigen::Index>(model_.residual_count(k));
    try {
      e.residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n) =
          model_.residuals(k, model_.simulate(k, theta, stop_));
    } catch (const Interrupted&) {
      e.residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n).setConstant(kFailedResidual);
      e.interrupted = true;
    } catch (const InstabilityError&) {
      e.residuals.segment(static_cast<Eigen::Index>(offsets_[k]), n).setConstant(kFailedResidual);
      e.failed = true;
    }
  }
  e.chi_square = e.residuals.squaredNorm();
  e.cost = cost_of(e.residuals);
  return e;
}

double Objective::cost_of(const Eigen::VectorXd& r) const {
  const ResidualSpec& spec = model_.config().residual;
  if (spec.loss == "none") return r.squaredNorm();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < r.size(); ++i) sum += robust_loss(spec.loss, spec.loss_scale, r[i] * r[i]);
  return sum;
}

Eigen::MatrixXd Objective::jacobian(const Eigen::VectorXd& u, double h, const std::vector<bool>& held) {
  const Eigen::Index n = u.size();
  const auto is_held = [&](Eigen::Index k) { return static_cast<std::size_t>(k) < held.size() && held[static_cast<std::size_t>(k)]; };
  std::vector<Eigen::VectorXd> points;
  std::vector<Eigen::Index> columns;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (is_held(k)) continue;
    columns.push_back(k);
    for (double sign : {1.0, -1.0}) {
      Eigen::VectorXd v = u;
      v[k] += sign * h;
      points.push_back(v);
    }
  }
  const std::vector<Evaluation> runs = evaluate(points);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_residuals_), n);
  for (std::size_t c = 0; c < columns.size(); ++c) {
    J.col(columns[c]) = (runs[2 * c].residuals - runs[2 * c + 1].residuals) / (2.0 * h);
  }
  return J;
}

const Evaluation& Objective::best_since(long first) const {
  std::size_t best = best_;
  for (std::size_t i = static_cast<std::size_t>(std::max(first, 0L)); i < history_.size(); ++i) {
    if (best < static_cast<std::size_t>(first) || history_[i].cost < history_[best].cost) best = i;
  }
  return history_[best];
}

void Objective::record(const Evaluation& e) {
  // A run cut short by a stop request is not a point of the fit (the very
  // first one is kept all the same, so that there is a best point to report).
  if (e.interrupted && !history_.empty()) return;
  history_.push_back(e);
  if (e.failed) ++failures_;
  if (history_.size() == 1 || e.cost < history_[best_].cost) best_ = history_.size() - 1;
}

}  // namespace sootfit::fit
