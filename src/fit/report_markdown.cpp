// report.md: lmfit's fit_report, in Markdown tables.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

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
  std::string text = format(p.value);
  if (!p.identifiable) return text + " (not identifiable from these data)";
  if (!std::isfinite(p.stderr_)) return text + " ± n/a";
  text += " ± " + format(p.stderr_);
  if (std::isfinite(p.value) && p.value != 0.0)
    text +=
        " (" + format(100.0 * p.stderr_ / std::abs(p.value), std::chars_format::general, 3) + " %)";
  return text;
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
                            const std::string& convergence_png) {
  const FitStatistics& s = result.statistics;
  std::string md = "# Fit report\n\n";
  if (!result.config.empty()) md += "Configuration: " + code(result.config) + "\n\n";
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
      {"data points", count(s.n_data)},
      {"variables", count(s.n_variables)},
      {"chi-square", format(s.chi_square)},
      {"reduced chi-square", format(s.reduced_chi_square)},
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
    md +=
        "| name | value ± stderr (% of value) | 95 % interval | initial | "
        "bounds [lower, upper] | at bound | unit | scale |\n"
        "|---|---|---|---|---|---|---|---|\n";
    for (const ParameterResult& p : result.parameters)
      md += "| " + code(p.name) + " | " + value_cell(p) + " | " +
            (p.identifiable ? interval_cell(p.ci95_lower, p.ci95_upper) : std::string("n/a")) +
            " | " + format(p.initial) + " | [" + format(p.lower) + ", " + format(p.upper) + "] | " +
            (p.at_bound ? "**yes**" : "no") + " | " + cell(unit_text(p.unit)) + " | " +
            cell(p.scale) + " |\n";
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
    for (const CurveComparison& c : result.curves)
      if (!c.calibration.empty()) md += "- " + code(c.name) + ": " + c.calibration + "\n";
    md += "\n";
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
  return md;
}

}  // namespace sootfit::fit
