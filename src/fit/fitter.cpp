#include "sootfit/fit/fitter.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

std::string unit_of(const std::string& name) {
  auto ends = [&](const std::string& s) { return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0; };
  if (ends("_N_m")) return "N/m";
  if (ends("_kg_s")) return "kg/s";
  if (ends("_J")) return "J";
  if (ends("_m")) return "m";
  if (ends("_s")) return "s";
  if (ends("_kg_m3")) return "kg/m^3";
  return "";
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(5);
  o << v;
  return o.str();
}

void fill_parameters(FitResult& out, const ParameterSet& set, const Eigen::VectorXd& u, const CovarianceResult* cov) {
  const Eigen::VectorXd theta = set.physical(u);
  const Eigen::VectorXd lo = set.lower_scaled(), hi = set.upper_scaled();
  for (std::size_t k = 0; k < set.size(); ++k) {
    const FitParameter& p = set.parameters[k];
    const auto i = static_cast<Eigen::Index>(k);
    ParameterResult r;
    r.name = p.name;
    r.unit = unit_of(p.name);
    r.scale = p.scale == Scale::Log ? "log" : "linear";
    r.value = theta[i];
    r.initial = p.initial;
    r.lower = p.lower;
    r.upper = p.upper;
    const double width = hi[i] - lo[i];
    r.at_bound = u[i] <= lo[i] + 1e-6 * width || u[i] >= hi[i] - 1e-6 * width;
    if (cov) {
      r.identifiable = cov->identifiable[k];
      const double var = cov->scaled(i, i);
      if (r.identifiable && std::isfinite(var) && var >= 0) {
        const double su = std::sqrt(var);
        if (p.scale == Scale::Log) {
          r.stderr_ = r.value * su;  // delta method; the interval is log-normal
          r.ci95_lower = r.value * std::exp(-1.96 * su);
          r.ci95_upper = r.value * std::exp(1.96 * su);
        } else {
          r.stderr_ = p.derivative(u[i]) * su;
          r.ci95_lower = r.value - 1.96 * r.stderr_;
          r.ci95_upper = r.value + 1.96 * r.stderr_;
        }
      }
    }
    out.parameters.push_back(r);
  }
  const Eigen::Index n = static_cast<Eigen::Index>(set.size());
  out.correlation = Eigen::MatrixXd::Constant(n, n, kUnknown);
  if (cov) {
    for (Eigen::Index a = 0; a < n; ++a) {
      for (Eigen::Index b = 0; b < n; ++b) {
        out.correlation(a, b) = cov->scaled(a, b) / std::sqrt(cov->scaled(a, a) * cov->scaled(b, b));
      }
    }
  }
}

}  // namespace

FitResult run_fit(const FitConfig& config, const FitOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const ForwardModel model(config);
  for (std::size_t k = 0; k < model.curves(); ++k) {
    const PreparedCurve& c = model.curve(k);
    log("curve " + c.spec.file + ": " + std::to_string(c.axis.size()) + " points, noise " + fmt(c.sigma_N) + " N" +
        (c.sigma_estimated ? " (estimated)" : " (given)"));
  }
  Objective objective(model, options.threads > 0 ? options.threads : config.threads, options.stop);
  Eigen::VectorXd u = config.parameters.initial_scaled();
  objective.evaluate(u);
  log("start: chi-square " + fmt(objective.best().chi_square));

  FitResult out;
  out.config = config.path;
  std::string method, termination;
  bool interrupted = false, exhausted = false;
  double step = 0.01;
  for (const StageSpec& stage : config.pipeline) {
    if (objective.stop_requested()) {
      interrupted = true;
      break;
    }
    const StageResult r = stage.method == "ceres" ? run_ceres_stage(objective, stage, config.residual, u)
                                                  : run_nlopt_stage(objective, stage, config.residual, u);
    if (stage.method == "ceres") step = stage.relative_step;
    u = r.best_scaled;
    method += (method.empty() ? "" : " -> ") + stage.method;
    termination += (termination.empty() ? "" : "; ") + stage.method + ": " + r.termination;
    interrupted = interrupted || r.interrupted;
    exhausted = r.budget_exhausted && !r.interrupted;
    log(stage.method + ": " + r.termination + ", " + std::to_string(r.evaluations) + " forward runs, best chi-square " +
        fmt(objective.best().chi_square));
    if (interrupted) break;
  }
  // The reported point; the covariance below records more evaluations.
  const Evaluation best = objective.best();
  u = best.scaled;

  std::optional<CovarianceResult> cov;
  if (config.covariance && !interrupted) {
    cov = covariance_at(objective, u, step);
    if (objective.stop_requested()) {
      // Its runs were cut short: the Jacobian is of failed runs, and its
      // "not identifiable" verdicts and null errors would be false.
      cov.reset();
      interrupted = true;
      termination += (termination.empty() ? "" : "; ") + std::string("covariance: interrupted");
      out.warnings.push_back("interrupted during the covariance runs: no standard errors or correlations");
    } else {
      for (const std::string& w : cov->warnings) out.warnings.push_back(w);
    }
  }
  fill_parameters(out, config.parameters, u, cov ? &*cov : nullptr);

  FitStatistics& s = out.statistics;
  s.method = method;
  s.residual = config.residual.kind == ResidualKind::Features ? "features" : "pointwise";
  if (config.residual.loss != "none") s.residual += " (" + config.residual.loss + " loss)";
  s.n_data = static_cast<long>(objective.residual_count());
  s.n_variables = static_cast<long>(config.parameters.size());
  s.chi_square = best.chi_square;
  const double n = static_cast<double>(s.n_data), p = static_cast<double>(s.n_variables);
  s.reduced_chi_square = s.n_data > s.n_variables ? s.chi_square / (n - p) : kUnknown;
  s.aic = n * std::log(s.chi_square / n) + 2.0 * p;
  s.bic = n * std::log(s.chi_square / n) + std::log(n) * p;
  s.termination = interrupted ? "interrupted: best point so far (" + termination + ")" : termination;
  s.complete = !interrupted && !exhausted;

  // The curves at the best point (not counted as fit evaluations); skipped
  // after a stop request, which must end the run promptly.
  const Eigen::VectorXd theta = config.parameters.physical(u);
  if (interrupted) out.warnings.push_back("interrupted: the fitted curves were not simulated again for the report");
  for (std::size_t k = 0; k < model.curves() && !interrupted; ++k) {
    try {
      const ModelCurve m = model.simulate(k, theta);
      if (2 * m.points_outside > m.force_N.size()) {
        out.warnings.push_back("curve " + model.curve(k).spec.file + ": " + std::to_string(m.points_outside) + " of " +
                               std::to_string(m.force_N.size()) + " measured points lie outside the simulated run (" +
                               model.curve(k).axis_label + " from " + fmt(m.simulated_from) + " to " +
                               fmt(m.simulated_to) + "), where the model holds its end values: check the curve's "
                               "axis unit, time_scale or offset");
      }
      out.curves.push_back(model.comparison(k, m));
      if (config.residual.kind == ResidualKind::Features) {
        for (const FeatureComparison& f : model.feature_comparison(k, m)) out.features.push_back(f);
      }
    } catch (const std::exception& e) {
      out.warnings.push_back(std::string("the best point could not be simulated again: ") + e.what());
    }
  }
  for (const Evaluation& e : objective.history()) {
    const Eigen::VectorXd x = config.parameters.physical(e.scaled);
    out.history_parameters.emplace_back(x.data(), x.data() + x.size());
    out.history_chi_square.push_back(e.chi_square);
  }
  s.n_evaluations = objective.evaluations();
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();

  for (const ParameterResult& r : out.parameters) {
    if (r.at_bound) out.warnings.push_back(r.name + " is at a bound: the data push it beyond [" + fmt(r.lower) + ", " + fmt(r.upper) + "]");
    if (r.identifiable && std::isfinite(r.stderr_) && r.stderr_ > std::abs(r.value)) {
      out.warnings.push_back(r.name + " is poorly determined: standard error larger than the value");
    }
  }
  if (objective.failures() > 0) {
    out.warnings.push_back(std::to_string(objective.failures()) + " forward runs became unstable and counted as failed fits");
  }
  if (std::isfinite(s.reduced_chi_square) && (s.reduced_chi_square > 4.0 || s.reduced_chi_square < 0.25)) {
    out.warnings.push_back("reduced chi-square " + fmt(s.reduced_chi_square) +
                           " is far from 1: the noise level or the model does not describe the residuals");
  }
  if (!s.complete) out.warnings.push_back(interrupted ? "the fit was interrupted: this is the best point so far"
                                                      : "the last stage ran out of budget before converging");
  return out;
}

}  // namespace sootfit::fit
