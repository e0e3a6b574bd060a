#pragma once
// The fit report: what a fit found (a FitResult), written for people and for
// programs into one directory:
//
//   report.md         lmfit-style fit_report in Markdown, with the two plots embedded
//   report.json       the same numbers under stable keys (non-finite numbers as null)
//   report.h5         curves, history, parameters and statistics (HDF5)
//   fit.png           measured and fitted force of every curve, with residual panels
//   convergence.png   chi-square of every forward evaluation (log scale)
//   best_scene.json   the scene at the reported point (best_scene_<k>.json per
//                     curve when the curves have different scenes)
//
// The five files are one set, all from one run: each is written to a unique
// temporary name beside its target first (atomic_file.hpp), and only once all
// are written are they renamed into place, in the order of kReportFiles
// (report.md last). A failure before that leaves the earlier set as it was. A
// plot that could not be made removes the earlier one (it would show another
// fit). When an incomplete report (interrupted, or out of budget) replaces a
// complete one, the complete set is moved into report.previous/ first, so the
// last complete result is kept. Plots are made with gnuplot (found on PATH);
// when it is missing or fails, the other files are still written and the
// Markdown says why the plot is missing.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/fit/fit_result.hpp"

namespace sootfit::fit {

// The files of a report set, in the order they are renamed into place.
inline constexpr const char* kReportFiles[] = {"report.json", "report.h5", "best_scene.json", "fit.png", "convergence.png",
                                               "ensemble.png", "report.md"};
// Where a complete report set is kept when an incomplete one replaces it.
inline constexpr const char* kPreviousReportFolder = "report.previous";

// Where write_fit_report put each file. A plot that could not be made has an
// empty path (and a warning in the Markdown).
struct ReportPaths {
  std::string markdown, json, hdf5, fit_plot, convergence_plot;
};

// Writes the five files into dir, which must exist (std::runtime_error naming
// it otherwise). Throws std::invalid_argument, before writing anything, when
// the result is inconsistent (see check_report_input), and std::runtime_error
// naming the file when writing report.md, report.json or report.h5 fails.
ReportPaths write_fit_report(const std::string& dir, const FitResult& result);

// report.json's content. Keys:
//   parameters.<dotted name>.{value, stderr, ci95: [lower, upper], initial, lower, upper,
//                             at_bound, unit, scale, identifiable}
//     value is null when not identifiable, the optimiser's last value then in last_value;
//     with profile or grid intervals also profile95: [lower, upper], profile_runs, profile_note
//   statistics.{method, residual, n_evaluations, n_data, n_variables, chi_square,
//               reduced_chi_square, goodness_of_fit_p, goodness_of_fit_note,
//               covariance_scaled, covariance_scale, intervals, profile_runs,
//               aic, bic, wall_seconds, termination, complete}
//   minima: [{values: {<name>: value}, chi_square, starts}] (multistart stages; best first)
//   warnings: [string]
//   correlations.<name>.<other name>: r, both ways, for |r| > 0.1 only
//   features: [{curve, name, measured, fitted, sigma}]
//   curves: [{name, sigma_N, sigma_estimated, n_points}]
// NaN and infinite numbers (unknown, or an unbounded side) are stored as null.
nlohmann::json report_json(const FitResult& result);
// report.json's `ensemble` (an ensemble fit only): members, probe_particles,
// min_members, unstable, runs_per_evaluation, log_det, shrinkage,
// cache_folder, features [{curve, name, measured, mean, geometric_sd,
// measurement_sd, total_sd, members: [value per member]}], population
// [{name, curves, measured_mean, measured_sd, ensemble_mean, ensemble_sd}],
// m (M of the member-count table), member_count.<name>.{ci95_m, ci95_2m}.
nlohmann::json ensemble_json(const EnsembleResult& ensemble);

// report.md's content. fit_png and convergence_png are the links to embed
// (relative to the Markdown file); an empty one says the plot is missing.
std::string report_markdown(const FitResult& result, const std::string& fit_png,
                            const std::string& convergence_png, const std::string& ensemble_png = "");
// The Ensemble section of report.md (an ensemble fit).
std::string ensemble_markdown(const EnsembleResult& ensemble);

// The single writers, each atomic (temporary file + rename) and each throwing
// std::runtime_error naming its file on failure. write_fit_report calls them.
void write_report_hdf5(const std::string& path, const FitResult& result);
// best_scene.json: the scene at the reported point, so that `sootfit simulate
// best_scene.json` reproduces the fitted curve; best_scene_<k>.json per curve
// instead when the curves have different scenes. Its aggregate file is given
// relative to dir. stage_best_scenes adds them to a report set (and the
// removal of best scenes of an earlier report that this one does not have);
// write_best_scenes writes them at once. Both return the files of this report.
std::vector<std::string> stage_best_scenes(const std::string& dir, const FitResult& result, PendingFiles& set);
std::vector<std::string> write_best_scenes(const std::string& dir, const FitResult& result);
// The best_scene*.json files in dir.
std::vector<std::string> best_scene_files_in(const std::string& dir);
void write_fit_plot(const std::string& png_path, const FitResult& result);
void write_convergence_plot(const std::string& png_path, const FitResult& result);
// ensemble.png (an ensemble fit): per feature, the members' values at the
// fitted point (points and a box of their quartiles), the ensemble mean with
// its total spread, and the measured value(s) marked.
std::string stage_ensemble_plot(const std::string& png_path, const FitResult& result);
// The same, up to the rename: each returns the finished temporary file
// (create_temporary_file) for the caller to commit.
std::string stage_report_hdf5(const std::string& path, const FitResult& result);
std::string stage_fit_plot(const std::string& png_path, const FitResult& result);
std::string stage_convergence_plot(const std::string& png_path, const FitResult& result);

// Throws std::invalid_argument saying what is wrong when the result cannot be
// reported as it stands: parameter names empty or repeated; a correlation
// matrix that is neither empty nor parameters x parameters; a curve whose
// axis, measured_N, fitted_N and residual differ in length; history rows that
// do not match history_chi_square in number or the parameters in length.
void check_report_input(const FitResult& result);

}  // namespace sootfit::fit
