// AFM Workshop CSV exports: a header of "Key:<tab>value" lines (the first
// "Force-Distance Curve"; Date, Time, and optionally "Light Lever Gain,
// mV/nm" and "Force Constant, nN/nm", which are ignored at their default of
// 1), then a comma-separated table: Extend/Retract Z-Sense(nm) with
// T-B(V) (the deflection signal) or Force(nN). The Z sensor counts towards
// the sample, so the heights are its negative; the extend rows come first,
// then the retract rows.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "file_bytes.hpp"
#include "number_cell.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

const std::map<std::string, int> kMonths = {{"January", 1}, {"February", 2}, {"March", 3},     {"April", 4},
                                            {"May", 5},     {"June", 6},     {"July", 7},       {"August", 8},
                                            {"September", 9}, {"October", 10}, {"November", 11}, {"December", 12}};

// "Friday, February 14, 2020" or "15 January 2021" as 2020-02-14; anything else as written.
std::string iso_date(const std::string& text) {
  const auto words = split_line([&] {
    std::string t = text;
    for (char& c : t)
      if (c == ',') c = ' ';
    return t;
  }(), ' ');
  int day = 0, month = 0, year = 0;
  for (const auto& w : words) {
    if (kMonths.count(w)) month = kMonths.at(w);
    else if (const auto n = number_cell(w); n && *n >= 1 && *n <= 31 && day == 0) day = static_cast<int>(*n);
    else if (n && *n > 31 && *n <= 9999) year = static_cast<int>(*n);
  }
  if (!day || !month || !year) return text;
  char out[16];
  std::snprintf(out, sizeof out, "%04d-%02d-%02d", year, month, day);
  return out;
}

struct Columns {
  std::map<std::string, std::size_t> index;  // "Extend Z-Sense(nm)" -> column
  std::optional<std::size_t> find(const std::string& name) const {
    const auto it = index.find(name);
    return it == index.end() ? std::nullopt : std::optional(it->second);
  }
};

}  // namespace

std::vector<InstrumentCurve> read_afm_workshop(const std::string& path, const std::string& text) {
  InstrumentCurve curve;
  curve.file = path;
  curve.format = "AFM Workshop CSV export";
  const auto lines = text_lines(text);
  std::size_t n = 0;
  for (; n < lines.size() && std::count(lines[n].begin(), lines[n].end(), ',') < 3; ++n) {
    const auto colon = lines[n].find(':');
    if (colon == std::string::npos) continue;
    const std::string key = lines[n].substr(0, colon);
    std::string value = split_line(lines[n].substr(colon + 1), '\n').front();
    if (key == "Date") curve.metadata.emplace_back("date", iso_date(value));
    if (key == "Time") curve.metadata.emplace_back("time", time_24h(value));
    if (key == "Mode" || key == "Point") curve.metadata.emplace_back(key == "Mode" ? "mode" : "point", value);
    const auto number = number_cell(value);
    if (key == "Light Lever Gain, mV/nm" && number && *number != 1.0 && *number > 0)
      curve.sensitivity_m_V = {1e-9 / (*number * 1e-3), "file"};
    if (key == "Force Constant, nN/nm" && number && *number != 1.0 && *number > 0)
      curve.spring_constant_N_m = {*number, "file"};
  }
  if (n == lines.size())
    throw InputError(path, "", "no table header (Extend Z-Sense(nm),... with at least 4 columns) after the header lines");
  Columns columns;
  const auto header = split_line(lines[n], ',');
  for (std::size_t c = 0; c < header.size(); ++c) columns.index[header[c]] = c;
  const std::string where = "line " + std::to_string(n + 1);
  const auto extend_z = columns.find("Extend Z-Sense(nm)"), retract_z = columns.find("Retract Z-Sense(nm)");
  if (!extend_z || !retract_z)
    throw InputError(path, where, "expected the columns Extend Z-Sense(nm) and Retract Z-Sense(nm)");
  const bool volts = columns.find("Extend T-B(V)") && columns.find("Retract T-B(V)");
  const bool newtons = columns.find("Extend Force(nN)") && columns.find("Retract Force(nN)");
  if (!volts && !newtons)
    throw InputError(path, where, "expected Extend/Retract T-B(V) (deflection) or Extend/Retract Force(nN) columns");
  const std::size_t ez = *extend_z, rz = *retract_z;
  const std::size_t ey = *columns.find(volts ? "Extend T-B(V)" : "Extend Force(nN)");
  const std::size_t ry = *columns.find(volts ? "Retract T-B(V)" : "Retract Force(nN)");
  const double y_scale = volts ? 1.0 : 1e-9;
  std::vector<double> eh, ev, rh, rv;
  for (std::size_t k = n + 1; k < lines.size(); ++k) {
    if (lines[k].find_first_not_of(" \t") == std::string::npos) continue;
    const auto cells = split_line(lines[k], ',');
    if (cells.size() != header.size())
      throw InputError(path, "line " + std::to_string(k + 1),
                       "expected " + std::to_string(header.size()) + " cells like the header, found " + std::to_string(cells.size()));
    const auto cell = [&](std::size_t c) {
      const auto v = number_cell(cells[c]);
      if (!v || !std::isfinite(*v))
        throw InputError(path, "line " + std::to_string(k + 1) + ", column " + quoted_cell(header[c]),
                         "expected a number, found " + quoted_cell(cells[c]));
      return *v;
    };
    eh.push_back(-cell(ez) * 1e-9);
    ev.push_back(cell(ey) * y_scale);
    rh.push_back(-cell(rz) * 1e-9);
    rv.push_back(cell(ry) * y_scale);
  }
  if (eh.empty()) throw InputError(path, where, "no data rows after the table header");
  curve.height_measured_m = eh;
  curve.height_measured_m.insert(curve.height_measured_m.end(), rh.begin(), rh.end());
  std::vector<double>& y = volts ? curve.signal : curve.file_force_N;
  y = ev;
  y.insert(y.end(), rv.begin(), rv.end());
  add_segment(curve, {"extend", 0, eh.size(), {}, {}});
  add_segment(curve, {"retract", 0, rh.size(), {}, {}});
  return {curve};
}

}  // namespace sootfit::io::instrument
