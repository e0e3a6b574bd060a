#include "sootfit/fit/ensemble_result.hpp"

#include <cmath>

#include "sootfit/fit/likelihood.hpp"

namespace sootfit::fit {

double finite_mean(const std::vector<double>& v) {
  double sum = 0.0;
  int n = 0;
  for (double x : v) {
    if (std::isfinite(x)) sum += x, ++n;
  }
  return n > 0 ? sum / n : kUnknown;
}

double finite_sd(const std::vector<double>& v) {
  const double mean = finite_mean(v);
  double sum = 0.0;
  int n = 0;
  for (double x : v) {
    if (std::isfinite(x)) sum += (x - mean) * (x - mean), ++n;
  }
  return n > 1 ? std::sqrt(sum / (n - 1)) : kUnknown;
}

namespace {

std::vector<Eigen::Index> members_that_ran(const Evaluation& e) {
  std::vector<Eigen::Index> rows;
  for (std::size_t m = 0; m < e.member_failed.size(); ++m) {
    if (!e.member_failed[m]) rows.push_back(static_cast<Eigen::Index>(m));
  }
  return rows;
}

// Per feature listed on every curve: the measured values across the curves
// against the ensemble's mean and predicted spread (of the first curve).
std::vector<PopulationFeature> population(const std::vector<EnsembleFeatureResult>& features, std::size_t curves) {
  std::vector<PopulationFeature> out;
  if (curves < 2) return out;
  for (const EnsembleFeatureResult& first : features) {
    if (first.curve != features.front().curve) break;
    PopulationFeature p;
    p.name = first.name;
    std::vector<double> measured;
    for (const EnsembleFeatureResult& f : features) {
      if (f.name == first.name) measured.push_back(f.measured);
    }
    if (measured.size() != curves) continue;
    p.curves = static_cast<int>(curves);
    p.measured_mean = finite_mean(measured);
    p.measured_sd = finite_sd(measured);
    p.ensemble_mean = first.mean;
    p.ensemble_sd = first.total_sd;
    out.push_back(p);
  }
  return out;
}

}  // namespace

EnsembleResult ensemble_result(const Objective& objective, const Evaluation& best) {
  const ForwardModel& model = objective.model();
  EnsembleResult out;
  out.enabled = true;
  out.min_members = model.min_members();
  out.runs_per_evaluation = objective.runs_per_evaluation();
  if (model.config().ensemble.generate) out.cache_folder = ensemble_cache_folder(model.config());
  const std::vector<long>& failures = objective.member_failures();
  for (std::size_t m = 0; m < model.members(); ++m) {
    out.members.push_back(model.member(m).name);
    out.probe_particles.push_back(model.member(m).probe_particle);
    if (m < failures.size() && failures[m] > 0)
      out.unstable.push_back(model.member(m).name + " (unstable in " + std::to_string(failures[m]) + " of " +
                             std::to_string(objective.evaluations()) + " evaluations, left out of those)");
  }
  const std::vector<Eigen::Index> rows = members_that_ran(best);
  if (best.member_features.empty() || rows.size() < 2) return out;
  out.log_det = best.log_det;
  out.feature_transform = model.config().residual.feature_transform;
  out.likelihood = model.config().ensemble.moments ? "moments" : "gaussian";
  const bool linear = out.feature_transform == "none";
  const double own = 1.0 + 1.0 / static_cast<double>(rows.size());
  for (std::size_t k = 0; k < model.curves(); ++k) {
    const PreparedCurve& c = model.curve(k);
    const EnsembleGaussian g = ensemble_gaussian(best.member_features[k](rows, Eigen::all));
    out.shrinkage = shrinkage_weight(g.members, static_cast<int>(c.residual_features.size()));
    for (std::size_t i = 0; i < c.residual_features.size(); ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      EnsembleFeatureResult f;
      f.curve = c.spec.file;
      f.name = c.residual_features[i];
      const double s = c.feature_sigma.at(f.name);
      for (Eigen::Index m = 0; m < best.member_features[k].rows(); ++m)
        f.members.push_back(model.unscaled_feature(k, f.name, best.member_features[k](m, col)));
      f.measured = c.features.at(f.name);
      f.measurement_sd = s;
      if (linear) {
        f.mean = s * g.mean[col];
        f.geometric_sd = s * std::sqrt(g.geometric(col, col));
        f.total_sd = s * std::sqrt(g.covariance(col, col));
      } else {
        // The likelihood's Gaussian lives in asinh units; the report gives
        // the members' own mean and spread, in the feature's units.
        f.mean = finite_mean(f.members);
        f.geometric_sd = std::sqrt(own) * finite_sd(f.members);
        f.total_sd = std::hypot(f.geometric_sd, s);
      }
      out.features.push_back(f);
    }
  }
  out.population = population(out.features, model.curves());
  return out;
}

}  // namespace sootfit::fit
