// sootfit recover FIT_CONFIG --truth k=v --noise SIGMA --seeds K: synthetic
// recovery of the configured fit.
#include <filesystem>
#include <iostream>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/fit/recovery.hpp"

namespace sootfit::cli {

namespace {

struct RecoverOptions {
  std::string config;
  std::vector<std::string> truth;
  double noise_N = 0.0;
  int seeds = 10;
  double finer_dt = 1.0;
  std::string out_dir;
  int threads = 0;
  bool quiet = false;
  bool no_cache = false;
};

int run_recover(const RecoverOptions& o) {
  const fit::FitConfig config = fit::read_fit_config(o.config);
  fit::RecoveryOptions options;
  options.truth = parse_truth(o.truth);
  if (o.seeds < 1) throw InputError("command line", "--seeds", "expected at least 1 seed");
  if (!(o.noise_N >= 0)) throw InputError("command line", "--noise", "expected a noise level >= 0 N");
  if (!(o.finer_dt >= 1.0)) throw InputError("command line", "--finer-dt", "expected a factor >= 1");
  options.noise_N = o.noise_N;
  options.seeds = o.seeds;
  options.finer_dt_factor = o.finer_dt;
  options.threads = o.threads;
  const std::string dir = o.out_dir.empty() ? config.dir : o.out_dir;
  const FolderLock lock = lock_output_folder(dir);
  options.work_dir = (std::filesystem::path(dir) / "recovery_curves").string();
  if (!o.no_cache) options.cache_folder = (std::filesystem::path(dir) / "cache").string();
  options.stop = &stop_requested();
  if (!o.quiet) options.log = [](const std::string& line) { std::cerr << "recover: " << line << "\n"; };
  const fit::RecoveryResult result = fit::run_recovery(config, options);
  fit::write_recovery_report(dir, result);
  std::cout << fit::recovery_markdown(result) << "\nreport: " << (std::filesystem::path(dir) / "recovery.md").string() << "\n";
  if (!result.complete) return stop_requested().load() ? 130 : 4;
  return 0;
}

}  // namespace

Command add_recover(CLI::App& app) {
  auto o = std::make_shared<RecoverOptions>();
  CLI::App* sub = app.add_subcommand("recover", "Synthetic recovery: simulate at a truth, add noise, fit, over many seeds");
  sub->add_option("config", o->config, "Fit configuration")->required();
  sub->add_option("--truth", o->truth, "True value of a fitted parameter: name=value (repeatable; default: the scene's)");
  sub->add_option("--noise", o->noise_N, "Standard deviation of the Gaussian noise, N (0: noiseless)");
  sub->add_option("--seeds", o->seeds, "Number of noise seeds (fits)");
  sub->add_option("--finer-dt", o->finer_dt, "Model mismatch: make the data with dt divided by this factor");
  sub->add_option("-o,--out", o->out_dir, "Folder of recovery.md and recovery.json (default: the configuration's)");
  thread_count(sub->add_option("-j,--threads", o->threads, "Parallel forward runs, 0 to 1024 (0: all cores)"));
  sub->add_flag("--no-cache", o->no_cache,
                "Do not read or write the evaluation caches (FOLDER/cache/seed<N>: a recovery run again resumes)");
  sub->add_flag("-q,--quiet", o->quiet, "No progress lines on stderr");
  return [sub, o]() { return sub->parsed() ? run_recover(*o) : -1; };
}

}  // namespace sootfit::cli
