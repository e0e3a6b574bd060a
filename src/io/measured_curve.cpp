#include "sootfit/io/measured_curve.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string_view>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "instrument/file_bytes.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "text.hpp"

namespace sootfit::io {
namespace {

// ---------------------------------------------------------------- text helpers

using text::backticked;
using text::lower;
using text::trim;

std::string single_quoted(std::string_view s) {
  std::string text = "'";
  text += truncate_for_message(s);
  return text += '\'';
}

// The whole cell as a double (nan and inf included); nullopt if it is not one.
std::optional<double> to_double(const std::string& cell) {
  const char* first = cell.data();
  const char* last = first + cell.size();
  if (cell.size() > 1 && cell[0] == '+' && cell[1] != '-') ++first;  // from_chars rejects '+'
  double value = 0.0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || end != last) return std::nullopt;
  return value;
}

[[noreturn]] void fail(const std::string& file, int line, const std::string& column,
                       const std::string& problem) {
  std::string where = "line " + std::to_string(std::max(line, 1));
  if (!column.empty()) where += ", column " + single_quoted(column);
  throw InputError(file, where, problem);
}

// ---------------------------------------------------------------- lines

// Non-blank, non-comment lines with their numbers; BOM and CR removed.
class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path), in_(path) {
    std::error_code ec;
    if (!in_) throw InputError(path, "", std::string("cannot open file: ") + std::strerror(errno));
    if (std::filesystem::is_directory(path, ec))
      throw InputError(path, "", "cannot read file: it is a directory");
  }

  bool next(std::string& line) {
    while (std::getline(in_, line)) {
      if (line_++ == 0 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto first = line.find_first_not_of(" \t\f\v");
      if (first != std::string::npos && line[first] != '#') return true;
    }
    if (in_.bad()) fail("read error");
    return false;
  }

  int line() const { return line_; }
  [[noreturn]] void fail(const std::string& problem, const std::string& column = "") const {
    io::fail(path_, line_, column, problem);
  }

 private:
  std::string path_;
  std::ifstream in_;
  int line_ = 0;
};

// `,` `;` or tab, the first found in the header line; ' ' means runs of whitespace.
char detect_delimiter(const std::string& header) {
  for (const char d : {',', ';', '\t'})
    if (header.find(d) != std::string::npos) return d;
  return ' ';
}

std::vector<std::string> split_cells(const std::string& line, char delimiter) {
  std::vector<std::string> cells;
  if (delimiter == ' ') {
    std::istringstream in(line);
    for (std::string cell; in >> cell;) cells.push_back(cell);
    return cells;
  }
  for (std::size_t start = 0;;) {
    const auto end = line.find(delimiter, start);
    std::string cell = trim(std::string_view(line).substr(start, end - start));
    if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"')
      cell = cell.substr(1, cell.size() - 2);
    cells.push_back(cell);
    if (end == std::string::npos) return cells;
    start = end + 1;
  }
}

// ---------------------------------------------------------------- units

enum class Quantity { Time, Length, Force };

struct Unit {
  std::string_view symbol;
  Quantity quantity;
  double to_si;
};

// "µ" as the micro sign (U+00B5) and as the Greek mu (U+03BC), listed second.
constexpr Unit kUnits[] = {
    {"s", Quantity::Time, 1},      {"ms", Quantity::Time, 1e-3},    {"us", Quantity::Time, 1e-6},
    {"µs", Quantity::Time, 1e-6},  {"μs", Quantity::Time, 1e-6},    {"ns", Quantity::Time, 1e-9},
    {"m", Quantity::Length, 1},    {"mm", Quantity::Length, 1e-3},  {"um", Quantity::Length, 1e-6},
    {"µm", Quantity::Length, 1e-6}, {"μm", Quantity::Length, 1e-6}, {"nm", Quantity::Length, 1e-9},
    {"pm", Quantity::Length, 1e-12}, {"N", Quantity::Force, 1},     {"mN", Quantity::Force, 1e-3},
    {"uN", Quantity::Force, 1e-6}, {"µN", Quantity::Force, 1e-6},   {"μN", Quantity::Force, 1e-6},
    {"nN", Quantity::Force, 1e-9}, {"pN", Quantity::Force, 1e-12},
};

const Unit* find_unit(std::string_view symbol) {
  for (const auto& unit : kUnits)
    if (unit.symbol == symbol) return &unit;
  return nullptr;
}

// "s, ms, us, µs, ns" for {Time}; the Greek-mu spellings are accepted but not listed.
std::string accepted_units(std::initializer_list<Quantity> quantities) {
  std::string list;
  for (const auto& unit : kUnits)
    if (std::find(quantities.begin(), quantities.end(), unit.quantity) != quantities.end() &&
        unit.symbol.rfind("μ", 0) != 0)
      list += (list.empty() ? "" : ", ") + std::string(unit.symbol);
  return list;
}

// ---------------------------------------------------------------- header

struct Column {
  std::string header;  // the cell as written: "t [ms]"
  std::string name;    // without its unit: "t"
  std::string unit;    // as written, "" if none; may be unknown
};

// `name [unit]`, `name (unit)`, a bare unit, or `name_unit`.
Column parse_column(const std::string& cell) {
  Column column{cell, cell, ""};
  const char close = cell.empty() ? '\0' : cell.back();
  const auto open = close == ']' ? cell.rfind('[') : close == ')' ? cell.rfind('(') : std::string::npos;
  const auto underscore = cell.rfind('_');
  if (open != std::string::npos) {
    column.name = trim(std::string_view(cell).substr(0, open));
    column.unit = trim(std::string_view(cell).substr(open + 1, cell.size() - open - 2));
  } else if (find_unit(cell)) {
    column.unit = cell;
  } else if (underscore != std::string::npos && underscore > 0) {
    column.name = cell.substr(0, underscore);
    column.unit = cell.substr(underscore + 1);
  }
  return column;
}

std::string strip_brackets(const std::string& cell) {
  if (cell.size() >= 2 && ((cell.front() == '[' && cell.back() == ']') ||
                           (cell.front() == '(' && cell.back() == ')')))
    return trim(std::string_view(cell).substr(1, cell.size() - 2));
  return cell;
}

// A units row: a cell per column, no number, at least one known unit.
bool is_units_row(const std::vector<std::string>& cells, std::size_t columns) {
  if (cells.size() != columns) return false;
  bool any_unit = false;
  for (const auto& cell : cells) {
    if (to_double(cell)) return false;
    any_unit = any_unit || find_unit(strip_brackets(cell));
  }
  return any_unit;
}

struct Table {
  std::vector<Column> columns;
  char delimiter = ',';
  int header_line = 0;  // the line of the units (the header or the units row)
  std::optional<std::string> pending;  // the first data line, read while looking for units
};

Table read_header(LineReader& reader) {
  Table table;
  std::string line;
  if (!reader.next(line)) reader.fail("no header line: the file has no data");
  table.delimiter = detect_delimiter(line);
  table.header_line = reader.line();
  for (const auto& cell : split_cells(line, table.delimiter)) {
    const bool unit_only = table.delimiter == ' ' && !table.columns.empty() &&
                           (cell.front() == '[' || cell.front() == '(');
    if (unit_only)  // `t [ms]` split at its blank: join it again
      table.columns.back() = parse_column(table.columns.back().header + " " + cell);
    else
      table.columns.push_back(parse_column(cell));
  }
  if (table.columns.size() < 2)
    reader.fail("expected at least 2 columns (an axis and a force), found 1: " + backticked(line));
  if (!reader.next(line)) return table;
  const auto cells = split_cells(line, table.delimiter);
  if (!is_units_row(cells, table.columns.size())) {
    table.pending = line;
    return table;
  }
  table.header_line = reader.line();
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (!cells[i].empty()) {
      table.columns[i].name = table.columns[i].header;
      table.columns[i].unit = strip_brackets(cells[i]);
    }
  return table;
}

std::string headers_seen(const Table& table) {
  std::string list;
  for (const auto& column : table.columns)
    list += (list.empty() ? "" : ", ") + backticked(column.header);
  return truncate_for_message(list);
}

std::optional<std::size_t> column_named(const Table& table, const std::string& wanted) {
  for (std::size_t i = 0; i < table.columns.size(); ++i)
    if (lower(table.columns[i].header) == lower(wanted) ||
        lower(table.columns[i].name) == lower(wanted))
      return i;
  return std::nullopt;
}

// The column named `wanted`, or else the first whose unit measures one of
// `quantities`; its unit must be a known one of those.
std::size_t choose_column(const std::string& file, const Table& table, const std::string& wanted,
                          std::initializer_list<Quantity> quantities, const std::string& role) {
  const auto fits = [&](const Column& column) {
    const Unit* unit = find_unit(column.unit);
    return unit && std::find(quantities.begin(), quantities.end(), unit->quantity) !=
                       quantities.end();
  };
  const std::string accepted = "accepted " + role + " units: " + accepted_units(quantities);
  if (!wanted.empty()) {
    const auto index = column_named(table, wanted);
    if (!index)
      fail(file, table.header_line, "",
           "no column named " + single_quoted(wanted) + " for the " + role + "; headers seen: " +
               headers_seen(table));
    const Column& column = table.columns[*index];
    if (!fits(column))
      fail(file, table.header_line, column.header,
           (column.unit.empty() ? std::string("no unit")
                                : (find_unit(column.unit) ? "wrong unit " : "unknown unit ") +
                                      single_quoted(column.unit)) +
               " for the " + role + "; " + accepted);
    return *index;
  }
  for (std::size_t i = 0; i < table.columns.size(); ++i)
    if (fits(table.columns[i])) return i;
  std::string unknown;
  for (const auto& column : table.columns)
    if (!column.unit.empty() && !find_unit(column.unit))
      unknown += (unknown.empty() ? "" : ", ") + backticked(column.header) + " (unknown unit " +
                 single_quoted(column.unit) + ")";
  fail(file, table.header_line, "",
       "no " + role + " column found: no header carries a " + role + " unit (" + accepted +
           "); headers seen: " + headers_seen(table) +
           (unknown.empty() ? "" : "; not recognised: " + unknown));
}

// ---------------------------------------------------------------- rows

struct Row {
  double axis = 0.0;
  double force = 0.0;
  std::string segment;
  int line = 0;
};

struct Picks {
  std::size_t axis, force;
  std::optional<std::size_t> segment;
  double axis_to_si, force_to_si;
};

double parse_value(const LineReader& reader, const std::string& cell, const Column& column) {
  const auto value = to_double(cell);
  if (!value) reader.fail("expected a number, found " + backticked(cell), column.header);
  if (!std::isfinite(*value))
    reader.fail("expected a finite number, found " + backticked(cell), column.header);
  return *value;
}

// "approach" or "retract" for the instrument's names of the two sweeps.
std::string segment_name(const LineReader& reader, const std::string& cell, const Column& column) {
  const std::string value = lower(cell);
  if (value == "approach" || value == "extend" || value == "trace") return "approach";
  if (value == "retract" || value == "retraction" || value == "retrace") return "retract";
  reader.fail("expected approach/extend/trace or retract/retraction/retrace, found " +
                  backticked(cell),
              column.header);
}

Row parse_row(const LineReader& reader, const std::string& line, const Table& table,
              const Picks& picks) {
  const auto cells = split_cells(line, table.delimiter);
  if (cells.size() != table.columns.size())
    reader.fail("expected " + std::to_string(table.columns.size()) + " cells like the header, found " +
                std::to_string(cells.size()));
  Row row;
  row.line = reader.line();
  row.axis = parse_value(reader, cells[picks.axis], table.columns[picks.axis]) * picks.axis_to_si;
  row.force =
      parse_value(reader, cells[picks.force], table.columns[picks.force]) * picks.force_to_si;
  if (picks.segment)
    row.segment = segment_name(reader, cells[*picks.segment], table.columns[*picks.segment]);
  return row;
}

// ---------------------------------------------------------------- segments

void append(CurveSegment& segment, const Row& row) {
  segment.axis.push_back(row.axis);
  segment.force_N.push_back(row.force);
  segment.line.push_back(row.line);
}

CurveSegment make_segment(const std::string& name, std::vector<Row>::const_iterator first,
                          std::vector<Row>::const_iterator last) {
  CurveSegment segment{name, {}, {}, {}};
  for (; first != last; ++first) append(segment, *first);
  return segment;
}

// Index of the first point that repeats or reverses the step before it; 0 if none.
std::size_t first_break(const std::vector<double>& axis) {
  for (std::size_t i = 1; i < axis.size(); ++i)
    if (axis[i] == axis[i - 1] || (i >= 2 && (axis[i] > axis[i - 1]) != (axis[1] > axis[0])))
      return i;
  return 0;
}

void check_monotonic(const std::string& file, const CurveSegment& segment,
                     const std::string& column, const std::string& hint) {
  const std::size_t i = first_break(segment.axis);
  if (i == 0) return;
  const std::string previous = "line " + std::to_string(segment.line[i - 1]);
  if (segment.axis[i] == segment.axis[i - 1])
    fail(file, segment.line[i], column,
         "duplicated axis value: the same as on " + previous + " in segment " +
             single_quoted(segment.name) + "; the axis must be strictly monotonic within a segment");
  fail(file, segment.line[i], column,
       "non-monotonic axis: it turns back after " + previous + " in segment " +
           single_quoted(segment.name) + "; the axis must be strictly monotonic within a segment" + hint);
}

// Consecutive rows with the same segment value form one segment.
std::vector<CurveSegment> group_by_label(const std::vector<Row>& rows) {
  std::vector<CurveSegment> segments;
  for (const auto& row : rows) {
    if (segments.empty() || segments.back().name != row.segment)
      segments.push_back({row.segment, {}, {}, {}});
    append(segments.back(), row);
  }
  return segments;
}

// One segment "all" if monotonic, else split at the extremum farthest from the start.
std::vector<CurveSegment> split_at_turn(const std::vector<Row>& rows, bool split) {
  CurveSegment all = make_segment("all", rows.begin(), rows.end());
  if (!split || first_break(all.axis) == 0) return {all};
  const auto low = std::min_element(all.axis.begin(), all.axis.end());  // first ones, not
  const auto high = std::max_element(all.axis.begin(), all.axis.end());  // minmax_element's last max
  const auto turn = (*high - all.axis[0] >= all.axis[0] - *low ? high : low) - all.axis.begin();
  if (turn == 0 || turn + 1 == static_cast<std::ptrdiff_t>(rows.size())) return {all};  // repeats only
  return {make_segment("approach", rows.begin(), rows.begin() + turn + 1),
          make_segment("retract", rows.begin() + turn + 1, rows.end())};
}

}  // namespace

MeasuredCurve read_measured_curve(const std::string& path, const CurveReadOptions& options) {
  if (const auto problem = limits::text_file_problem(path, limits::kMeasuredCurveFile))
    throw InputError(path, "", *problem);
  if (instrument::looks_binary(instrument::read_file_head(path)))  // never echo its bytes
    throw InputError(path, "", "binary file; the formats read are " + instrument_formats());
  LineReader reader(path);
  const Table table = read_header(reader);
  Picks picks{};
  picks.axis = choose_column(path, table, options.axis_column,
                             {Quantity::Time, Quantity::Length}, "axis");
  picks.force = choose_column(path, table, options.force_column, {Quantity::Force}, "force");
  if (picks.axis == picks.force)
    fail(path, table.header_line, table.columns[picks.axis].header,
         "the same column cannot be both the axis and the force");
  picks.segment = column_named(table, options.segment_column.empty() ? "segment"
                                                                      : options.segment_column);
  if (!options.segment_column.empty() && !picks.segment)
    fail(path, table.header_line, "",
         "no segment column named " + single_quoted(options.segment_column) + "; headers seen: " +
             headers_seen(table));
  const Unit* axis_unit = find_unit(table.columns[picks.axis].unit);
  picks.axis_to_si = axis_unit->to_si;
  picks.force_to_si = find_unit(table.columns[picks.force].unit)->to_si;

  std::vector<Row> rows;
  std::string line;
  if (table.pending) rows.push_back(parse_row(reader, *table.pending, table, picks));
  while (reader.next(line)) rows.push_back(parse_row(reader, line, table, picks));
  if (rows.empty()) reader.fail("no data rows after the header");

  MeasuredCurve curve;
  curve.file = path;
  curve.axis = axis_unit->quantity == Quantity::Time ? CurveAxis::Time : CurveAxis::Displacement;
  curve.axis_column = table.columns[picks.axis].header;
  curve.force_column = table.columns[picks.force].header;
  curve.segments =
      picks.segment ? group_by_label(rows) : split_at_turn(rows, options.split_at_turning_point);
  const std::string hint = picks.segment || options.split_at_turning_point
                               ? ""
                               : " (add a segment column or allow splitting at the turning point)";
  for (const auto& segment : curve.segments)
    check_monotonic(path, segment, curve.axis_column, hint);
  return curve;
}

}  // namespace sootfit::io
