// Bruker Nanoscope force-curve text exports: a header row of column names
// built from underscore-separated tokens, one of them the direction (Ex for
// the extend, Rt for the retract) and one the unit (Calc_Ramp_Ex_nm,
// ZSensor_Rt_nm, Defl_V_Ex, Defl_nm_Rt, Defl_pN_Ex), then rows of numbers
// separated by tabs or commas; a shorter column ends in empty cells. Optional
// lines before the header are skipped. Calc_Ramp (or Ramp, Z) is read as
// the piezo height, ZSensor or Height_Sensor as the measured height, both as
// written; Defl as the deflection signal (V), the deflection (m) or the
// force (N) by its unit. The extend rows come first, then the retract rows,
// each in the file's order.
#include <cmath>
#include <map>

#include "file_bytes.hpp"
#include "number_cell.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

enum class Role { PiezoHeight, MeasuredHeight, Deflection, Unused };

struct NanoscopeColumn {
  Role role = Role::Unused;
  bool extend = true;
  std::string unit;        // "V", "m", "N"
  double to_si = 1.0;
};

const std::map<std::string, std::pair<std::string, double>> kUnits = {
    {"nm", {"m", 1e-9}}, {"um", {"m", 1e-6}}, {"m", {"m", 1.0}},   {"pN", {"N", 1e-12}}, {"nN", {"N", 1e-9}},
    {"N", {"N", 1.0}},   {"V", {"V", 1.0}},   {"mV", {"V", 1e-3}}};

std::optional<NanoscopeColumn> parse_name(const std::string& name) {
  const std::vector<std::string> tokens = split_line([&] {
    std::string t = name;
    for (char& c : t)
      if (c == '_') c = ' ';
    return t;
  }(), ' ');
  NanoscopeColumn col;
  bool direction = false;
  for (const std::string& t : tokens) {
    if (t == "Ex" || t == "Extend") direction = true, col.extend = true;
    if (t == "Rt" || t == "Retract") direction = true, col.extend = false;
    if (const auto u = kUnits.find(t); u != kUnits.end()) col.unit = u->second.first, col.to_si = u->second.second;
  }
  if (!direction || col.unit.empty()) return std::nullopt;
  const std::string& first = tokens.front();
  if (first == "Defl" || first == "Deflection") col.role = Role::Deflection;
  else if ((first == "Calc" || first == "Ramp" || first == "Z") && col.unit == "m") col.role = Role::PiezoHeight;
  else if ((first == "ZSensor" || first == "Height") && col.unit == "m") col.role = Role::MeasuredHeight;
  return col;
}

char separator_of(const std::string& line) { return line.find('\t') != std::string::npos ? '\t' : ','; }

}  // namespace

bool looks_like_nanoscope(const std::string& text) {
  for (const std::string& line : text_lines(text.substr(0, 4096))) {
    if (line.find("Defl") == std::string::npos) continue;
    for (const std::string& cell : split_line(line, separator_of(line)))
      if (const auto c = parse_name(cell); c && c->role == Role::Deflection) return true;
  }
  return false;
}

std::vector<InstrumentCurve> read_nanoscope_text(const std::string& path, const std::string& text) {
  const auto lines = text_lines(text);
  std::size_t n = 0;
  std::vector<std::optional<NanoscopeColumn>> columns;
  for (; n < lines.size(); ++n) {
    columns.clear();
    bool deflection = false;
    for (const std::string& cell : split_line(lines[n], separator_of(lines[n]))) {
      columns.push_back(parse_name(cell));
      deflection = deflection || (columns.back() && columns.back()->role == Role::Deflection);
    }
    if (deflection) break;
  }
  if (n == lines.size()) throw InputError(path, "", "no header row with a Defl_<unit>_Ex or _Rt column");
  const char separator = separator_of(lines[n]);
  const auto find = [&](Role role, bool extend) -> std::optional<std::size_t> {
    for (std::size_t c = 0; c < columns.size(); ++c)
      if (columns[c] && columns[c]->role == role && columns[c]->extend == extend) return c;
    return std::nullopt;
  };
  // Per segment: its columns' values, each ending at its first empty cell.
  InstrumentCurve curve;
  curve.file = path;
  curve.format = "Bruker Nanoscope text export";
  CurveColumns parts;
  auto& [piezo, measured, signal, deflection, force, time] = parts;
  const std::string header_line = "line " + std::to_string(n + 1);
  for (const bool extend : {true, false}) {
    const auto d = find(Role::Deflection, extend);
    if (!d) throw InputError(path, header_line, std::string("no Defl column of the ") + (extend ? "extend (_Ex)" : "retract (_Rt)"));
    const auto read = [&](std::optional<std::size_t> c) -> std::optional<std::vector<double>> {
      if (!c) return std::nullopt;
      std::vector<double> values;
      for (std::size_t k = n + 1; k < lines.size(); ++k) {
        const auto cells = split_line(lines[k], separator);
        if (*c >= cells.size() || cells[*c].empty()) break;
        const auto v = number_cell(cells[*c]);
        if (!v || !std::isfinite(*v))
          throw InputError(path, "line " + std::to_string(k + 1) + ", column " + std::to_string(*c + 1),
                           "expected a number, found " + quoted_cell(cells[*c]));
        values.push_back(*v * columns[*c]->to_si);
      }
      return values;
    };
    const auto defl = read(d);
    const std::size_t points = defl->size();
    const auto piezo_part = read(find(Role::PiezoHeight, extend));
    const auto measured_part = read(find(Role::MeasuredHeight, extend));
    for (const auto* part : {&piezo_part, &measured_part})
      if (*part && (*part)->size() != points)
        throw InputError(path, header_line, "the height and deflection columns of the " +
                                                std::string(extend ? "extend" : "retract") + " differ in length");
    piezo.add(piezo_part);
    measured.add(measured_part);
    const std::string& unit = columns[*d]->unit;
    signal.add(unit == "V" ? defl : std::nullopt);
    deflection.add(unit == "m" ? defl : std::nullopt);
    force.add(unit == "N" ? defl : std::nullopt);
    add_segment(curve, {extend ? "extend" : "retract", 0, points, {}, {}});
  }
  time.add(std::nullopt);  // no time column
  parts.store(curve);
  if (curve.height_piezo_m.empty() && curve.height_measured_m.empty())
    throw InputError(path, header_line, "no height column (Calc_Ramp_Ex_nm, ZSensor_Ex_nm, ...) for both segments");
  return {curve};
}

}  // namespace sootfit::io::instrument
