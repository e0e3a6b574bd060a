#include "sootfit/fit/fitter.hpp"

#include <chrono>
#include <filesystem>
#include <cmath>
#include <sstream>
#include <thread>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "sootfit/fit/ensemble_result.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/goodness_of_fit.hpp"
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

// One progress line per batch of forward runs: runs out of the budget, the
// best chi-square so far, and the time left if the budget is used up.
std::function<void(const Objective&)> progress_line(const FitOptions& options, long budget,
                                                   std::chrono::steady_clock::time_point start) {
  if (!options.log) return {};
  return [log = options.log, budget, start](const Objective& o) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const long done = o.evaluations();
    const double eta = done < budget ? elapsed / static_cast<double>(done) * static_cast<double>(budget - done) : 0.0;
    const std::string unit = o.ensemble() ? " evaluations (" + std::to_string(o.runs_per_evaluation()) + " forward runs each)"
                                          : " forward runs";
    log(std::to_string(done) + " of at most " + std::to_string(budget) + unit +
        (o.ensemble() ? ", best cost (chi-square + ln det Sigma) " + fmt(o.best().cost) : ", best chi-square " + fmt(o.best().chi_square)) + ", " + limits::describe_seconds(elapsed) + " elapsed, ETA at most " + limits::describe_seconds(eta));
  };
}

std::vector<Minimum> physical_minima(const ParameterSet& set, const std::vector<LocalMinimum>& minima) {
  std::vector<Minimum> out;
  for (const LocalMinimum& m : minima) {
    const Eigen::VectorXd theta = set.physical(m.scaled);
    out.push_back({std::vector<double>(theta.data(), theta.data() + theta.size()), m.chi_square, m.starts});
  }
  return out;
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

// The scene of curve k at theta, ready to be written elsewhere: the
// aggregate file made absolute (scene paths are relative to the scene file).
nlohmann::json best_scene(const ForwardModel& model, std::size_t k, const Eigen::VectorXd& theta) {
  const FitConfig& config = model.config();
  CurveSceneDocument scene = curve_scene_document(config, k, theta);
  if (model.members() > 0) apply_member(scene.document, scene.set_keys, model.member(0), config.path);
  nlohmann::json& document = scene.document;
  if (document.contains("aggregate") && document["aggregate"].contains("file") && document["aggregate"]["file"].is_string()) {
    const std::filesystem::path file = document["aggregate"]["file"].get<std::string>();
    const std::filesystem::path folder = std::filesystem::path(config.scene_path).parent_path();
    document["aggregate"]["file"] = std::filesystem::absolute(folder / file).lexically_normal().string();
  }
  return document;
}

// The start point of an ensemble fit must run at least min_members members.
void check_ensemble_start(const Objective& objective, const Evaluation& start) {
  if (!objective.ensemble() || !start.failed) return;
  const ForwardModel& model = objective.model();
  std::string names;
  std::size_t unstable = 0;
  for (std::size_t m = 0; m < start.member_failed.size(); ++m) {
    if (!start.member_failed[m]) continue;
    names += (names.empty() ? "" : ", ") + model.member(m).name;
    ++unstable;
  }
  throw InstabilityError("ensemble: " + std::to_string(unstable) + " of " + std::to_string(model.members()) +
                         " members became unstable at the start values (" + names + "); the " +
                         std::to_string(model.members() - unstable) + " left are fewer than ensemble.min_members = " +
                         std::to_string(model.min_members()) + ": fix the scene (time step, stiffnesses) or lower min_members");
}

// The member-count table: each parameter's Wald interval from the first half
// of the members (M) and from all (2M), on the covariance runs already made.
void fill_member_count(FitResult& out, const Objective& objective, const Eigen::VectorXd& u, double step,
                       const FitConfig& config) {
  const std::size_t all = objective.model().members();
  if (all < 4) return;
  const std::size_t half = all / 2;
  std::vector<bool> first_half(all, false);
  for (std::size_t m = 0; m < half; ++m) first_half[m] = true;
  Eigen::VectorXd r;
  const Eigen::MatrixXd J = objective.recorded_jacobian(u, step, first_half, r);
  CovarianceResult cov = covariance_of(u, r, J, config.parameters.names());
  const double n = static_cast<double>(r.size()), p = static_cast<double>(u.size());
  if (config.scale_covariance && n > p) cov.scaled *= r.squaredNorm() / (n - p);
  FitResult with_half;
  fill_parameters(with_half, config.parameters, u, &cov);
  out.ensemble.members_m = static_cast<int>(half);
  for (std::size_t k = 0; k < out.parameters.size(); ++k) {
    out.ensemble.member_count.push_back({out.parameters[k].name, with_half.parameters[k].ci95_lower,
                                         with_half.parameters[k].ci95_upper, out.parameters[k].ci95_lower,
                                         out.parameters[k].ci95_upper});
  }
}

// The fitted features of an ensemble fit are the ensemble's mean, with the total spread as their scale.
void use_ensemble_features(FitResult& out) {
  for (FeatureComparison& f : out.features) {
    for (const EnsembleFeatureResult& e : out.ensemble.features) {
      if (e.curve == f.curve && e.name == f.name) {
        f.fitted = e.mean;
        f.sigma = e.total_sd;
      }
    }
  }
}

// The chi-square p-value and what it means for this fit.
void assess_goodness_of_fit(FitStatistics& s, const ForwardModel& model) {
  const double dof = static_cast<double>(s.n_data - s.n_variables);
  s.goodness_of_fit_p = chi_square_p_value(s.chi_square, dof);
  bool estimated = false;
  for (std::size_t k = 0; k < model.curves(); ++k) estimated = estimated || model.curve(k).sigma_estimated;
  if (!(dof > 0.0)) {
    s.goodness_of_fit_note = "no degrees of freedom left (as many parameters as data): no goodness of fit";
  } else if (estimated) {
    s.goodness_of_fit_note =
        "the noise level of at least one curve was estimated from the curve itself, so the p-value tests the model "
        "against that estimate: it is only as good as the estimate, and a noise estimate that absorbs misfit makes "
        "the p-value too kind";
  } else {
    s.goodness_of_fit_note = "P(chi-square >= observed) for " + fmt(dof) +
                             " degrees of freedom, if the model were right and the stated noise levels exact";
  }
}

// Scaled Wald standard errors of the scaled parameters (NaN where unknown).
Eigen::VectorXd scaled_errors(const CovarianceResult& cov) {
  Eigen::VectorXd sd(cov.scaled.rows());
  for (Eigen::Index k = 0; k < sd.size(); ++k) {
    const double var = cov.scaled(k, k);
    sd[k] = cov.identifiable[static_cast<std::size_t>(k)] && var >= 0.0 ? std::sqrt(var) : kUnknown;
  }
  return sd;
}

void fill_profiles(FitResult& out, const ParameterSet& set, const std::vector<ProfileInterval>& profiles) {
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    const ProfileInterval& p = profiles[k];
    ParameterResult& r = out.parameters[k];
    const auto physical_at = [&](double scaled) {
      if (!std::isfinite(scaled)) return kUnknown;
      Eigen::VectorXd v = set.initial_scaled();
      v[static_cast<Eigen::Index>(k)] = scaled;
      return set.physical(v)[static_cast<Eigen::Index>(k)];
    };
    r.profile_lower = physical_at(p.lower_scaled);
    r.profile_upper = physical_at(p.upper_scaled);
    r.profile_runs = p.runs;
    std::string note;
    if (p.open_below) note += "open below: the threshold is not reached before the lower bound";
    if (p.open_above) note += std::string(note.empty() ? "" : "; ") + "open above: the threshold is not reached before the upper bound";
    if (!std::isfinite(r.profile_lower) || !std::isfinite(r.profile_upper)) {
      note += std::string(note.empty() ? "" : "; ") + "an end was not located within the profile's points";
    }
    r.profile_note = note;
    out.statistics.profile_runs += p.runs;
  }
}

void add_warnings(FitResult& out, const Objective& objective) {
  const FitStatistics& s = out.statistics;
  for (const ParameterResult& r : out.parameters) {
    if (r.at_bound) out.warnings.push_back(r.name + " is at a bound: the data push it beyond [" + fmt(r.lower) + ", " + fmt(r.upper) + "]");
    if (r.identifiable && std::isfinite(r.stderr_) && r.stderr_ > std::abs(r.value)) {
      out.warnings.push_back(r.name + " is poorly determined: standard error larger than the value");
    }
    if (!r.profile_note.empty()) out.warnings.push_back(r.name + " profile interval: " + r.profile_note);
  }
  if (objective.failures() > 0) {
    out.warnings.push_back(std::to_string(objective.failures()) + " forward runs became unstable and counted as failed fits");
  }
  if (std::isfinite(s.goodness_of_fit_p) && s.goodness_of_fit_p < kGoodnessOfFitWarningP) {
    out.warnings.push_back("goodness of fit p = " + p_value_text(s.goodness_of_fit_p) + " (chi-square " + fmt(s.chi_square) +
                           " for " + std::to_string(s.n_data - s.n_variables) +
                           " degrees of freedom): the model does not describe the data to within the noise; "
                           "this may be a false minimum, a wrong model or an underestimated noise level");
  } else if (std::isfinite(s.reduced_chi_square) && s.reduced_chi_square < 0.25) {
    out.warnings.push_back("reduced chi-square " + fmt(s.reduced_chi_square) +
                           " is far below 1: the stated noise level is larger than the residuals");
  }
  for (std::size_t m = 1; m < out.minima.size(); ++m) {
    if (out.minima[m].chi_square - out.minima.front().chi_square < 1.0) {
      out.warnings.push_back("multistart: another minimum lies within a chi-square difference of 1 of the best (" +
                             fmt(out.minima[m].chi_square) + " against " + fmt(out.minima.front().chi_square) +
                             "): the optimum is not unique at this noise level");
      break;
    }
  }
}

}  // namespace

FitResult run_fit(const FitConfig& config, const FitOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const int threads = options.threads > 0 ? options.threads : config.threads;
  const ForwardModel model(config, threads > 0 ? threads : default_threads(), options.log);
  for (std::size_t k = 0; k < model.curves(); ++k) {
    const PreparedCurve& c = model.curve(k);
    log("curve " + c.spec.file + ": " + std::to_string(c.axis.size()) + " points, noise " + fmt(c.sigma_N) + " N" +
        (c.sigma_estimated ? " (estimated)" : " (given)"));
  }
  Objective objective(model, threads, options.stop, options.cache_folder);
  if (objective.cache()) log("evaluation cache: " + objective.cache()->folder());
  objective.on_batch(progress_line(options, evaluation_budget(config), start_time));
  Eigen::VectorXd u = config.parameters.initial_scaled();
  check_ensemble_start(objective, objective.evaluate(u));
  log("start: chi-square " + fmt(objective.best().chi_square) +
      (objective.ensemble() ? ", ln det Sigma " + fmt(objective.best().log_det) + " (" + std::to_string(model.members()) +
                                  " members, " + std::to_string(objective.runs_per_evaluation()) + " runs per evaluation)"
                            : ""));

  FitResult out;
  out.config = config.path;
  std::string method, termination;
  bool interrupted = false, exhausted = false;
  double step = 0.01;
  GridRecord grid;  // the last grid stage's evaluations
  for (const StageSpec& stage : config.pipeline) {
    if (objective.stop_requested()) {
      interrupted = true;
      break;
    }
    out.stages.push_back({stage.method == "multistart" ? "multistart (" + stage.local + ")" : stage.method, objective.evaluations()});
    StageResult r;
    if (stage.method == "grid") {
      grid = {objective.evaluations(), 0, stage.max_evaluations, stage.points_per_axis};
      r = run_grid_stage(objective, stage);
      grid.count = r.evaluations;
    } else if (stage.method == "multistart") {
      MultistartResult m = run_multistart_stage(objective, stage, config.residual, u);
      r = m.stage;
      out.minima = physical_minima(config.parameters, m.minima);
      if (stage.local == "ceres") step = stage.relative_step;
    } else {
      r = run_local_stage(objective, stage, config.residual, u);
      if (stage.method == "ceres") step = stage.relative_step;
    }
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
  out.reported_evaluation = objective.best_index();

  FitStatistics& s = out.statistics;
  s.n_data = static_cast<long>(objective.data_count());
  s.n_variables = static_cast<long>(config.parameters.size());
  s.chi_square = best.chi_square;
  const double n = static_cast<double>(s.n_data), p = static_cast<double>(s.n_variables);
  s.reduced_chi_square = s.n_data > s.n_variables ? s.chi_square / (n - p) : kUnknown;

  if (config.covariance_step > 0.0) step = config.covariance_step;
  std::optional<CovarianceResult> cov;
  if (config.covariance && !interrupted) {
    out.stages.push_back({"covariance", objective.evaluations()});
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
      if (config.scale_covariance && std::isfinite(s.reduced_chi_square)) {
        s.covariance_scaled = true;
        s.covariance_scale = s.reduced_chi_square;
        cov->scaled *= s.covariance_scale;
      }
    }
  }
  fill_parameters(out, config.parameters, u, cov ? &*cov : nullptr);
  if (objective.ensemble()) {
    out.ensemble = ensemble_result(objective, best);
    if (cov) fill_member_count(out, objective, u, step, config);
  }
  if (cov && config.profile_intervals && !objective.stop_requested()) {
    s.intervals = "profile";
    out.stages.push_back({"profile", objective.evaluations()});
    ProfileSpec spec;
    spec.threshold = 3.84 * (s.covariance_scaled ? s.covariance_scale : 1.0);
    spec.relative_step = step;
    const std::vector<ProfileInterval> profiles =
        profile_intervals(objective, config.residual, u, scaled_errors(*cov), spec);
    fill_profiles(out, config.parameters, profiles);
    if (!profiles.empty() && profiles.front().lowest_cost < best.cost - 1e-9 * std::abs(best.cost)) {
      out.warnings.push_back("the profile runs found a lower chi-square (" + fmt(objective.best().chi_square) +
                             ") than the fit's optimum: the fit had not converged, and its values are not the best point");
    }
    interrupted = interrupted || objective.stop_requested();
  }

  if (config.grid_intervals && grid.count > 0) {
    s.intervals = "grid";
    const double threshold = 3.84 * (s.covariance_scaled ? s.covariance_scale : 1.0);
    fill_profiles(out, config.parameters, grid_profile_intervals(objective, grid, best, threshold));
    if (grid.count < grid.size)
      out.warnings.push_back("the grid stage was interrupted: its profile intervals cover only the nodes it ran");
  }

  s.method = method;
  s.residual = config.residual.kind == ResidualKind::Features ? "features" : "pointwise";
  if (config.residual.loss != "none") s.residual += " (" + config.residual.loss + " loss)";
  s.aic = n * std::log(s.chi_square / n) + 2.0 * p;
  s.bic = n * std::log(s.chi_square / n) + std::log(n) * p;
  s.termination = interrupted ? "interrupted: best point so far (" + termination + ")" : termination;
  s.complete = !interrupted && !exhausted;
  assess_goodness_of_fit(s, model);

  // The curves at the best point (not counted as fit evaluations); skipped
  // after a stop request, which must end the run promptly.
  const Eigen::VectorXd theta = config.parameters.physical(u);
  if (interrupted) out.warnings.push_back("interrupted: the fitted curves were not simulated again for the report");
  for (std::size_t k = 0; k < model.curves(); ++k) out.best_scenes.push_back(best_scene(model, k, theta));
  for (std::size_t k = 0; k < model.curves() && !interrupted; ++k) {
    try {
      const ModelCurve m = objective.simulate(k, theta, model.members() > 0 ? 0 : -1);
      out.curves.push_back(model.comparison(k, m));
      if (const std::string w = axis_range_warning(model.curve(k), m); !w.empty()) out.warnings.push_back(w);
      if (const std::string w = unrelaxed_warning(model.curve(k), m); !w.empty()) out.warnings.push_back(w);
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
    out.history_cost.push_back(e.cost);
  }
  if (objective.ensemble()) {
    use_ensemble_features(out);
    for (const std::string& w : out.ensemble.unstable) out.warnings.push_back("ensemble member " + w);
  }
  s.n_evaluations = objective.evaluations();
  s.n_forward_runs = objective.evaluations() * objective.runs_per_evaluation();
  s.n_cached_runs = objective.run_counts().cached;
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();

  add_warnings(out, objective);
  if (!s.complete) out.warnings.push_back(interrupted ? "the fit was interrupted: this is the best point so far"
                                                      : "the last stage ran out of budget before converging");
  return out;
}

}  // namespace sootfit::fit
