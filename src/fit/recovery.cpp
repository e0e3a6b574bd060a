#include "sootfit/fit/recovery.hpp"

#include <cmath>
#include <exception>
#include <optional>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/fit/fitter.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/run_pool.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

namespace {

// The scene document of curve k at the truth, with the time step made finer
// by `factor` (and the step counts that define sampling scaled to match).
CurveSceneDocument truth_document(const FitConfig& config, std::size_t k, const Eigen::VectorXd& truth, double factor) {
  CurveSceneDocument truth_scene = curve_scene_document(config, k, truth);
  nlohmann::json& doc = truth_scene.document;
  if (factor != 1.0) {
    const afm::Scene scene = read_curve_scene(config, truth_scene);
    const double dt = dem::time_step_of(scene.dem);
    const auto scaled = [&](const std::string& key, double fallback) {
      const nlohmann::json* v = io::find_dotted(doc, key);
      const double base = v && v->is_number() ? v->get<double>() : fallback;
      io::set_dotted(doc, key, static_cast<std::int64_t>(std::llround(base * factor)), config.path);
    };
    io::set_dotted(doc, "time.dt_s", dt / factor, config.path);
    if (io::find_dotted(doc, "time.steps")) scaled("time.steps", 0);
    scaled("output.sample_every_steps", 100);
    if (scene.cantilever.mode == afm::CantileverMode::Filter) scaled("cantilever.filter_every_steps", 1);
  }
  return truth_scene;
}

// The synthetic measured curve of curve k: the model on its own samples,
// with noise, written as CSV; returns the path.
std::string write_synthetic(const FitConfig& config, std::size_t k, const CurveSceneDocument& truth_scene, double noise,
                            std::uint64_t seed, const std::string& dir) {
  const afm::Scene scene = read_curve_scene(config, truth_scene);
  afm::Experiment experiment(scene);
  const afm::ExperimentResult run = experiment.run();
  const CurveSpec& spec = config.curves[k];
  const SimulatedAxis sim = simulated_axis(run.curve, spec);
  Random rng(seed * 1000003ULL + k);
  const bool time = spec.axis == AxisMapping::Time;
  const std::string path = (std::filesystem::path(dir) / ("curve" + std::to_string(k) + "_seed" + std::to_string(seed) + ".csv")).string();
  write_file_atomic(path, [&](std::ostream& out) {
    out << (time ? "time_s" : "displacement_m") << ",force_N\n" << std::setprecision(17);
    double last = -INFINITY;
    const bool reverse = !time && sim.axis.size() > 1 && sim.axis.back() < sim.axis.front();
    for (std::size_t n = 0; n < sim.axis.size(); ++n) {
      const std::size_t i = reverse ? sim.axis.size() - 1 - n : n;
      // the measured axis: simulated axis / time scale, or minus the offset
      const double x = time ? sim.axis[i] : sim.axis[i] - spec.offset_m;
      if (!(x > last)) continue;  // a dwell: keep one sample per axis value
      last = x;
      out << x << ',' << sim.force_N[i] + noise * rng.normal() << '\n';
    }
  });
  return path;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? kUnknown : s / static_cast<double>(v.size());
}

}  // namespace

RecoveryResult run_recovery(const FitConfig& config, const RecoveryOptions& options) {
  RecoveryResult out;
  out.config = config.path;
  out.noise_N = options.noise_N;
  out.finer_dt_factor = options.finer_dt_factor;
  const ParameterSet& set = config.parameters;
  Eigen::VectorXd truth(set.size());
  for (std::size_t p = 0; p < set.size(); ++p) {
    const std::string& name = set.parameters[p].name;
    const auto given = options.truth.find(name);
    const nlohmann::json* scene_value = io::find_dotted(config.scene_document, name);
    truth[static_cast<Eigen::Index>(p)] =
        given != options.truth.end() ? given->second
        : scene_value && scene_value->is_number() ? scene_value->get<double>() : set.parameters[p].initial;
    const double t = truth[static_cast<Eigen::Index>(p)];
    if (t < set.parameters[p].lower || t > set.parameters[p].upper) {
      throw InputError("command line", "--truth " + name, "the true value lies outside the fit's bounds");
    }
  }
  for (const auto& [name, value] : options.truth) {
    bool known = false;
    for (const auto& p : set.parameters) known = known || p.name == name;
    if (!known) throw InputError("command line", "--truth " + name, "not a fitted parameter of " + config.path);
  }
  std::filesystem::create_directories(options.work_dir);
  out.parameters.resize(set.size());
  std::vector<std::vector<double>> stderrs(set.size());
  std::vector<std::vector<double>> rel(set.size());
  std::vector<int> covered(set.size(), 0);
  // Each seed's fit is independent: under MPI (a distributor installed) the
  // fits run side by side, their runs spread over the ranks; otherwise one
  // after the other, each on the threads. Results are taken in seed order.
  const std::size_t seeds = static_cast<std::size_t>(options.seeds);
  // A failure or warning names the seed, so that it can be reproduced alone.
  const auto which = [&](int seed) { return "seed " + std::to_string(seed) + " of " + std::to_string(options.seeds); };
  const int side_by_side = installed_distributor() && installed_distributor()->ranks() > 1 ? options.seeds : 1;
  std::vector<std::optional<FitResult>> fits(seeds);
  std::vector<std::exception_ptr> errors(seeds);
  parallel_for(seeds, side_by_side, [&](std::size_t i) {
    if (options.stop && options.stop->load()) return;
    const int seed = static_cast<int>(i) + 1;
    FitConfig c = config;
    // The noise added is known: coverage is judged on the errors it implies,
    // not on errors rescaled by each fit's reduced chi-square.
    c.scale_covariance = false;
    for (std::size_t k = 0; k < c.curves.size(); ++k) {
      const CurveSceneDocument doc = truth_document(config, k, truth, options.finer_dt_factor);
      CurveSpec& spec = c.curves[k];
      spec.file = write_synthetic(config, k, doc, options.noise_N, static_cast<std::uint64_t>(seed), options.work_dir);
      spec.axis_column = spec.force_column = spec.segment = "";
      spec.force_sign = 1.0;
      if (options.noise_N > 0) spec.noise_N = options.noise_N;
    }
    FitOptions fo;
    fo.threads = options.threads;
    fo.stop = options.stop;
    // A cache per seed: a resumed recovery replays each seed's fit, and the
    // wall time per fit stays the cost of one fit (seeds would share runs).
    if (!options.cache_folder.empty())
      fo.cache_folder = (std::filesystem::path(options.cache_folder) / ("seed" + std::to_string(seed))).string();
    try {
      fits[i] = run_fit(c, fo);
    } catch (const InputError& e) {
      errors[i] = std::make_exception_ptr(InputError(e.file(), e.where(), e.problem() + " (recovery " + which(seed) + ")"));
    } catch (const InstabilityError& e) {
      errors[i] = std::make_exception_ptr(InstabilityError(which(seed) + ": " + e.what()));
    }
  });
  for (int seed = 1; seed <= options.seeds; ++seed) {
    const std::size_t i = static_cast<std::size_t>(seed) - 1;
    if (errors[i]) std::rethrow_exception(errors[i]);
    if (!fits[i]) {
      out.complete = false;
      break;
    }
    const FitResult& r = *fits[i];
    if (!r.statistics.complete && !(options.stop && options.stop->load())) {
      out.warnings.push_back(which(seed) + ": the fit ran out of budget before converging (" + r.statistics.termination +
                             "); its values count as they are");
    }
    out.seeds = seed;
    out.evaluations.push_back(r.statistics.n_evaluations);
    out.wall_seconds.push_back(r.statistics.wall_seconds);
    if (!r.statistics.complete) out.complete = false;
    for (std::size_t p = 0; p < set.size(); ++p) {
      const ParameterResult& pr = r.parameters[p];
      const double t = truth[static_cast<Eigen::Index>(p)];
      ParameterRecovery& rec = out.parameters[p];
      rec.fitted.push_back(pr.value);
      rel[p].push_back(std::abs(pr.value - t) / std::abs(t));
      if (!pr.identifiable) ++rec.not_identifiable;
      if (std::isfinite(pr.stderr_)) stderrs[p].push_back(pr.stderr_);
      if (pr.ci95_lower <= t && t <= pr.ci95_upper) ++covered[p];
    }
    if (options.log) {
      std::ostringstream line;
      line << "seed " << seed << ": " << r.statistics.n_evaluations << " forward runs, " << r.statistics.wall_seconds << " s;";
      for (const ParameterResult& pr : r.parameters) line << " " << pr.name << " = " << pr.value;
      options.log(line.str());
    }
  }
  for (std::size_t p = 0; p < set.size(); ++p) {
    ParameterRecovery& rec = out.parameters[p];
    rec.name = set.parameters[p].name;
    rec.truth = truth[static_cast<Eigen::Index>(p)];
    rec.mean_fitted = mean(rec.fitted);
    rec.bias = rec.mean_fitted - rec.truth;
    rec.relative_error = mean(rel[p]);
    rec.mean_stderr = mean(stderrs[p]);
    rec.coverage = out.seeds > 0 ? static_cast<double>(covered[p]) / out.seeds : kUnknown;
    if (rec.not_identifiable > 0) {
      out.warnings.push_back(rec.name + " is not recoverable from these data: the fit found it not identifiable in " +
                             std::to_string(rec.not_identifiable) + " of " + std::to_string(out.seeds) + " seeds");
    }
  }
  if (options.noise_N == 0.0) out.warnings.push_back("noiseless data: coverage is not meaningful, look at the relative error");
  return out;
}

nlohmann::json recovery_json(const RecoveryResult& r) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["config"] = r.config;
  j["noise_N"] = r.noise_N;
  j["finer_dt_factor"] = r.finer_dt_factor;
  j["seeds"] = r.seeds;
  j["complete"] = r.complete;
  for (const ParameterRecovery& p : r.parameters) {
    const bool recoverable = p.not_identifiable == 0;
    j["parameters"][p.name] = {{"truth", num(p.truth)},
                               {"mean_fitted", recoverable ? num(p.mean_fitted) : nullptr},
                               {"bias", recoverable ? num(p.bias) : nullptr},
                               {"relative_error", recoverable ? num(p.relative_error) : nullptr},
                               {"mean_stderr", num(p.mean_stderr)},
                               {"coverage", recoverable ? num(p.coverage) : nullptr},
                               {"recoverable", recoverable},
                               {"not_identifiable_seeds", p.not_identifiable},
                               {"fitted", p.fitted}};
  }
  j["evaluations_per_fit"] = r.evaluations;
  j["wall_seconds_per_fit"] = r.wall_seconds;
  j["mean_evaluations_per_fit"] = num(mean(std::vector<double>(r.evaluations.begin(), r.evaluations.end())));
  j["mean_wall_seconds_per_fit"] = num(mean(r.wall_seconds));
  j["warnings"] = r.warnings;
  return j;
}

std::string recovery_markdown(const RecoveryResult& r) {
  std::ostringstream o;
  o << std::setprecision(5);
  o << "# Synthetic recovery\n\nConfiguration: `" << r.config << "`. Noise sigma " << r.noise_N << " N, " << r.seeds
    << " noise seeds" << (r.finer_dt_factor != 1.0 ? ", data made with dt / " + std::to_string(r.finer_dt_factor) + " (model mismatch)" : "")
    << (r.complete ? "" : ". **INCOMPLETE: interrupted or out of budget**") << ".\n\n";
  o << "| parameter | truth | mean fitted | bias | relative error | mean stderr | coverage (95 %) |\n|---|---|---|---|---|---|---|\n";
  for (const ParameterRecovery& p : r.parameters) {
    o << "| `" << p.name << "` | " << p.truth << " | ";
    if (p.not_identifiable > 0) {
      o << "not recoverable from these data (not identifiable in " << p.not_identifiable << " of " << r.seeds
        << " seeds) | | | | |\n";
      continue;
    }
    o << p.mean_fitted << " | " << p.bias << " | " << 100.0 * p.relative_error << " % | " << p.mean_stderr << " | "
      << p.coverage << " |\n";
  }
  const double evals = mean(std::vector<double>(r.evaluations.begin(), r.evaluations.end()));
  o << "\nCost per fit: " << evals << " forward-model evaluations, " << mean(r.wall_seconds) << " s wall time (mean over seeds).\n";
  o << "\n## Warnings\n\n";
  if (r.warnings.empty()) o << "None.\n";
  for (const std::string& w : r.warnings) o << "- " << w << "\n";
  return o.str();
}

void write_recovery_report(const std::string& dir, const RecoveryResult& r) {
  // One set: both files under temporary names first, then renamed (the Markdown last).
  const std::string json_path = (std::filesystem::path(dir) / "recovery.json").string();
  const std::string md_path = (std::filesystem::path(dir) / "recovery.md").string();
  PendingFiles set;
  set.add(write_temporary(json_path, [&](std::ostream& out) { out << recovery_json(r).dump(2) << "\n"; }), json_path);
  set.add(write_temporary(md_path, [&](std::ostream& out) { out << recovery_markdown(r); }), md_path);
  set.commit();
}

}  // namespace sootfit::fit
