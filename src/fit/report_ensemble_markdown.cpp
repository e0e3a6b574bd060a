// The Ensemble section of report.md: members, the features' spread over the
// ensemble at the fitted point, the population comparison and the
// member-count table.
#include <cmath>

#include "sootfit/core/number_text.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::fit {

namespace {

std::string num(double v) { return std::isfinite(v) ? number_text(v, 4) : "n/a"; }

std::string interval(double lo, double hi) { return "[" + num(lo) + ", " + num(hi) + "]"; }

}  // namespace

std::string ensemble_markdown(const EnsembleResult& e) {
  std::string md = "## [[Ensemble]]\n\n";
  md += std::to_string(e.members.size()) + " members, each run at every evaluation (" +
        std::to_string(e.runs_per_evaluation) + " forward runs per evaluation); at least " +
        std::to_string(e.min_members) + " must run. ";
  if (e.likelihood == "moments")
    md += "The likelihood is that of the moments (`ensemble.likelihood` \"moments\", fits/README.md, \"Moments "
          "likelihood\"): the measured curves' mean features against the members' mean, with the covariance of "
          "their difference (1/N + 1/M) S_y from the measured curves' own scatter S_y, which does not depend on the "
          "parameters (ln det = " + num(e.log_det) + ", a constant; features in units of their scales" +
          (e.feature_transform == "asinh" ? ", through asinh" : "") + ").\n\n";
  else
    md += "The likelihood is Gaussian in the features, with Sigma = Sigma_meas + Sigma_geo (fits/README.md, "
          "\"Ensemble likelihood\"): ln det Sigma = " + num(e.log_det) + " (features in units of their scales" +
          (e.feature_transform == "asinh" ? ", through asinh" : "") + "), shrinkage lambda = " + num(e.shrinkage) + ".\n\n";
  if (e.feature_transform == "asinh")
    md += "The features enter the likelihood as asinh(f / s) (`residual.feature_transform`), so its Gaussian is one "
          "in those units; the table gives the members' mean and spread in the features' own units.\n\n";
  md += "| member | probe particle |\n|---|---|\n";
  for (std::size_t m = 0; m < e.members.size(); ++m)
    md += "| " + e.members[m] + " | " + std::to_string(e.probe_particles[m]) + " |\n";
  md += "\n";
  if (!e.cache_folder.empty()) md += "Generated members are cached in `" + e.cache_folder + "`.\n\n";
  if (!e.unstable.empty()) {
    md += "Members that became unstable (left out of those evaluations):\n\n";
    for (const std::string& u : e.unstable) md += "- " + u + "\n";
    md += "\n";
  }
  md += "Features at the fitted parameters: the ensemble's mean and spread (geometric: over the members; "
        "total: with the measurement scale) against the measured value.\n\n"
        "| curve | feature | measured | ensemble mean | geometric sd | measurement sd | total sd | (mean − measured) / total sd |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const EnsembleFeatureResult& f : e.features)
    md += "| `" + f.curve + "` | `" + f.name + "` | " + num(f.measured) + " | " + num(f.mean) + " | " +
          num(f.geometric_sd) + " | " + num(f.measurement_sd) + " | " + num(f.total_sd) + " | " +
          num((f.mean - f.measured) / f.total_sd) + " |\n";
  md += "\n";
  if (!e.population.empty()) {
    md += "Population: each feature over the " + std::to_string(e.population.front().curves) +
          " measured curves and over the ensemble.\n\n"
          "| feature | measured mean | measured sd | ensemble mean | ensemble sd (total) |\n|---|---|---|---|---|\n";
    for (const PopulationFeature& p : e.population)
      md += "| `" + p.name + "` | " + num(p.measured_mean) + " | " + num(p.measured_sd) + " | " + num(p.ensemble_mean) +
            " | " + num(p.ensemble_sd) + " |\n";
    md += "\n";
  }
  if (!e.member_count.empty()) {
    md += "How many members are enough: each parameter's 95 % Wald interval with the first M = " +
          std::to_string(e.members_m) + " members and with all 2M = " + std::to_string(2 * e.members_m) +
          (e.members.size() % 2 ? " (+1)" : "") + " (the same covariance runs).\n\n"
          "| parameter | 95 % interval, M | 95 % interval, 2M |\n|---|---|---|\n";
    for (const MemberCountInterval& m : e.member_count)
      md += "| `" + m.name + "` | " + interval(m.lower_m, m.upper_m) + " | " + interval(m.lower_2m, m.upper_2m) + " |\n";
    md += "\n";
  }
  return md;
}

}  // namespace sootfit::fit
