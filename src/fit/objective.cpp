#include "sootfit/fit/objective.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "sootfit/core/errors.hpp"
#include "sootfit/fit/likelihood.hpp"
#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

Objective::Objective(const ForwardModel& model, int threads, const std::atomic<bool>* stop, const std::string& cache_folder)
    : model_(model), pool_(threads, cache_folder), stop_(stop) {
  for (std::size_t k = 0; k < model.curves(); ++k) {
    offsets_.push_back(n_residuals_);
    n_residuals_ += model.residual_count(k);
  }
  slot_seconds_.assign(model.scene_groups().size() * std::max<std::size_t>(1, model.members()), 0.0);
}

namespace {

// A failed (unstable) forward run counts as a very poor fit.
constexpr double kFailedResidual = 1e6;

}  // namespace

// The runs of a batch: every (point, scene group, member) is one request,
// task t = (p * groups + g) * members + m (members = 1 without an ensemble);
// each run serves the curves of its group.
std::vector<RunOutcome> Objective::run_batch(const std::vector<Eigen::VectorXd>& points) const {
  const auto& groups = model_.scene_groups();
  const std::size_t n_groups = groups.size(), n_members = std::max<std::size_t>(1, model_.members());
  const std::size_t per_point = n_groups * n_members;
  std::vector<RunRequest> requests;
  std::vector<double> cost;
  for (std::size_t t = 0; t < points.size() * per_point; ++t) {
    const std::size_t p = t / per_point, g = (t / n_members) % n_groups, m = t % n_members;
    requests.push_back(model_.request(groups[g].front(), model_.parameters().physical(points[p]),
                                      model_.members() > 0 ? static_cast<int>(m) : -1));
  }
  {
    std::lock_guard<std::mutex> lock(slot_mutex_);
    for (std::size_t t = 0; t < requests.size(); ++t) cost.push_back(slot_seconds_[t % per_point]);
  }
  std::vector<RunOutcome> outcomes = pool_.run(requests, cost, stop_);
  std::lock_guard<std::mutex> lock(slot_mutex_);
  for (std::size_t t = 0; t < outcomes.size(); ++t) {
    outcomes[t].rethrow_bad_input();
    if (outcomes[t].status == RunStatus::Done) slot_seconds_[t % per_point] = outcomes[t].result.wall_seconds;
  }
  return outcomes;
}

std::vector<Evaluation> Objective::run_points(const std::vector<Eigen::VectorXd>& points) const {
  if (ensemble()) return run_ensemble_points(points);
  const auto& groups = model_.scene_groups();
  const std::size_t n_groups = groups.size();
  const std::vector<RunOutcome> runs = run_batch(points);
  const ParameterSet& params = model_.parameters();
  std::vector<Evaluation> out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    Evaluation& e = out[p];
    e.scaled = points[p];
    e.residuals = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_residuals_));
    const Eigen::VectorXd theta = params.physical(points[p]);
    for (std::size_t g = 0; g < n_groups; ++g) {
      const RunOutcome& run = runs[p * n_groups + g];
      for (std::size_t k : groups[g]) {
        auto block = e.residuals.segment(static_cast<Eigen::Index>(offsets_[k]), static_cast<Eigen::Index>(model_.residual_count(k)));
        if (run.status == RunStatus::Done) block = model_.residuals(k, model_.model_curve(k, theta, run.result));
        else block.setConstant(kFailedResidual);
      }
      e.failed = e.failed || run.status == RunStatus::Unstable;
      e.interrupted = e.interrupted || run.status == RunStatus::Interrupted;
    }
    finish(e);
  }
  return out;
}

// Results are stored by index, so the thread or rank count changes nothing.
std::vector<Evaluation> Objective::run_ensemble_points(const std::vector<Eigen::VectorXd>& points) const {
  const auto& groups = model_.scene_groups();
  const std::size_t n_groups = groups.size(), n_members = model_.members(), per_point = n_groups * n_members;
  const std::vector<RunOutcome> runs = run_batch(points);
  const ParameterSet& params = model_.parameters();
  std::vector<Evaluation> out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    Evaluation& e = out[p];
    e.scaled = points[p];
    const Eigen::VectorXd theta = params.physical(points[p]);
    for (std::size_t k = 0; k < model_.curves(); ++k) {
      e.member_features.push_back(Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(n_members),
                                                            static_cast<Eigen::Index>(model_.residual_count(k)),
                                                            std::numeric_limits<double>::quiet_NaN()));
    }
    e.member_failed.assign(n_members, 0);
    for (std::size_t t = 0; t < per_point; ++t) {
      const std::size_t g = t / n_members, m = t % n_members;
      const RunOutcome& run = runs[p * per_point + t];
      e.member_failed[m] = e.member_failed[m] || run.status == RunStatus::Unstable;
      e.interrupted = e.interrupted || run.status == RunStatus::Interrupted;
      if (run.status != RunStatus::Done) continue;
      for (std::size_t k : groups[g]) {
        e.member_features[k].row(static_cast<Eigen::Index>(m)) =
            model_.scaled_features(k, model_.model_curve(k, theta, run.result)).transpose();
      }
    }
    for (std::size_t m = 0; m < n_members; ++m) {
      if (!e.member_failed[m]) continue;
      for (Eigen::MatrixXd& f : e.member_features) f.row(static_cast<Eigen::Index>(m)).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    const WhitenedResiduals w = e.interrupted ? WhitenedResiduals{{}, 0.0, false} : whiten(e);
    e.failed = !w.enough && !e.interrupted;
    e.residuals = w.enough ? w.residuals : Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n_residuals_), kFailedResidual);
    e.log_det = w.enough ? w.log_det : 0.0;
    finish(e);
  }
  return out;
}

ModelCurve Objective::simulate(std::size_t k, const Eigen::VectorXd& theta, int member) const {
  std::vector<RunOutcome> runs = pool_.run({model_.request(k, theta, member)}, {}, nullptr);
  runs.front().rethrow();
  return model_.model_curve(k, theta, runs.front().result);
}

WhitenedResiduals Objective::whiten(const Evaluation& e, const Evaluation* whitening, const std::vector<bool>& use) const {
  const Evaluation& w = whitening ? *whitening : e;
  const std::size_t n_members = model_.members();
  const auto usable = [&](const Evaluation& at, std::size_t m) {
    return !at.member_failed.empty() && !at.member_failed[m] && (use.empty() || use[m]);
  };
  std::vector<Eigen::Index> rows_e, rows_w;
  for (std::size_t m = 0; m < n_members; ++m) {
    if (usable(e, m)) rows_e.push_back(static_cast<Eigen::Index>(m));
    if (usable(w, m)) rows_w.push_back(static_cast<Eigen::Index>(m));
  }
  const std::size_t needed = static_cast<std::size_t>(std::max(2, use.empty() ? model_.min_members() : 2));
  WhitenedResiduals out;
  out.residuals = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_residuals_));
  if (rows_e.size() < needed || rows_w.size() < needed) {
    out.enough = false;
    out.residuals.setConstant(kFailedResidual);
    return out;
  }
  if (model_.config().ensemble.moments) {
    // The measured mean against the members' mean, in the first curve's
    // block of the residual (the others stay zero), every curve in the first
    // one's feature scales (in which the members' features are): likelihood.hpp.
    const auto width = static_cast<Eigen::Index>(model_.residual_count(0));
    Eigen::MatrixXd measured(static_cast<Eigen::Index>(model_.curves()), width);
    for (std::size_t k = 0; k < model_.curves(); ++k) measured.row(static_cast<Eigen::Index>(k)) = model_.scaled_measured(k, 0).transpose();
    const EnsembleGaussian g = moments_gaussian(measured, static_cast<int>(rows_e.size()), model_.measurement_variance(0));
    const Eigen::VectorXd mean = e.member_features[0](rows_e, Eigen::all).colwise().mean().transpose();
    out.residuals.head(width) = whitened_residual(g, mean, g.mean);
    out.log_det = g.log_det;
    return out;
  }
  // Every curve's features side by side (the residual's order): one Gaussian,
  // since the curves' means come from the same members (likelihood.hpp).
  Eigen::MatrixXd stacked_w(static_cast<Eigen::Index>(rows_w.size()), out.residuals.size());
  Eigen::MatrixXd stacked_e(static_cast<Eigen::Index>(rows_e.size()), out.residuals.size());
  FeatureColumns columns;
  for (std::size_t k = 0; k < model_.curves(); ++k) {
    const auto at = static_cast<Eigen::Index>(offsets_[k]);
    const auto width = static_cast<Eigen::Index>(model_.residual_count(k));
    stacked_w.middleCols(at, width) = w.member_features[k](rows_w, Eigen::all);
    stacked_e.middleCols(at, width) = e.member_features[k](rows_e, Eigen::all);
    out.residuals.segment(at, width) = model_.scaled_measured(k);
    for (const std::string& name : model_.curve(k).residual_features) {
      columns.curve.push_back(static_cast<int>(k));
      columns.feature.push_back(name);
    }
    const Eigen::VectorXd variance = model_.measurement_variance(k);
    columns.measurement_variance.insert(columns.measurement_variance.end(), variance.begin(), variance.end());
  }
  const EnsembleGaussian g = ensemble_gaussian(stacked_w, columns);
  const Eigen::VectorXd mean = stacked_e.colwise().mean().transpose();
  out.residuals = whitened_residual(g, mean, out.residuals);
  out.log_det = g.log_det;
  return out;
}

void Objective::finish(Evaluation& e) const {
  e.chi_square = e.residuals.squaredNorm();
  e.cost = cost_of(e.residuals) + e.log_det;
}

std::size_t Objective::data_count() const {
  return model_.config().ensemble.moments ? model_.residual_count(0) : n_residuals_;
}

long Objective::runs_per_evaluation() const {
  return static_cast<long>(model_.scene_groups().size() * std::max<std::size_t>(1, model_.members()));
}

std::vector<Evaluation> Objective::evaluate(const std::vector<Eigen::VectorXd>& points) {
  std::vector<Evaluation> out = run_points(points);
  for (const Evaluation& e : out) record(e);
  if (on_batch_) on_batch_(*this);
  return out;
}

Evaluation Objective::compute(const Eigen::VectorXd& scaled) const { return run_points({scaled}).front(); }

double Objective::cost_of(const Eigen::VectorXd& r) const {
  const ResidualSpec& spec = model_.config().residual;
  if (spec.loss == "none") return r.squaredNorm();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < r.size(); ++i) sum += robust_loss(spec.loss, spec.loss_scale, r[i] * r[i]);
  return sum;
}

const Evaluation* Objective::find(const Eigen::VectorXd& scaled) const {
  for (auto e = history_.rbegin(); e != history_.rend(); ++e) {
    if (e->scaled.size() == scaled.size() && e->scaled == scaled) return &*e;
  }
  return nullptr;
}

namespace {

// The points of a central-difference Jacobian: u +- h e_k for each free k.
std::vector<Eigen::VectorXd> difference_points(const Eigen::VectorXd& u, double h, const std::vector<Eigen::Index>& columns) {
  std::vector<Eigen::VectorXd> points;
  for (Eigen::Index k : columns) {
    for (double sign : {1.0, -1.0}) {
      Eigen::VectorXd v = u;
      v[k] += sign * h;
      points.push_back(v);
    }
  }
  return points;
}

std::vector<Eigen::Index> free_columns(Eigen::Index n, const std::vector<bool>& held) {
  std::vector<Eigen::Index> columns;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!(static_cast<std::size_t>(k) < held.size() && held[static_cast<std::size_t>(k)])) columns.push_back(k);
  }
  return columns;
}

}  // namespace

Eigen::MatrixXd Objective::jacobian(const Eigen::VectorXd& u, double h, const std::vector<bool>& held) {
  const std::vector<Eigen::Index> columns = free_columns(u.size(), held);
  std::vector<Eigen::VectorXd> points = difference_points(u, h, columns);
  const bool run_centre = ensemble() && find(u) == nullptr;
  if (run_centre) points.insert(points.begin(), u);
  std::vector<Evaluation> runs = evaluate(points);
  if (run_centre) runs.erase(runs.begin());
  const Evaluation* centre = ensemble() ? find(u) : nullptr;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_residuals_), u.size());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const Eigen::VectorXd plus = centre ? whiten(runs[2 * c], centre).residuals : runs[2 * c].residuals;
    const Eigen::VectorXd minus = centre ? whiten(runs[2 * c + 1], centre).residuals : runs[2 * c + 1].residuals;
    J.col(columns[c]) = (plus - minus) / (2.0 * h);
  }
  return J;
}

Eigen::MatrixXd Objective::recorded_jacobian(const Eigen::VectorXd& u, double h, const std::vector<bool>& use,
                                             Eigen::VectorXd& residuals) const {
  const Evaluation* centre = find(u);
  if (!centre) throw std::logic_error("recorded_jacobian: no recorded evaluation at the point");
  residuals = whiten(*centre, centre, use).residuals;
  const std::vector<Eigen::Index> columns = free_columns(u.size(), {});
  const std::vector<Eigen::VectorXd> points = difference_points(u, h, columns);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_residuals_), u.size());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const Evaluation* plus = find(points[2 * c]);
    const Evaluation* minus = find(points[2 * c + 1]);
    if (!plus || !minus) throw std::logic_error("recorded_jacobian: a difference point was not evaluated");
    J.col(columns[c]) = (whiten(*plus, centre, use).residuals - whiten(*minus, centre, use).residuals) / (2.0 * h);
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
  member_failures_.resize(model_.members(), 0);
  for (std::size_t m = 0; m < e.member_failed.size(); ++m) member_failures_[m] += e.member_failed[m];
  if (history_.size() == 1 || e.cost < history_[best_].cost) best_ = history_.size() - 1;
}

}  // namespace sootfit::fit
