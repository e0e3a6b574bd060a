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

constexpr double kReportedCorrelation = 0.1;

}  // namespace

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
    if (s.intervals == "profile") {
      parameters[p.name]["profile95"] = json::array({number(p.profile_lower), number(p.profile_upper)});
      parameters[p.name]["profile_runs"] = p.profile_runs;
      parameters[p.name]["profile_note"] = p.profile_note;
    }
  }

  json statistics = {
      {"method", s.method},
      {"residual", s.residual},
      {"n_evaluations", s.n_evaluations},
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

  return {{"parameters", std::move(parameters)}, {"minima", std::move(minima)}, {"statistics", std::move(statistics)},
          {"warnings", result.warnings},         {"correlations", std::move(correlations)},
          {"features", std::move(features)},     {"curves", std::move(curves)}};
}

}  // namespace sootfit::fit
