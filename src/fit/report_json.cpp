// report.json: the fit's numbers under stable keys.
#include <cmath>
#include <cstddef>

#include "sootfit/fit/report.hpp"

namespace sootfit::fit {
namespace {

using nlohmann::json;

// JSON has no NaN or infinity: an unknown value, or an unbounded side, is null.
// (nlohmann would print null for them too, but only on dump; the object itself
// would still hold a NaN number.)
json number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json numbers(const std::vector<double>& values) {
  json out = json::array();
  for (double v : values) out.push_back(number(v));
  return out;
}

constexpr double kReportedCorrelation = 0.1;

}  // namespace

json ensemble_json(const EnsembleResult& e) {
  json features = json::array();
  for (const EnsembleFeatureResult& f : e.features)
    features.push_back({{"curve", f.curve}, {"name", f.name}, {"measured", number(f.measured)}, {"mean", number(f.mean)},
                        {"geometric_sd", number(f.geometric_sd)}, {"measurement_sd", number(f.measurement_sd)},
                        {"total_sd", number(f.total_sd)}, {"members", numbers(f.members)}});
  json population = json::array();
  for (const PopulationFeature& p : e.population)
    population.push_back({{"name", p.name}, {"curves", p.curves}, {"measured_mean", number(p.measured_mean)},
                          {"measured_sd", number(p.measured_sd)}, {"ensemble_mean", number(p.ensemble_mean)},
                          {"ensemble_sd", number(p.ensemble_sd)}});
  json member_count = json::object();
  for (const MemberCountInterval& m : e.member_count)
    member_count[m.name] = {{"ci95_m", json::array({number(m.lower_m), number(m.upper_m)})},
                            {"ci95_2m", json::array({number(m.lower_2m), number(m.upper_2m)})}};
  return {{"members", e.members},
          {"probe_particles", e.probe_particles},
          {"min_members", e.min_members},
          {"unstable", e.unstable},
          {"runs_per_evaluation", e.runs_per_evaluation},
          {"log_det", number(e.log_det)},
          {"shrinkage", number(e.shrinkage)},
          {"feature_transform", e.feature_transform},
          {"likelihood", e.likelihood},
          {"cache_folder", e.cache_folder},
          {"features", std::move(features)},
          {"population", std::move(population)},
          {"m", e.members_m},
          {"member_count", std::move(member_count)}};
}

json report_json(const FitResult& result) {
  const FitStatistics& s = result.statistics;
  json parameters = json::object();
  for (const ParameterResult& p : result.parameters) {
    parameters[p.name] = {
        // Not identifiable: no value is reported; the optimiser's last one is kept apart.
        {"value", p.identifiable ? number(p.value) : json(nullptr)},
        {"stderr", number(p.stderr_)},
        {"ci95", json::array({number(p.ci95_lower), number(p.ci95_upper)})},
        {"initial", number(p.initial)},
        {"lower", number(p.lower)},
        {"upper", number(p.upper)},
        {"at_bound", p.at_bound},
        {"unit", p.unit},
        {"scale", p.scale},
        {"identifiable", p.identifiable},
    };
    if (!p.identifiable) parameters[p.name]["last_value"] = number(p.value);
    if (s.intervals != "wald") {  // "profile" or "grid"
      parameters[p.name]["profile95"] = json::array({number(p.profile_lower), number(p.profile_upper)});
      parameters[p.name]["profile_runs"] = p.profile_runs;
      parameters[p.name]["profile_note"] = p.profile_note;
    }
  }

  json statistics = {
      {"method", s.method},
      {"residual", s.residual},
      {"n_evaluations", s.n_evaluations},
      {"n_forward_runs", s.n_forward_runs},
      {"n_cached_runs", s.n_cached_runs},
      {"n_data", s.n_data},
      {"n_variables", s.n_variables},
      {"chi_square", number(s.chi_square)},
      {"reduced_chi_square", number(s.reduced_chi_square)},
      {"goodness_of_fit_p", number(s.goodness_of_fit_p)},
      {"goodness_of_fit_note", s.goodness_of_fit_note},
      {"covariance_scaled", s.covariance_scaled},
      {"covariance_scale", number(s.covariance_scale)},
      {"intervals", s.intervals},
      {"profile_runs", s.profile_runs},
      {"aic", number(s.aic)},
      {"bic", number(s.bic)},
      {"wall_seconds", number(s.wall_seconds)},
      {"termination", s.termination},
      {"complete", s.complete},
  };

  json correlations = json::object();
  const std::size_t n = result.parameters.size();
  if (static_cast<std::size_t>(result.correlation.rows()) == n &&
      static_cast<std::size_t>(result.correlation.cols()) == n)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        const double r =
            result.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
        if (i != j && std::abs(r) > kReportedCorrelation)  // false for NaN
          correlations[result.parameters[i].name][result.parameters[j].name] = r;
      }

  json features = json::array();
  for (const FeatureComparison& f : result.features)
    features.push_back({{"curve", f.curve},
                        {"name", f.name},
                        {"measured", number(f.measured)},
                        {"fitted", number(f.fitted)},
                        {"sigma", number(f.sigma)}});

  json curves = json::array();
  for (const CurveComparison& c : result.curves) {
    curves.push_back({{"name", c.name},
                      {"sigma_N", number(c.sigma_N)},
                      {"sigma_estimated", c.sigma_estimated},
                      {"n_points", c.axis.size()}});
    if (!c.calibration.empty()) curves.back()["calibration"] = c.calibration;  // instrument files only
  }

  json minima = json::array();
  for (const Minimum& m : result.minima) {
    json values = json::object();
    for (std::size_t k = 0; k < m.values.size() && k < result.parameters.size(); ++k)
      values[result.parameters[k].name] = number(m.values[k]);
    minima.push_back({{"values", std::move(values)}, {"chi_square", number(m.chi_square)}, {"starts", m.starts}});
  }

  json out = {{"parameters", std::move(parameters)}, {"minima", std::move(minima)}, {"statistics", std::move(statistics)},
              {"warnings", result.warnings},         {"correlations", std::move(correlations)},
              {"features", std::move(features)},     {"curves", std::move(curves)}};
  if (result.ensemble.enabled) out["ensemble"] = ensemble_json(result.ensemble);
  return out;
}

}  // namespace sootfit::fit
