// write_fit_report: checks the result, then writes report.json, report.h5,
// best_scene.json, the two plots and, last, report.md (which says which
// plots could be made).
#include "sootfit/fit/report.hpp"

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>

#include "sootfit/core/atomic_file.hpp"

namespace sootfit::fit {
namespace {

namespace fs = std::filesystem;

std::string size_text(std::size_t n) { return std::to_string(n); }

// Makes one plot; on failure removes a plot left from an earlier report (it
// would show another fit) and returns the warning for the Markdown.
std::string try_plot(void (*plot)(const std::string&, const FitResult&), const fs::path& png,
                     const FitResult& result, std::string& path_out) {
  try {
    plot(png.string(), result);
    path_out = png.string();
    return {};
  } catch (const std::exception& e) {
    std::error_code ignored;
    fs::remove(png, ignored);
    path_out.clear();
    return std::string("plot ") + png.filename().string() + " not written: " + e.what();
  }
}

}  // namespace

void check_report_input(const FitResult& result) {
  const std::size_t n = result.parameters.size();
  std::set<std::string> names;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& name = result.parameters[i].name;
    if (name.empty())
      throw std::invalid_argument("fit report: parameter " + size_text(i) + " has no name");
    if (!names.insert(name).second)
      throw std::invalid_argument("fit report: parameter name '" + name + "' appears twice");
  }
  const auto rows = static_cast<std::size_t>(result.correlation.rows());
  const auto cols = static_cast<std::size_t>(result.correlation.cols());
  if (!(rows == 0 && cols == 0) && !(rows == n && cols == n))
    throw std::invalid_argument("fit report: the correlation matrix is " + size_text(rows) + " x " +
                                size_text(cols) + " for " + size_text(n) + " parameters");
  for (const CurveComparison& c : result.curves) {
    const std::size_t m = c.axis.size();
    if (c.measured_N.size() != m || c.fitted_N.size() != m || c.residual.size() != m)
      throw std::invalid_argument(
          "fit report: curve '" + c.name + "': axis, measured_N, " + "fitted_N and residual have " +
          size_text(m) + ", " + size_text(c.measured_N.size()) + ", " +
          size_text(c.fitted_N.size()) + " and " + size_text(c.residual.size()) + " values");
  }
  if (result.history_parameters.size() != result.history_chi_square.size())
    throw std::invalid_argument("fit report: " + size_text(result.history_parameters.size()) +
                                " history rows but " + size_text(result.history_chi_square.size()) +
                                " chi-square values");
  for (std::size_t k = 0; k < result.history_parameters.size(); ++k)
    if (result.history_parameters[k].size() != n)
      throw std::invalid_argument("fit report: history row " + size_text(k) + " has " +
                                  size_text(result.history_parameters[k].size()) + " values for " +
                                  size_text(n) + " parameters");
}

ReportPaths write_fit_report(const std::string& dir, const FitResult& result) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error("fit report: " + dir +
                             (fs::exists(dir, ec) ? " is not a directory" : ": no such directory"));
  check_report_input(result);

  const fs::path base(dir);
  ReportPaths paths;
  paths.json = (base / "report.json").string();
  paths.hdf5 = (base / "report.h5").string();
  paths.markdown = (base / "report.md").string();

  write_file_atomic(
      paths.json,
      report_json(result).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  write_report_hdf5(paths.hdf5, result);
  write_best_scenes(dir, result);

  // The plot warnings go into the Markdown only: report.json keeps the fit's own.
  FitResult shown = result;
  for (const std::string& warning :
       {try_plot(write_fit_plot, base / "fit.png", result, paths.fit_plot),
        try_plot(write_convergence_plot, base / "convergence.png", result, paths.convergence_plot)})
    if (!warning.empty()) shown.warnings.push_back(warning);

  write_file_atomic(paths.markdown,
                    report_markdown(shown, paths.fit_plot.empty() ? "" : "fit.png",
                                    paths.convergence_plot.empty() ? "" : "convergence.png"));
  return paths;
}

}  // namespace sootfit::fit
