// JPK text exports ("# TEXT EXPORT"): "# key: value" header lines, then per
// segment a block "# segmentIndex: N", "# segment: extend", "# columns: ...",
// "# units: ...", "# sensitivity: ..." and "# springConstant: ..." followed
// by rows of blank-separated numbers. vDeflection is read as a force (N), a
// deflection (m) or a signal (V), as its unit says; height is the piezo's
// (its nominal slot), measuredHeight, strainGaugeHeight or
// capacitiveSensorHeight the sensor's; seriesTime (or the segments' time) the time.
#include <cmath>

#include "file_bytes.hpp"
#include "number_cell.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

struct Block {
  std::string name;
  std::vector<std::string> columns, units;
  std::vector<std::vector<double>> values;  // per column
  int header_line = 0;
};

std::optional<std::size_t> find_column(const Block& b, std::initializer_list<const char*> names) {
  for (const char* name : names)
    for (std::size_t c = 0; c < b.columns.size(); ++c)
      if (b.columns[c] == name) return c;
  return std::nullopt;
}

std::optional<std::vector<double>> column_in(const std::string& path, const Block& b,
                                             std::initializer_list<const char*> names, const std::string& unit) {
  const auto c = find_column(b, names);
  if (!c) return std::nullopt;
  if (c >= b.units.size() || b.units[*c] != unit)
    throw InputError(path, "line " + std::to_string(b.header_line) + ", column " + b.columns[*c],
                     "expected the unit " + unit + (c < b.units.size() ? ", found " + quoted_cell(b.units[*c]) : ", found none"));
  return b.values[*c];
}

}  // namespace

std::vector<InstrumentCurve> read_jpk_text(const std::string& path, const std::string& text) {
  InstrumentCurve curve;
  curve.file = path;
  curve.format = "JPK text export";
  std::vector<Block> blocks;
  const auto lines = text_lines(text);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string& line = lines[n];
    const std::string where = "line " + std::to_string(n + 1);
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line[0] == '#') {
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      const std::string key = split_line(line.substr(1, colon - 1), '\n').front();
      const std::string value = split_line(line.substr(colon + 1), '\n').front();
      if (key == "segmentIndex") blocks.emplace_back();
      if (blocks.empty() && key != "date" && key != "data-description.instrument") continue;
      if (key == "segment") blocks.back().name = value;
      else if (key == "columns") {
        blocks.back().columns = split_line(value, ' ');
        blocks.back().values.assign(blocks.back().columns.size(), {});
        blocks.back().header_line = static_cast<int>(n + 1);
      } else if (key == "units") blocks.back().units = split_line(value, ' ');
      else if (key == "date") curve.metadata.emplace_back("date", value);
      else if (key == "data-description.instrument") curve.metadata.emplace_back("instrument", value);
      else if ((key == "sensitivity" || key == "springConstant") && number_cell(value)) {
        Calibration& c = key == "sensitivity" ? curve.sensitivity_m_V : curve.spring_constant_N_m;
        if (!c.value && *number_cell(value) > 0) c = {number_cell(value), "file"};
      }
      continue;
    }
    if (blocks.empty() || blocks.back().columns.empty())
      throw InputError(path, where, "a data row before any \"# segmentIndex:\" and \"# columns:\" header");
    Block& b = blocks.back();
    const auto cells = split_line(line, ' ');
    if (cells.size() != b.columns.size())
      throw InputError(path, where, "expected " + std::to_string(b.columns.size()) + " numbers like the # columns: line, found " +
                                        std::to_string(cells.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto v = number_cell(cells[c]);
      if (!v) throw InputError(path, where + ", column " + b.columns[c], "expected a number, found " + quoted_cell(cells[c]));
      b.values[c].push_back(*v);
    }
  }
  if (blocks.empty()) throw InputError(path, "", "no segment: a JPK text export has \"# segmentIndex:\" blocks");
  CurveColumns columns;
  auto& [piezo, measured, signal, deflection, force, time] = columns;
  double t0 = 0.0;
  for (const Block& b : blocks) {
    const std::size_t points = b.values.empty() ? 0 : b.values.front().size();
    if (!find_column(b, {"vDeflection"}))
      throw InputError(path, "line " + std::to_string(b.header_line), "no vDeflection column (the deflection)");
    const std::size_t d = *find_column(b, {"vDeflection"});
    const std::string unit = d < b.units.size() ? b.units[d] : "";
    if (unit != "N" && unit != "m" && unit != "V")
      throw InputError(path, "line " + std::to_string(b.header_line) + ", column vDeflection",
                       "expected the unit N, m or V, found " + quoted_cell(unit));
    force.add(unit == "N" ? std::optional(b.values[d]) : std::nullopt);
    deflection.add(unit == "m" ? std::optional(b.values[d]) : std::nullopt);
    signal.add(unit == "V" ? std::optional(b.values[d]) : std::nullopt);
    piezo.add(column_in(path, b, {"height"}, "m"));
    measured.add(column_in(path, b, {"measuredHeight", "strainGaugeHeight", "capacitiveSensorHeight"}, "m"));
    auto t = column_in(path, b, {"seriesTime"}, "s");
    if (!t)
      if ((t = column_in(path, b, {"time"}, "s")))
        for (double& v : *t) v += t0;
    if (t && !t->empty()) t0 = t->back();
    time.add(t);
    std::string name = b.name;
    if (name != "extend" && name != "retract" && name != "pause")
      throw InputError(path, "line " + std::to_string(b.header_line), "the segment is " + quoted_cell(name) +
                                                                           ", not extend, retract or pause (# segment:)");
    add_segment(curve, {name, 0, points, {}, {}});
  }
  columns.store(curve);
  if (!curve.file_force_N.empty() && curve.spring_constant_N_m.value && curve.sensitivity_m_V.value) {
    curve.signal = curve.file_force_N;  // the signal behind the force, for an override
    for (double& v : curve.signal) v /= *curve.spring_constant_N_m.value * *curve.sensitivity_m_V.value;
  }
  return {curve};
}

}  // namespace sootfit::io::instrument
