#pragma once
// The quick-look PNG of one instrument curve (`sootfit curves -o DIR`):
// force (or, without a calibration, the deflection signal) against height,
// each segment in its colour, the fitted baseline and the contact point
// marked. Drawn by gnuplot through the fit report's plotting code
// (src/fit/report_plots.cpp); errors are std::runtime_error.
#include <optional>
#include <string>
#include <vector>

namespace sootfit::fit {

struct QuickLook {
  std::string title;
  std::string y_label;                     // "force (nN)" or "deflection signal (V)"
  double y_factor = 1e9;                   // plotted y = value x y_factor
  std::vector<double> height_m, y;         // one per point
  std::vector<int> segment;                // index into segment_names
  std::vector<std::string> segment_names;
  // The baseline offset + slope x height over [from_m, to_m] (in y's unit), if fitted.
  std::optional<double> baseline_offset, baseline_slope;
  double baseline_from_m = 0.0, baseline_to_m = 0.0;
  std::optional<std::pair<double, double>> contact;  // (height m, y)
};

void write_quicklook_plot(const std::string& png_path, const QuickLook& plot);

}  // namespace sootfit::fit
