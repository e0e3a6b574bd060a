// sootfit study fidelity SCENE [--set k=v ...] -o DIR: error of the force
// curve against run time, one fidelity knob at a time.
// sootfit study pipelines FIT_CONFIG --truth k=v ... --noise SIGMA [--seeds K]
// -o DIR: synthetic recovery of the fit with each optimiser pipeline.
// sootfit study quasi_static [SCENE ...] [-o DIR]: checks b and c of the
// quasi-static protocol (dynamics against the quasi-static limit, and the
// quasi-static curve at half its step and tolerance).
#include <filesystem>
#include <iostream>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/fit/quasi_static_study.hpp"
#include "sootfit/fit/study.hpp"

namespace sootfit::cli {

namespace {

struct FidelityArgs {
  std::string scene;
  std::vector<std::string> sets;
  std::string out_dir;
  fit::FidelityOptions options;
  bool quiet = false;
};

struct PipelineArgs {
  std::string config;
  std::vector<std::string> truth;
  double noise_N = 0.0;
  int seeds = 3;
  fit::PipelineBudgets budgets;
  std::string out_dir;
  int threads = 0;
  bool quiet = false;
  bool no_cache = false;
};

struct QuasiStaticArgs {
  fit::QuasiStaticStudyOptions options;
  std::string out_dir = "data/scenes/study_quasi_static";
  bool quiet = false;
};

void log_line(const std::string& line) { std::cerr << "study: " << line << "\n"; }

int run_fidelity(FidelityArgs& a) {
  for (const std::string& s : a.sets) a.options.overrides.push_back(io::SceneOverride::parse(s));
  if (!(a.options.tolerance > 0)) throw InputError("command line", "--tolerance", "expected a fraction > 0");
  const std::string dir = a.out_dir.empty()
                              ? (std::filesystem::path("out") / ("study_" + std::filesystem::path(a.scene).stem().string())).string()
                              : a.out_dir;
  const FolderLock lock = lock_output_folder(dir);
  a.options.stop = &stop_requested();
  if (!a.quiet) {
    a.options.log = log_line;
    a.options.progress = [](std::uint64_t step, std::uint64_t total, double t, double wall) {
      print_progress("study", step, total, t, wall);
    };
  }
  const fit::FidelityStudy study = fit::run_fidelity_study(a.scene, a.options);
  fit::write_fidelity_report(dir, study);
  std::cout << fit::fidelity_markdown(study) << "\nreport: " << (std::filesystem::path(dir) / "study.md").string() << "\n";
  return study.complete ? 0 : 130;
}

int run_pipelines(const PipelineArgs& a) {
  const fit::FitConfig config = fit::read_fit_config(a.config);
  if (a.seeds < 1) throw InputError("command line", "--seeds", "expected at least 1 seed");
  if (!(a.noise_N >= 0)) throw InputError("command line", "--noise", "expected a noise level >= 0 N");
  fit::RecoveryOptions options;
  options.truth = parse_truth(a.truth);
  options.noise_N = a.noise_N;
  options.seeds = a.seeds;
  options.threads = a.threads;
  const std::string dir = a.out_dir.empty() ? (std::filesystem::path(config.dir) / "study_pipelines").string() : a.out_dir;
  const FolderLock lock = lock_output_folder(dir);
  options.work_dir = (std::filesystem::path(dir) / "recovery_curves").string();
  if (!a.no_cache) options.cache_folder = (std::filesystem::path(dir) / "cache").string();
  options.stop = &stop_requested();
  if (!a.quiet) options.log = log_line;
  const fit::PipelineStudy study = fit::run_pipeline_study(config, fit::default_pipelines(config, a.budgets), options);
  fit::write_pipeline_report(dir, study);
  std::cout << fit::pipelines_markdown(study) << "\nreport: " << (std::filesystem::path(dir) / "pipelines.md").string() << "\n";
  if (!study.complete) return stop_requested().load() ? 130 : 4;
  return 0;
}

// The command line that makes this study again (its report names it).
std::string quasi_static_command(const QuasiStaticArgs& a, const QuasiStaticArgs& defaults) {
  std::string c = "sootfit study quasi_static";
  for (const std::string& s : a.options.scenes) c += " " + s;
  if (a.out_dir != defaults.out_dir) c += " -o " + a.out_dir;
  if (a.options.speeds_m_s != defaults.options.speeds_m_s) {
    c += " --speeds";
    for (std::size_t k = 0; k < a.options.speeds_m_s.size(); ++k) c += (k ? "," : " ") + number_text(a.options.speeds_m_s[k]);
  }
  if (a.options.settle_s != defaults.options.settle_s) c += " --settle-s " + number_text(a.options.settle_s);
  return c;
}

int run_quasi_static(QuasiStaticArgs& a) {
  a.options.command = quasi_static_command(a, QuasiStaticArgs{});
  if (a.options.scenes.empty()) {
    for (const char* name : {"dimer", "chain3", "aggregate20"})
      a.options.scenes.push_back("data/scenes/study_quasi_static/" + std::string(name) + ".json");
  }
  if (!(a.options.settle_s >= 0)) throw InputError("command line", "--settle-s", "expected a time >= 0 s");
  const FolderLock lock = lock_output_folder(a.out_dir);
  a.options.stop = &stop_requested();
  if (!a.quiet) a.options.log = log_line;
  const fit::QuasiStaticStudy study = fit::run_quasi_static_study(a.options);
  fit::write_quasi_static_study(a.out_dir, study);
  std::cout << fit::quasi_static_study_markdown(study) << "\nreport: " << (std::filesystem::path(a.out_dir) / "study.md").string()
            << "\n";
  return study.complete ? 0 : 130;
}

CLI::App* add_quasi_static(CLI::App* study, QuasiStaticArgs& a) {
  CLI::App* sub = study->add_subcommand("quasi_static", "Validation of the quasi-static protocol: dynamics against it (check b), and its convergence (check c)");
  sub->add_option("scenes", a.options.scenes,
                  "Quasi-static scene files (default: dimer, chain3 and aggregate20 of data/scenes/study_quasi_static/)");
  sub->add_option("-o,--out", a.out_dir, "Folder of study.csv and study.md (default: data/scenes/study_quasi_static)");
  sub->add_option("--speeds", a.options.speeds_m_s, "Tip speeds of the dynamic runs, m/s")->delimiter(',');
  sub->add_option("--settle-s", a.options.settle_s, "Settling time of the dynamic transients after a snap, s");
  sub->add_flag("-q,--quiet", a.quiet, "No progress lines on stderr");
  return sub;
}

CLI::App* add_fidelity(CLI::App* study, FidelityArgs& a) {
  CLI::App* sub = study->add_subcommand("fidelity", "Error of the apparent-force curve against run time, one fidelity knob at a time");
  sub->add_option("scene", a.scene, "Scene file (with a tip and a protocol)")->required();
  sub->add_option("--set", a.sets, "Override a scene value first: dotted.key=value (repeatable), e.g. to shorten it");
  sub->add_option("-o,--out", a.out_dir, "Folder of study.csv, study.md and study.png (default: out/study_<scene name>)");
  sub->add_option("--dt-fractions", a.options.dt_fractions, "Time steps as fractions of the stability limit")->delimiter(',');
  sub->add_flag("!--no-scene-dt", a.options.include_scene_dt, "Do not add the scene's own time step to the dt sweep");
  sub->add_option("--speed-factors", a.options.speed_factors, "Tip speeds as factors of the scene's")->delimiter(',');
  sub->add_option("--cutoffs", a.options.cutoff_multiples, "Cut-off gaps in units of the particle radius")->delimiter(',');
  sub->add_option("--filter-steps", a.options.filter_every_steps, "cantilever.filter_every_steps values")->delimiter(',');
  sub->add_option("--step-factors", a.options.step_factors, "Quasi-static: factors on protocol.step_m (and max_step_m)")->delimiter(',');
  sub->add_option("--force-tolerance-factors", a.options.force_tolerance_factors,
                  "Quasi-static: factors on protocol.force_tolerance_N")->delimiter(',');
  sub->add_option("--min-step-factors", a.options.min_step_factors, "Quasi-static: factors on protocol.min_step_m")->delimiter(',');
  sub->add_option("--tolerance", a.options.tolerance, "Recommendation: max error below this fraction of the peak force");
  sub->add_option("--timing-tolerance", a.options.timing_tolerance, "Recommendation: CPU times within this fraction count as equal");
  sub->add_flag("-q,--quiet", a.quiet, "No progress lines on stderr");
  return sub;
}

CLI::App* add_pipelines(CLI::App* study, PipelineArgs& a) {
  CLI::App* sub = study->add_subcommand("pipelines", "Synthetic recovery of a fit with each optimiser pipeline");
  sub->add_option("config", a.config, "Fit configuration")->required();
  sub->add_option("--truth", a.truth, "True value of a fitted parameter: name=value (repeatable; default: the scene's)");
  sub->add_option("--noise", a.noise_N, "Standard deviation of the Gaussian noise, N");
  sub->add_option("--seeds", a.seeds, "Noise seeds (fits) per pipeline");
  sub->add_option("--global-evals", a.budgets.global_evaluations, "Budget of a global (GN_*) stage, forward runs");
  sub->add_option("--local-evals", a.budgets.local_evaluations, "Budget of a local NLopt (LN_*) stage, forward runs");
  sub->add_option("--ceres-iterations", a.budgets.ceres_iterations, "Iterations of a ceres stage");
  sub->add_option("--ceres-evals", a.budgets.ceres_evaluations, "Budget of a ceres stage, forward runs");
  sub->add_option("--relative-step", a.budgets.relative_step, "ceres difference step (default: the configuration's, else 0.01)");
  sub->add_option("-o,--out", a.out_dir, "Folder of pipelines.csv, .md and .png (default: <config folder>/study_pipelines)");
  thread_count(sub->add_option("-j,--threads", a.threads, "Parallel forward runs, 0 to 1024 (0: all cores)"));
  sub->add_flag("--no-cache", a.no_cache,
                "Do not read or write the evaluation caches (FOLDER/cache/<pipeline>/seed<N>: a study run again resumes)");
  sub->add_flag("-q,--quiet", a.quiet, "No progress lines on stderr");
  return sub;
}

}  // namespace

Command add_study(CLI::App& app) {
  auto fidelity = std::make_shared<FidelityArgs>();
  auto pipelines = std::make_shared<PipelineArgs>();
  auto quasi_static = std::make_shared<QuasiStaticArgs>();
  CLI::App* study = app.add_subcommand("study", "Error against run time: fidelity knobs of a scene, or optimiser pipelines of a fit; validation of the quasi-static protocol");
  study->require_subcommand(1);
  CLI::App* f = add_fidelity(study, *fidelity);
  CLI::App* p = add_pipelines(study, *pipelines);
  CLI::App* q = add_quasi_static(study, *quasi_static);
  return [study, f, p, q, fidelity, pipelines, quasi_static]() {
    if (!study->parsed()) return -1;
    if (q->parsed()) return run_quasi_static(*quasi_static);
    return f->parsed() ? run_fidelity(*fidelity) : p->parsed() ? run_pipelines(*pipelines) : -1;
  };
}

}  // namespace sootfit::cli
