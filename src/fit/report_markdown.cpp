// report.md: lmfit's fit_report, in Markdown tables.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "sootfit/fit/goodness_of_fit.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::fit {
namespace {

constexpr double kReportedCorrelation = 0.1;

// %.5g (or %+.4f), independent of the C locale; "n/a" for NaN.
std::string format(double value, std::chars_format style = std::chars_format::general,
                   int precision = 5, bool sign = false) {
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) return value > 0 ? "+inf" : "-inf";
  char buffer[64];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, value, style, precision).ptr;
  std::string text(buffer, end);
  if (sign && value >= 0) text.insert(text.begin(), '+');
  return text;
}

// Text for one table cell: a '|' would end the cell, a newline the table.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string code(const std::string& text) {
  std::string out(1, '`');
  out += cell(text);
  out += '`';
  return out;
}

std::string unit_text(const std::string& unit) { return unit.empty() ? "dimensionless" : unit; }

std::string value_cell(const ParameterResult& p) {
  if (!p.identifiable) return "n/a: not identifiable from these data (last value " + format(p.value) + ")";
  std::string text = format(p.value);
  if (!std::isfinite(p.stderr_)) return text + " ± n/a";
  text += " ± " + format(p.stderr_);
  if (std::isfinite(p.value) && p.value != 0.0)
    text +=
        " (" + format(100.0 * p.stderr_ / std::abs(p.value), std::chars_format::general, 3) + " %)";
  return text;
}

bool any_error(const FitResult& result) {
  return std::any_of(result.parameters.begin(), result.parameters.end(),
                     [](const ParameterResult& p) { return std::isfinite(p.stderr_); });
}

std::string interval_cell(double lower, double upper) {
  if (std::isnan(lower) && std::isnan(upper)) return "n/a";
  std::string out(1, '[');
  out += format(lower);
  out += ", ";
  out += format(upper);
  out += ']';
  return out;
}

struct Correlation {
  std::size_t i, j;
  double r;
};

std::vector<Correlation> reported_correlations(const FitResult& result) {
  std::vector<Correlation> out;
  const std::size_t n = result.parameters.size();
  if (static_cast<std::size_t>(result.correlation.rows()) != n ||
      static_cast<std::size_t>(result.correlation.cols()) != n)
    return out;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double r =
          result.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      if (std::abs(r) > kReportedCorrelation) out.push_back({i, j, r});  // false for NaN
    }
  std::stable_sort(out.begin(), out.end(), [](const Correlation& a, const Correlation& b) {
    return std::abs(a.r) > std::abs(b.r);
  });
  return out;
}

void picture(std::string& md, const std::string& link, const std::string& alt,
             const std::string& name) {
  if (link.empty())
    md += "*" + name + " was not written (see [[Warnings]]).*\n\n";
  else
    md += "![" + alt + "](<" + link + ">)\n\n";
}

}  // namespace

std::string report_markdown(const FitResult& result, const std::string& fit_png,
                            const std::string& convergence_png, const std::string& ensemble_png) {
  const FitStatistics& s = result.statistics;
  std::string md = "# Fit report\n\n";
  if (!result.config.empty()) md += "Configuration: " + code(result.config) + "\n\n";
  if (std::isfinite(s.goodness_of_fit_p) && s.goodness_of_fit_p < kGoodnessOfFitWarningP)
    md += "**The model does not describe the data to within the noise:** the goodness-of-fit p-value is " +
          p_value_text(s.goodness_of_fit_p) + " (chi-square " + format(s.chi_square) +
          " for " + std::to_string(s.n_data - s.n_variables) +
          " degrees of freedom). The values below are this model's best point, not a measurement the data "
          "support; see [[Warnings]].\n\n";
  md +=
      "Values are in SI units (N, m, s; the unit column names each parameter's). "
      "Residuals are in units of the noise level σ, so chi-square is dimensionless.\n\n";

  md += "## [[Fit Statistics]]\n\n";
  if (!s.complete)
    md +=
        "**INCOMPLETE: best point so far** (the fit was interrupted or ran out of budget; "
        "the values below are the best found, not a converged fit)\n\n";
  const auto count = [](long n) { return std::to_string(n); };
  const std::pair<std::string, std::string> rows[] = {
      {"fitting method", code(s.method)},
      {"residual", cell(s.residual)},
      {"function evals", count(s.n_evaluations)},
      {"forward runs", count(s.n_forward_runs) + (s.n_cached_runs > 0 ? " (" + count(s.n_cached_runs) +
                                                                          " read from the evaluation cache)" : "")},
      {"data points", count(s.n_data)},
      {"variables", count(s.n_variables)},
      {"chi-square", format(s.chi_square)},
      {"reduced chi-square", format(s.reduced_chi_square)},
      {"goodness of fit p", p_value_text(s.goodness_of_fit_p) +
                                (s.goodness_of_fit_note.empty() ? "" : " (" + cell(s.goodness_of_fit_note) + ")")},
      {"standard errors", s.covariance_scaled ? "scaled by sqrt(reduced chi-square) = " +
                                                    format(std::sqrt(s.covariance_scale), std::chars_format::general, 4) +
                                                    " (scale_covariance, as lmfit's scale_covar)"
                                              : any_error(result) ? "not scaled: from the stated noise levels alone"
                                                                  : "none (no covariance: switched off, or the fit was interrupted)"},
      {"Akaike info crit", format(s.aic)},
      {"Bayesian info crit", format(s.bic)},
      {"wall time", format(s.wall_seconds) + " s"},
      {"termination", cell(s.termination)},
  };
  md += "| statistic | value |\n|---|---|\n";
  for (const auto& [name, value] : rows) md += "| " + name + " | " + value + " |\n";
  if (!result.warnings.empty())
    md += "| warnings | " + std::to_string(result.warnings.size()) + " (see [[Warnings]]) |\n";
  md += "\n";

  md += "## [[Variables]]\n\n";
  if (result.parameters.empty()) {
    md += "No variables.\n\n";
  } else {
    const bool profile = s.intervals != "wald";
    const bool grid = s.intervals == "grid";
    md += std::string("| name | value ± stderr (% of value) | 95 % interval (Wald) | ") +
          (profile ? std::string("95 % interval (") + (grid ? "grid profile" : "profile") + ") | " : "") +
          "initial | bounds [lower, upper] | at bound | unit | scale |\n|---|---|---|" +
          (profile ? "---|" : "") + "---|---|---|---|---|\n";
    for (const ParameterResult& p : result.parameters) {
      md += "| " + code(p.name) + " | " + value_cell(p) + " | " +
            (p.identifiable ? interval_cell(p.ci95_lower, p.ci95_upper) : std::string("n/a")) + " | ";
      if (profile)
        md += interval_cell(p.profile_lower, p.profile_upper) +
              (p.profile_note.empty() ? "" : " (" + cell(p.profile_note) + ")") +
              (grid ? "" : ", " + std::to_string(p.profile_runs) + " runs") + " | ";
      md += format(p.initial) + " | [" + format(p.lower) + ", " + format(p.upper) + "] | " +
            (p.at_bound ? "**yes**" : "no") + " | " + cell(unit_text(p.unit)) + " | " + cell(p.scale) + " |\n";
    }
    md += "\n";
    const std::string level = "by less than 3.84" + std::string(s.covariance_scaled ? " times the covariance scale" : "") +
                              " above the optimum";
    if (grid)
      md += "The grid-profile interval holds the values where the cost, minimised over the other parameters on the "
            "grid stage's nodes, rises " + level + " (each end where the root of the rise, interpolated linearly between nodes, reaches the root of the level; no runs beyond the grid's).\n\n";
    else if (profile)
      md += "The profile interval holds the values where chi-square, minimised over the other parameters, rises " +
            level + " (" + std::to_string(s.profile_runs) + " forward runs in all).\n\n";
  }

  if (!result.minima.empty()) {
    md += "## [[Minima]] (multistart: distinct minima, best first)\n\n| chi-square | Δ chi-square | starts |";
    std::string rule = "|---|---|---|";
    for (const ParameterResult& p : result.parameters) {
      md += ' ';
      md += code(p.name);
      md += " |";
      rule += "---|";
    }
    md += '\n';
    md += rule;
    md += '\n';
    for (const Minimum& m : result.minima) {
      md += "| " + format(m.chi_square) + " | " + format(m.chi_square - result.minima.front().chi_square) +
            " | " + std::to_string(m.starts) + " |";
      for (double v : m.values) {
        md += ' ';
        md += format(v);
        md += " |";
      }
      md += "\n";
    }
    md += "\n";
  }

  md += "## [[Correlations]] (unreported correlations are < 0.100)\n\n";
  const auto correlations = reported_correlations(result);
  if (correlations.empty()) md += "None above 0.100.\n";
  for (const Correlation& c : correlations)
    md += "- `C(" + result.parameters[c.i].name + ", " + result.parameters[c.j].name +
          ") = " + format(c.r, std::chars_format::fixed, 4, true) + "`\n";
  md += "\n";

  if (!result.curves.empty()) {
    md += "## [[Curves]]\n\n| curve | axis | points | σ (N) | σ from |\n|---|---|---|---|---|\n";
    for (const CurveComparison& c : result.curves)
      md += "| " + code(c.name) + " | " + code(c.axis_label) + " | " +
            std::to_string(c.axis.size()) + " | " + format(c.sigma_N) + " | " +
            (c.sigma_estimated ? "estimated from the data" : "given") + " |\n";
    md += "\n";
    bool calibrated = false;
    for (const CurveComparison& c : result.curves) {
      if (c.calibration.empty()) continue;
      md += "- " + code(c.name) + ": " + c.calibration + "\n";
      calibrated = true;
    }
    if (calibrated) md += "\n";
  }

  if (!result.features.empty()) {
    md +=
        "## [[Features]]\n\n"
        "SI units, as each feature's name ends (e.g. `_N`: newton, `_m`: metre).\n\n"
        "| curve | feature | measured | fitted | sigma | (fitted − measured) / sigma |\n"
        "|---|---|---|---|---|---|\n";
    for (const FeatureComparison& f : result.features)
      md += "| " + code(f.curve) + " | " + code(f.name) + " | " + format(f.measured) + " | " +
            format(f.fitted) + " | " + format(f.sigma) + " | " +
            format((f.fitted - f.measured) / f.sigma) + " |\n";
    md += "\n";
  }

  if (result.ensemble.enabled) md += ensemble_markdown(result.ensemble);

  md += "## [[Warnings]]\n\n";
  if (result.warnings.empty()) md += "None.\n";
  for (const std::string& warning : result.warnings) {
    md += "- ";
    for (char c : warning) {
      md += c;
      if (c == '\n') md += "  ";  // continuation lines stay in the item
    }
    md += "\n";
  }
  md += "\n";

  md += "## [[Plots]]\n\n";
  picture(md, fit_png, "Measured (points) and fitted (line) force of each curve, residuals below",
          "fit.png");
  picture(md, convergence_png, "Chi-square of each forward evaluation", "convergence.png");
  if (result.ensemble.enabled)
    picture(md, ensemble_png, "Each feature over the ensemble at the fitted parameters, with the measured values", "ensemble.png");
  return md;
}

}  // namespace sootfit::fit
