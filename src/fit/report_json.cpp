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
  json parameters = json::object();
  for (const ParameterResult& p : result.parameters)
    parameters[p.name] = {
        {"value", number(p.value)},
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

  const FitStatistics& s = result.statistics;
  json statistics = {
      {"method", s.method},
      {"residual", s.residual},
      {"n_evaluations", s.n_evaluations},
      {"n_data", s.n_data},
      {"n_variables", s.n_variables},
      {"chi_square", number(s.chi_square)},
      {"reduced_chi_square", number(s.reduced_chi_square)},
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

  return {{"parameters", std::move(parameters)}, {"statistics", std::move(statistics)},
          {"warnings", result.warnings},         {"correlations", std::move(correlations)},
          {"features", std::move(features)},     {"curves", std::move(curves)}};
}

}  // namespace sootfit::fit
