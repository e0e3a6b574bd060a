// NLopt stage: derivative-free local and global searches on the same
// objective (sum of the robust loss of the scaled residuals).
#include <nlopt.hpp>

#include <chrono>
#include <exception>
#include <map>

#include "sootfit/dem/random.hpp"
#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

nlopt::algorithm algorithm_of(const std::string& name) {
  static const std::map<std::string, nlopt::algorithm> table = {
      {"LN_BOBYQA", nlopt::LN_BOBYQA},     {"LN_SBPLX", nlopt::LN_SBPLX},   {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD},
      {"LN_COBYLA", nlopt::LN_COBYLA},     {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"GN_CRS2_LM", nlopt::GN_CRS2_LM},
      {"GN_ISRES", nlopt::GN_ISRES},       {"G_MLSL_LDS", nlopt::G_MLSL_LDS}};
  return table.at(name);
}

bool is_global(const std::string& name) { return name.rfind("G", 0) == 0; }

// One optimiser run. With `local` set, evaluations are collected there (a
// multistart thread) instead of being recorded in the objective directly.
struct Run {
  Objective& objective;
  const ResidualSpec& residual;
  std::vector<Evaluation>* local = nullptr;
  long evaluations = 0;
  bool interrupted = false;
  // An exception from the objective (a refused scene value: InputError).
  // NLopt turns any exception into its own "nlopt failure", so it is kept
  // here, NLopt is stopped, and it is thrown again once NLopt has returned.
  std::exception_ptr error = nullptr;
};

double nlopt_function(unsigned n, const double* x, double* /*grad*/, void* data) {
  Run& run = *static_cast<Run*>(data);
  if (run.objective.stop_requested()) {
    run.interrupted = true;
    throw nlopt::forced_stop();
  }
  const Eigen::VectorXd u = Eigen::Map<const Eigen::VectorXd>(x, n);
  Evaluation e;
  try {
    if (run.local) {
      e = run.objective.compute(u);
      run.local->push_back(e);
    } else {
      e = run.objective.evaluate(u);
    }
  } catch (...) {
    run.error = std::current_exception();
    throw nlopt::forced_stop();
  }
  ++run.evaluations;
  return e.cost;
}

std::string describe(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "converged";
    case nlopt::STOPVAL_REACHED: return "objective reached the stop value";
    case nlopt::FTOL_REACHED: return "converged: relative change of the objective below tolerance";
    case nlopt::XTOL_REACHED: return "converged: relative change of the parameters below tolerance";
    case nlopt::MAXEVAL_REACHED: return "evaluation budget reached";
    case nlopt::MAXTIME_REACHED: return "time budget reached";
    case nlopt::FORCED_STOP: return "interrupted";
    default: return "stopped (NLopt code " + std::to_string(static_cast<int>(r)) + ")";
  }
}

nlopt::opt make_optimizer(const StageSpec& stage, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  const auto n = static_cast<unsigned>(lo.size());
  nlopt::opt opt(algorithm_of(stage.method), n);
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + n));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + n));
  opt.set_maxeval(static_cast<int>(stage.max_evaluations));
  if (stage.max_seconds > 0) opt.set_maxtime(stage.max_seconds);
  opt.set_ftol_rel(stage.tolerance);
  opt.set_xtol_rel(stage.tolerance);
  if (!is_global(stage.method)) opt.set_initial_step(std::vector<double>(n, 0.1));
  if (stage.method == "G_MLSL_LDS") {
    nlopt::opt local(nlopt::LN_BOBYQA, n);
    local.set_ftol_rel(stage.tolerance);
    local.set_xtol_rel(stage.tolerance);
    opt.set_local_optimizer(local);
  }
  return opt;
}

// Runs one optimiser from `start`; returns its NLopt result.
nlopt::result optimise(const StageSpec& stage, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                       const Eigen::VectorXd& start, Run& run) {
  nlopt::opt opt = make_optimizer(stage, lo, hi);
  std::vector<double> x(start.data(), start.data() + start.size());
  double f = 0.0;
  opt.set_min_objective(nlopt_function, &run);
  nlopt::result result = nlopt::FORCED_STOP;
  try {
    result = opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    result = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    result = nlopt::ROUNDOFF_LIMITED;
  }
  if (run.error) std::rethrow_exception(run.error);
  return result;
}

}  // namespace

StageResult run_nlopt_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start) {
  StageResult result;
  result.method = stage.method;
  const long before = objective.evaluations();
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd lo = params.lower_scaled(), hi = params.upper_scaled();
  if (is_global(stage.method)) nlopt::srand(stage.seed);

  nlopt::result outcome;
  bool interrupted = false;
  if (stage.starts <= 1 || is_global(stage.method)) {
    Run run{objective, residual};
    outcome = optimise(stage, lo, hi, start.cwiseMax(lo).cwiseMin(hi), run);
    interrupted = run.interrupted;
  } else {
    // Multistart: the configured start and seeded uniform points, one
    // optimiser per thread; evaluations are recorded in start order.
    std::vector<Eigen::VectorXd> starts{start.cwiseMax(lo).cwiseMin(hi)};
    Random rng(stage.seed);
    while (static_cast<int>(starts.size()) < stage.starts) {
      Eigen::VectorXd p(lo.size());
      for (Eigen::Index k = 0; k < p.size(); ++k) p[k] = lo[k] + rng.uniform() * (hi[k] - lo[k]);
      starts.push_back(p);
    }
    std::vector<std::vector<Evaluation>> local(starts.size());
    std::vector<nlopt::result> outcomes(starts.size());
    std::vector<char> stopped(starts.size(), 0);
    parallel_for(starts.size(), objective.threads(), [&](std::size_t s) {
      Run run{objective, residual, &local[s]};
      outcomes[s] = optimise(stage, lo, hi, starts[s], run);
      stopped[s] = run.interrupted;
    });
    for (const auto& evaluations : local) {
      for (const Evaluation& e : evaluations) objective.record(e);
    }
    outcome = outcomes.front();
    for (char s : stopped) interrupted = interrupted || s;
  }
  result.best_scaled = objective.best().scaled;
  result.local_best_scaled = objective.best_since(before).scaled;
  result.evaluations = objective.evaluations() - before;
  result.interrupted = interrupted || outcome == nlopt::FORCED_STOP;
  result.termination = describe(result.interrupted ? nlopt::FORCED_STOP : outcome);
  if (stage.starts > 1 && !is_global(stage.method)) result.termination += " (" + std::to_string(stage.starts) + " starts)";
  result.budget_exhausted = outcome == nlopt::MAXEVAL_REACHED || outcome == nlopt::MAXTIME_REACHED;
  return result;
}

}  // namespace sootfit::fit
