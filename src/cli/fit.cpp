// sootfit fit FIT_CONFIG: fits scene parameters to measured curves and
// writes the report into the fit's folder.
#include <filesystem>
#include <iostream>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "sootfit/fit/fit_check.hpp"
#include "sootfit/fit/fitter.hpp"
#include "sootfit/fit/goodness_of_fit.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::cli {

namespace {

struct FitCommandOptions {
  std::string config;
  std::string out_dir;
  int threads = 0;
  bool quiet = false;
  bool check = false;
  bool no_cache = false;
  std::optional<double> spring_constant_N_m, sensitivity_m_V;  // for every instrument curve
};

// --check: one forward run per curve, the projected cost and the warnings; no report.
int run_fit_check(const fit::FitConfig& config, const FitCommandOptions& o) {
  const fit::FitCheck check = fit::check_fit(config, o.threads);
  std::cout << "fit --check " << config.path << ": " << config.curves.size() << " curves, "
            << config.parameters.size() << " parameters\n";
  for (const fit::CurveCheck& c : check.curves) {
    std::cout << "  " << c.file << ": one forward run " << limits::describe_seconds(c.wall_seconds) << " (" << c.steps
              << " steps), " << 100.0 * c.outside_fraction << " % of the measured points beyond the model's axis, "
              << c.breaks_before_tip << " necks broken before the tip arrives\n";
  }
  if (!check.curves.empty() && config.ensemble.enabled)
    std::cout << "  ensemble: " << check.runs_per_evaluation
              << " forward runs per evaluation (every member; the run above is the first member's)\n";
  std::cout << "  budget: at most " << check.budget_runs
            << (config.ensemble.enabled ? " evaluations" : " forward runs") << " (every stage's and the covariance's) on "
            << check.threads << " threads: at most about " << limits::describe_seconds(check.projected_seconds) << "\n";
  for (const std::string& w : check.warnings) std::cerr << "warning: " << w << "\n";
  std::cout << (check.warnings.empty() ? "  no warnings\n" : "  " + std::to_string(check.warnings.size()) + " warnings (stderr)\n");
  return 0;
}


// --spring-constant / --sensitivity: replace the file's (and the configuration's) value on every instrument curve.
void apply_calibration_options(const FitCommandOptions& o, fit::FitConfig& config) {
  check_calibration_option("--spring-constant", o.spring_constant_N_m);
  check_calibration_option("--sensitivity", o.sensitivity_m_V);
  for (fit::CurveSpec& c : config.curves) {
    if (!c.instrument || (!o.spring_constant_N_m && !o.sensitivity_m_V)) continue;
    if (o.spring_constant_N_m) c.spring_constant_N_m = o.spring_constant_N_m;
    if (o.sensitivity_m_V) c.sensitivity_m_V = o.sensitivity_m_V;
    c.calibration_source = "command line";
  }
}

int run_fit_command(const FitCommandOptions& o) {
  fit::FitConfig config = fit::read_fit_config(o.config);
  apply_calibration_options(o, config);
  if (o.check) return run_fit_check(config, o);
  const std::string dir = o.out_dir.empty() ? config.dir : o.out_dir;
  const FolderLock lock = lock_output_folder(dir);
  fit::FitOptions options;
  options.threads = o.threads;
  options.stop = &stop_requested();
  if (!o.no_cache) options.cache_folder = (std::filesystem::path(dir) / "cache").string();
  if (!o.quiet) options.log = [](const std::string& line) { std::cerr << "fit: " << line << "\n"; };
  const fit::FitResult result = fit::run_fit(config, options);
  const fit::ReportPaths paths = fit::write_fit_report(dir, result);

  const fit::FitStatistics& s = result.statistics;
  std::cout << "fit: " << s.method << ", " << s.n_evaluations << " forward runs, chi-square " << s.chi_square
            << " (reduced " << s.reduced_chi_square << ", goodness-of-fit p " << fit::p_value_text(s.goodness_of_fit_p)
            << "), " << s.wall_seconds << " s\n";
  if (s.goodness_of_fit_p < fit::kGoodnessOfFitWarningP) {
    std::cout << "fit: WARNING: the model does not describe the data to within the noise (p < "
              << fit::kGoodnessOfFitWarningP << "); see the report's warnings\n";
  }
  for (const fit::ParameterResult& p : result.parameters) {
    std::cout << "  " << p.name << " = ";
    if (p.identifiable) {
      std::cout << p.value;
      if (p.stderr_ == p.stderr_) std::cout << " +- " << p.stderr_;
    } else {
      std::cout << "n/a (not identifiable from these data; last value " << p.value << ")";
    }
    std::cout << (p.unit.empty() ? "" : " " + p.unit) << "\n";
  }
  std::cout << "report: " << paths.markdown << "\n";
  if (!s.complete) {
    std::cerr << "fit: incomplete (" << s.termination << "); the report holds the best point so far\n";
    return stop_requested().load() ? 130 : 4;
  }
  return 0;
}

}  // namespace

Command add_fit(CLI::App& app) {
  auto o = std::make_shared<FitCommandOptions>();
  CLI::App* sub = app.add_subcommand("fit", "Fit scene parameters to measured force curves (Ceres and NLopt)");
  sub->add_option("config", o->config, "Fit configuration (fits/<name>/fit.json; format in fits/README.md)")->required();
  sub->add_option("-o,--out", o->out_dir, "Report folder (default: the configuration's folder)");
  thread_count(sub->add_option("-j,--threads", o->threads, "Parallel forward runs, 0 to 1024 (default: the configuration's, else all cores)"));
  sub->add_flag("-q,--quiet", o->quiet, "No progress lines on stderr");
  sub->add_flag("--check", o->check,
                "Read everything, run one forward run per curve, print the cost, the projected time of the whole fit "
                "and warnings (axis range, necks breaking before the tip arrives, E_crit bounds); no report");
  sub->add_flag("--no-cache", o->no_cache,
                "Do not read or write the evaluation cache (FOLDER/cache: every finished forward run, so that a fit "
                "run again after an interruption or a kill resumes where it stopped)");
  sub->add_option("--spring-constant", o->spring_constant_N_m, "Spring constant of every instrument curve, N/m (instead of the file's)");
  sub->add_option("--sensitivity", o->sensitivity_m_V, "Sensitivity of every instrument curve, m/V (instead of the file's)");
  sub->footer(
      "Writes report.md, report.json, report.h5, fit.png and convergence.png. Exit codes: 0 converged,\n"
      "2 bad input, 3 unstable simulation, 4 budget ran out before converging, 130 interrupted\n"
      "(the report then holds the best point so far, marked incomplete).");
  return [sub, o]() { return sub->parsed() ? run_fit_command(*o) : -1; };
}

}  // namespace sootfit::cli
