// NT-MDT Nova text exports: no header, three tab-separated columns with
// decimal commas: the piezo height (nm), the deflection signal during the
// approach and during the retraction (nA). Rows run from the farthest
// approach point to the start: the approach is reversed so that time runs
// forward. The constant padding the export puts at the start of each
// deflection column is dropped (as afmformats does). The file has no
// calibration: the sensitivity (m/A, the signal being a current) and the
// spring constant must be given.
#include <cmath>

#include "file_bytes.hpp"
#include "number_cell.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

// The first row whose value differs from the first one, less one: the rows
// before it are padding.
std::size_t padding(const std::vector<double>& v) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i] != v[0]) return i - 1;
  return 0;
}

}  // namespace

std::vector<InstrumentCurve> read_ntmdt_text(const std::string& path, const std::string& text) {
  std::vector<double> height, approach, retract;
  const auto lines = text_lines(text);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    if (lines[n].find_first_not_of(" \t") == std::string::npos) continue;
    const auto cells = split_line(lines[n], '\t');
    const std::string where = "line " + std::to_string(n + 1);
    if (cells.size() != 3)
      throw InputError(path, where, "expected 3 tab-separated cells (height in nm, approach and retract deflection "
                                    "in nA), found " + std::to_string(cells.size()));
    double v[3];
    for (std::size_t c = 0; c < 3; ++c) {
      const auto number = number_cell(cells[c], true);
      if (!number || !std::isfinite(*number))
        throw InputError(path, where + ", cell " + std::to_string(c + 1), "expected a number, found " + quoted_cell(cells[c]));
      v[c] = *number;
    }
    height.push_back(v[0] * 1e-9);
    approach.push_back(v[1] * 1e-9);
    retract.push_back(v[2] * 1e-9);
  }
  if (height.size() < 2) throw InputError(path, "", "expected at least 2 rows of data, found " + std::to_string(height.size()));
  InstrumentCurve curve;
  curve.file = path;
  curve.format = "NT-MDT Nova text export";
  curve.signal_unit = std::string(1, 'A');  // not = "A": a GCC 12 -Wrestrict false alarm
  const std::size_t a0 = padding(approach), r0 = padding(retract);
  for (std::size_t i = height.size(); i-- > a0;) {
    curve.height_measured_m.push_back(height[i]);
    curve.signal.push_back(approach[i]);
  }
  add_segment(curve, {"extend", 0, height.size() - a0, {}, {}});
  for (std::size_t i = r0; i < height.size(); ++i) {
    curve.height_measured_m.push_back(height[i]);
    curve.signal.push_back(retract[i]);
  }
  add_segment(curve, {"retract", 0, height.size() - r0, {}, {}});
  return {curve};
}

}  // namespace sootfit::io::instrument
