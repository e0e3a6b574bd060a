#include "sootfit/fit/fit_check.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "sootfit/core/number_text.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/run_pool.hpp"

namespace sootfit::fit {

namespace {

// Necks broken before the tip force first exceeds kTipArrivalFraction of its peak.
int breaks_before_tip(const afm::ExperimentResult& run) {
  double peak = 0.0;
  for (const afm::CurveSample& s : run.curve) peak = std::max(peak, std::abs(s.force_tip_N));
  double arrival = run.curve.empty() ? 0.0 : run.curve.back().time_s;
  for (const afm::CurveSample& s : run.curve) {
    if (std::abs(s.force_tip_N) > kTipArrivalFraction * peak) {
      arrival = s.time_s;
      break;
    }
  }
  return static_cast<int>(std::count_if(run.breaks.begin(), run.breaks.end(),
                                        [&](const dem::NeckBreak& b) { return b.time_s < arrival; }));
}

// How many forward runs of one stage go at once: a Ceres step's central
// differences (2 per parameter), one point of a derivative-free search, times
// the curves.
long stage_width(const StageSpec& stage, std::size_t parameters, std::size_t curves) {
  const bool ceres = stage.method == "ceres" || (stage.method == "multistart" && stage.local == "ceres");
  const long points = ceres ? 2 * static_cast<long>(parameters)
                    : stage.method == "grid" ? stage.points_per_axis
                                             : std::max(1, stage.method == "multistart" ? 1 : stage.starts);
  return points * static_cast<long>(curves);
}

}  // namespace

FitCheck check_fit(const FitConfig& config, int threads) {
  FitCheck out;
  const int t = threads > 0 ? threads : config.threads > 0 ? config.threads : default_threads();
  out.threads = t;
  const ForwardModel model(config, t);
  const int member = model.members() > 0 ? 0 : -1;  // an ensemble: its first member stands for all
  const Eigen::VectorXd theta = config.parameters.physical(config.parameters.initial_scaled());
  double run_seconds = 0.0;  // one evaluation: every curve once
  for (std::size_t k = 0; k < model.curves(); ++k) {
    const PreparedCurve& c = model.curve(k);
    const afm::Scene scene = model.scene(k, theta, member);
    const auto start = std::chrono::steady_clock::now();
    afm::Experiment experiment(scene);
    const afm::ExperimentResult run = experiment.run();
    CurveCheck check;
    check.file = c.spec.file;
    check.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    check.steps = run.steps_done;
    check.breaks_before_tip = breaks_before_tip(run);
    const ModelCurve m = model.model_curve(k, theta, run);
    check.outside_fraction = m.outside_fraction;
    if (const std::string w = axis_range_warning(c, m); !w.empty()) out.warnings.push_back(w);
    if (const std::string w = unrelaxed_warning(c, m); !w.empty()) out.warnings.push_back(w);
    if (check.breaks_before_tip > 0) {
      out.warnings.push_back(c.spec.file + ": " + std::to_string(check.breaks_before_tip) +
                             " necks break before the tip arrives (before the tip force reaches " +
                             number_text(100.0 * kTipArrivalFraction, 3) + " % of its peak): they break under their own "
                             "stored energy or the aggregate's motion, not the tip's pull");
    }
    for (const FitParameter& p : config.parameters.parameters) {
      const bool e_crit = p.name == "necks.e_crit.value_J" || p.name == "necks.e_crit.mean_J";
      if (e_crit && p.lower < scene.neck_summary.max_initial_energy_J) {
        out.warnings.push_back(c.spec.file + ": the lower bound of " + p.name + " (" + number_text(p.lower, 3) +
                               " J) lies below the largest initial neck energy (" +
                               number_text(scene.neck_summary.max_initial_energy_J, 3) +
                               " J): there, necks break with no load at all");
      }
    }
    run_seconds += check.wall_seconds;
    out.curves.push_back(check);
  }
  out.budget_runs = evaluation_budget(config);
  // One evaluation runs every scene group (curves with the same scene share a run), times an ensemble's members.
  out.runs_per_evaluation =
      static_cast<long>(model.scene_groups().size() * std::max<std::size_t>(1, model.members()));
  run_seconds *= static_cast<double>(out.runs_per_evaluation) / static_cast<double>(model.curves());
  double seconds = run_seconds;  // the start point
  for (const StageSpec& stage : config.pipeline) {
    const long width = std::min<long>(t, stage_width(stage, config.parameters.size(), static_cast<std::size_t>(out.runs_per_evaluation)));
    seconds += static_cast<double>(stage_budget(stage)) * run_seconds / static_cast<double>(std::max(1L, width));
  }
  if (config.covariance) {
    const long runs = 2 * static_cast<long>(config.parameters.size()) + 1;
    seconds += static_cast<double>(runs) * run_seconds /
               static_cast<double>(std::min<long>(t, (runs - 1) * out.runs_per_evaluation));
  }
  out.projected_seconds = seconds;
  return out;
}

}  // namespace sootfit::fit
