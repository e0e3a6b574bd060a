// write_fit_report: checks the result, writes the whole report set under
// temporary names, then renames it into place (report.json, report.h5,
// best_scene.json, fit.png, convergence.png, report.md last), keeping a
// complete report that an incomplete one replaces in report.previous/.
#include "sootfit/fit/report.hpp"

#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>

#include "sootfit/core/atomic_file.hpp"

namespace sootfit::fit {
namespace {

namespace fs = std::filesystem;

std::string size_text(std::size_t n) { return std::to_string(n); }

// Makes one plot into a temporary file; on failure returns the warning for
// the Markdown (and no file: the plot of an earlier report is then removed
// with the rest of the set, as it would show another fit).
std::string try_plot(std::string (*plot)(const std::string&, const FitResult&), const fs::path& png,
                     const FitResult& result, std::string& tmp_out) {
  try {
    tmp_out = plot(png.string(), result);
    return {};
  } catch (const std::exception& e) {
    tmp_out.clear();
    return std::string("plot ") + png.filename().string() + " not written: " + e.what();
  }
}

// Whether dir/report.json is there and says the report is complete.
bool complete_report_in(const fs::path& dir) {
  std::ifstream in(dir / "report.json", std::ios::binary);
  if (!in) return false;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  const nlohmann::json* complete = j.is_object() && j.contains("statistics") && j["statistics"].is_object() &&
                                           j["statistics"].contains("complete")
                                       ? &j["statistics"]["complete"]
                                       : nullptr;
  return complete && complete->is_boolean() && complete->get<bool>();
}

// Moves the report set in dir into dir/report.previous/ (replacing the set
// kept there before).
void keep_as_previous(const fs::path& dir) {
  const fs::path previous = dir / kPreviousReportFolder;
  fs::create_directories(previous);
  std::vector<std::string> names(std::begin(kReportFiles), std::end(kReportFiles));
  for (const std::string& scene : best_scene_files_in(dir.string())) names.push_back(fs::path(scene).filename().string());
  for (const std::string& name : names) {
    std::error_code ec;
    fs::remove(previous / name, ec);
    if (fs::exists(dir / name, ec)) {
      fs::rename(dir / name, previous / name, ec);
      if (ec) throw std::runtime_error("cannot keep the earlier report: renaming " + (dir / name).string() + " to " +
                                       (previous / name).string() + " failed: " + ec.message());
    }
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

  // Every file of the set goes to a temporary name first; a failure here
  // leaves the earlier set as it was.
  PendingFiles set;
  set.add(write_temporary(paths.json,
                          [&](std::ostream& out) {
                            out << report_json(result).dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
                                << "\n";
                          }),
          paths.json);
  set.add(stage_report_hdf5(paths.hdf5, result), paths.hdf5);
  stage_best_scenes(dir, result, set);
  // The plot warnings go into the Markdown only: report.json keeps the fit's own.
  FitResult shown = result;
  std::string fit_tmp, convergence_tmp;
  for (const std::string& warning : {try_plot(stage_fit_plot, base / "fit.png", result, fit_tmp),
                                     try_plot(stage_convergence_plot, base / "convergence.png", result, convergence_tmp)})
    if (!warning.empty()) shown.warnings.push_back(warning);
  set.add(fit_tmp, (base / "fit.png").string());
  set.add(convergence_tmp, (base / "convergence.png").string());
  std::string ensemble_tmp;
  if (result.ensemble.enabled) {
    const std::string warning = try_plot(stage_ensemble_plot, base / "ensemble.png", result, ensemble_tmp);
    if (!warning.empty()) shown.warnings.push_back(warning);
  }
  set.add(ensemble_tmp, (base / "ensemble.png").string());
  const std::string md = report_markdown(shown, fit_tmp.empty() ? "" : "fit.png", convergence_tmp.empty() ? "" : "convergence.png",
                                         ensemble_tmp.empty() ? "" : "ensemble.png");
  set.add(write_temporary(paths.markdown, [&](std::ostream& out) { out << md; }), paths.markdown);

  // An incomplete report does not replace a complete one without keeping it.
  if (!result.statistics.complete && complete_report_in(base)) keep_as_previous(base);
  set.commit();
  if (!fit_tmp.empty()) paths.fit_plot = (base / "fit.png").string();
  if (!convergence_tmp.empty()) paths.convergence_plot = (base / "convergence.png").string();
  return paths;
}

}  // namespace sootfit::fit
