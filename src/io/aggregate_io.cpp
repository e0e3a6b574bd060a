#include "sootfit/io/aggregate_io.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <locale>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "text.hpp"

namespace sootfit::io {
namespace {

using Points = std::vector<Eigen::Vector3d>;

using text::lower;
using text::trim;

// The offending field, trimmed and quoted, for a message.
std::string backticked(std::string_view s) { return text::backticked(trim(s)); }

// Reads a file line by line and counts lines, so that every error names one.
class LineReader {
 public:
  LineReader(const std::string& path, bool skip_comments)
      : path_(path), in_(path), skip_comments_(skip_comments) {
    std::error_code ec;
    if (!in_) throw InputError(path, "", std::string("cannot open file: ") + std::strerror(errno));
    if (std::filesystem::is_directory(path, ec))
      throw InputError(path, "", "cannot read file: it is a directory");
  }

  // The next line as it is, without its end of line; false at end of file.
  bool next_raw(std::string& line) {
    if (!std::getline(in_, line)) {
      if (in_.bad()) fail("read error");
      at_end_ = true;
      return false;
    }
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }

  // The next line that is not blank (nor a `#` comment, if those are skipped).
  bool next(std::string& line) {
    while (next_raw(line)) {
      const auto first = line.find_first_not_of(" \t\f\v");
      if (first != std::string::npos && !(skip_comments_ && line[first] == '#')) return true;
    }
    return false;
  }

  // next(), where the end of file is an error: `what` says what was expected.
  std::string expect(const std::string& what) {
    std::string line;
    if (!next(line)) fail("expected " + what);
    return line;
  }

  std::size_t line_number() const { return line_number_; }

  [[noreturn]] void fail(const std::string& problem) const {
    std::string where = "line " + std::to_string(std::max<std::size_t>(line_number_, 1));
    if (at_end_) where += ", end of file";
    throw InputError(path_, where, problem);
  }

 private:
  std::string path_;
  std::ifstream in_;
  bool skip_comments_;
  bool at_end_ = false;
  std::size_t line_number_ = 0;
};

// Whitespace-separated fields; if commas are allowed and present, comma-separated
// fields with the blanks around them removed.
std::vector<std::string> split_fields(const std::string& line, bool allow_commas) {
  std::vector<std::string> fields;
  if (allow_commas && line.find(',') != std::string::npos) {
    std::istringstream in(line);
    for (std::string field; std::getline(in, field, ',');) fields.push_back(trim(field));
    if (line.back() == ',') fields.emplace_back();
  } else {
    std::istringstream in(line);
    for (std::string field; in >> field;) fields.push_back(field);
  }
  return fields;
}

// The whole field as a double (nan and inf included); nullopt if it is not one.
std::optional<double> to_double(const std::string& field) {
  const char* first = field.data();
  const char* last = first + field.size();
  if (field.size() > 1 && field[0] == '+' && field[1] != '-') ++first;  // from_chars rejects '+'
  double value = 0.0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || end != last) return std::nullopt;
  return value;
}

double parse_number(const LineReader& reader, const std::string& field) {
  const auto value = to_double(field);
  if (!value) reader.fail("expected a number, found " + backticked(field));
  if (!std::isfinite(*value)) reader.fail("expected a finite number, found " + backticked(field));
  return *value;
}

Eigen::Vector3d parse_point(const LineReader& reader, const std::vector<std::string>& fields,
                            std::size_t first) {
  return {parse_number(reader, fields[first]), parse_number(reader, fields[first + 1]),
          parse_number(reader, fields[first + 2])};
}

// Rows `r x y z`: the sphere radius and the centre, in the file's unit. All
// spheres must have the radius of the first (sootfit's are monodisperse);
// returns the points and that radius.
Points parse_mackowski(LineReader& reader, double& radius) {
  Points points;
  for (std::string line; reader.next(line);) {
    const auto fields = split_fields(line, false);
    if (fields.size() != 4)
      reader.fail("expected 4 numbers `1. x y z`, found " + std::to_string(fields.size()));
    const double r = parse_number(reader, fields[0]);
    if (r <= 0.0)
      reader.fail("expected a positive radius (the sphere radius, in the file's unit) in the first column, found " +
                  backticked(fields[0]));
    if (points.empty()) {
      radius = r;
    } else if (std::abs(r - radius) > 1e-6 * radius) {
      reader.fail("expected the radius of the first sphere, " + number_text(radius, 17) +
                  ", in the first column (the spheres all have one radius), found " + backticked(fields[0]));
    }
    points.push_back(parse_point(reader, fields, 1));
  }
  return points;
}

// `x`, `X`, `x_m`, `x[nm]`... for axis 'x'.
bool is_axis_name(const std::string& name, char axis) {
  return !name.empty() && std::tolower(static_cast<unsigned char>(name[0])) == axis &&
         (name.size() == 1 || !std::isalnum(static_cast<unsigned char>(name[1])));
}

// The unit a header name carries (`x_nm`, `x [nm]`, `x(nm)` -> "nm"; "" for `x`).
std::string unit_of_axis_name(const std::string& name) {
  std::string unit = name.substr(1);
  std::erase_if(unit, [](char c) { return c == '_' || c == ' ' || c == '[' || c == ']' || c == '(' || c == ')'; });
  return unit;
}

// A header unit is only a label (length_unit_m in the scene gives the scale),
// but one that is not a length is a sign of the wrong file or column.
constexpr std::string_view kLengthUnits[] = {"m", "cm", "mm", "um", "\xc2\xb5m", "\xce\xbcm", "nm", "pm", "a", "\xc3\x85", "angstrom"};

// The optional column groups after x,y,z, each all three or none.
struct XyzColumns {
  int velocity = -1, spin = -1;  // first column of the group, -1: absent
  std::size_t count = 3;
};

XyzColumns xyz_columns(const LineReader& reader, const std::vector<std::string>& names, const std::string& header) {
  static const std::vector<std::string> velocity{"vx_m_s", "vy_m_s", "vz_m_s"}, spin{"wx_rad_s", "wy_rad_s", "wz_rad_s"};
  XyzColumns c;
  const auto group_at = [&](std::size_t at, const std::vector<std::string>& group) {
    return at + 3 <= names.size() && std::equal(group.begin(), group.end(), names.begin() + static_cast<long>(at));
  };
  while (c.count < names.size()) {
    if (c.velocity < 0 && group_at(c.count, velocity)) {
      c.velocity = static_cast<int>(c.count);
    } else if (c.spin < 0 && group_at(c.count, spin)) {
      c.spin = static_cast<int>(c.count);
    } else {
      reader.fail("expected a header line `x,y,z` (or with units, `x_nm,y_nm,z_nm`), optionally followed by the "
                  "initial velocities `vx_m_s,vy_m_s,vz_m_s` and spins `wx_rad_s,wy_rad_s,wz_rad_s`, found " +
                  backticked(header));
    }
    c.count += 3;
  }
  return c;
}

AggregateGeometry parse_xyz(LineReader& reader) {
  const std::string header = reader.expect("a header line `x,y,z`");
  const auto names = split_fields(header, true);
  if (names.size() < 3 || !is_axis_name(names[0], 'x') || !is_axis_name(names[1], 'y') ||
      !is_axis_name(names[2], 'z'))
    reader.fail("expected a header line `x,y,z` (or with units, `x_nm,y_nm,z_nm`), found " +
                backticked(header));
  for (std::size_t k = 0; k < 3; ++k) {  // the coordinates' names; the optional columns are SI
    const std::string& name = names[k];
    const std::string unit = unit_of_axis_name(name);
    if (unit.empty()) continue;
    if (std::find(std::begin(kLengthUnits), std::end(kLengthUnits), lower(unit)) == std::end(kLengthUnits))
      reader.fail("unknown length unit " + backticked(unit) + " in the header name " + backticked(name) +
                  "; expected one of m, cm, mm, um, nm, pm, A (angstrom), or no unit (the scene's "
                  "aggregate.length_unit_m gives the scale)");
  }
  const XyzColumns columns = xyz_columns(reader, names, header);
  AggregateGeometry g;
  for (std::string line; reader.next(line);) {
    const auto fields = split_fields(line, true);
    if (fields.size() != columns.count)
      reader.fail(columns.count == 3 ? "expected 3 numbers `x,y,z`, found " + std::to_string(fields.size())
                                     : "expected " + std::to_string(columns.count) + " numbers (the header's columns), found " +
                                           std::to_string(fields.size()));
    g.positions_m.push_back(parse_point(reader, fields, 0));
    if (columns.velocity >= 0) g.velocities_m_s.push_back(parse_point(reader, fields, static_cast<std::size_t>(columns.velocity)));
    if (columns.spin >= 0) g.angular_velocities_rad_s.push_back(parse_point(reader, fields, static_cast<std::size_t>(columns.spin)));
  }
  return g;
}

// Legacy VTK, ASCII POLYDATA: the header, then the POINTS section; whatever
// follows it (VERTICES, POINT_DATA...) is ignored.
Points parse_vtk(LineReader& reader) {
  std::string line;
  if (!reader.next_raw(line) || !lower(trim(line)).starts_with("# vtk datafile version"))
    reader.fail("expected the legacy VTK header `# vtk DataFile Version x.x`");
  if (!reader.next_raw(line)) reader.fail("expected a title line after the VTK header");

  line = reader.expect("`ASCII`");
  const std::string encoding = lower(trim(line));
  if (encoding == "binary") reader.fail("binary VTK files are not supported, expected `ASCII`");
  if (encoding != "ascii") reader.fail("expected `ASCII`, found " + backticked(line));

  line = reader.expect("`DATASET POLYDATA`");
  auto fields = split_fields(line, false);
  if (fields.size() != 2 || lower(fields[0]) != "dataset" || lower(fields[1]) != "polydata")
    reader.fail("expected `DATASET POLYDATA`, found " + backticked(line));

  line = reader.expect("`POINTS n float|double`");
  fields = split_fields(line, false);
  const std::string type = fields.size() == 3 ? lower(fields[2]) : "";
  std::size_t count = 0;
  const char* count_end = fields.size() == 3 ? fields[1].data() + fields[1].size() : nullptr;
  if (fields.size() != 3 || lower(fields[0]) != "points" || (type != "float" && type != "double") ||
      std::from_chars(fields[1].data(), count_end, count).ptr != count_end ||
      count > std::numeric_limits<std::size_t>::max() / 3)
    reader.fail("expected `POINTS n float|double`, found " + backticked(line));

  const std::string announced = "the " + std::to_string(3 * count) +
                                " coordinates announced by `POINTS " + std::to_string(count) +
                                "` on line " + std::to_string(reader.line_number());
  std::vector<double> values;
  while (values.size() < 3 * count) {
    if (!reader.next(line))
      reader.fail("file ends after " + std::to_string(values.size()) + " of " + announced);
    for (const auto& field : split_fields(line, false)) {
      if (values.size() == 3 * count) reader.fail("more numbers than " + announced);
      if (!to_double(field) && std::isalpha(static_cast<unsigned char>(field[0])))
        reader.fail("found " + backticked(field) + " after " + std::to_string(values.size()) +
                    " of " + announced);
      values.push_back(parse_number(reader, field));
    }
  }
  Points points;
  for (std::size_t i = 0; i < count; ++i)
    points.emplace_back(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
  return points;
}

void check_length_unit(const std::string& path, double length_unit_m) {
  if (!(length_unit_m > 0.0) || !std::isfinite(length_unit_m))
    throw InputError(path, "",
                     "the length unit must be a positive, finite number of metres, got " +
                         number_text(length_unit_m, 17));
}

void write_points(std::ostream& out, const Points& points, AggregateFormat format) {
  const char* separator = format == AggregateFormat::Xyz ? "," : " ";
  const auto write_point = [&](const Eigen::Vector3d& p) {
    out << p.x() << separator << p.y() << separator << p.z() << '\n';
  };
  switch (format) {
    case AggregateFormat::Mackowski:
      for (const auto& p : points) {
        out << "1. ";
        write_point(p);
      }
      break;
    case AggregateFormat::Vtk:
      out << "# vtk DataFile Version 3.0\n"
          << "sootfit aggregate, coordinates in units of the particle radius\n"
          << "ASCII\nDATASET POLYDATA\nPOINTS " << points.size() << " double\n";
      for (const auto& p : points) write_point(p);
      out << "VERTICES " << points.size() << ' ' << 2 * points.size() << '\n';
      for (std::size_t i = 0; i < points.size(); ++i) out << "1 " << i << '\n';
      break;
    case AggregateFormat::Xyz:
      out << "x,y,z\n";
      for (const auto& p : points) write_point(p);
      break;
  }
}

}  // namespace

AggregateFormat aggregate_format_from_string(const std::string& name, const std::string& file,
                                             const std::string& where) {
  for (const auto format : {AggregateFormat::Mackowski, AggregateFormat::Vtk, AggregateFormat::Xyz})
    if (lower(name) == to_string(format)) return format;
  throw InputError(file, where,
                   "expected an aggregate format `mackowski`, `vtk` or `xyz`, found " + backticked(name));
}

std::string to_string(AggregateFormat format) {
  switch (format) {
    case AggregateFormat::Mackowski: return "mackowski";
    case AggregateFormat::Vtk: return "vtk";
    case AggregateFormat::Xyz: return "xyz";
  }
  return "unknown";
}

AggregateFormat format_from_extension(const std::string& path) {
  const std::string extension = lower(std::filesystem::path(path).extension().string());
  if (extension == ".txt" || extension == ".dat") return AggregateFormat::Mackowski;
  if (extension == ".vtk") return AggregateFormat::Vtk;
  if (extension == ".csv" || extension == ".xyz") return AggregateFormat::Xyz;
  throw InputError(path, "",
                   "cannot tell the aggregate format from the extension " + backticked(extension) +
                       ": expected .txt or .dat (Mackowski), .vtk, .csv or .xyz");
}

AggregateGeometry read_aggregate(const std::string& path, AggregateFormat format,
                                 double length_unit_m) {
  check_length_unit(path, length_unit_m);
  if (const auto problem = limits::text_file_problem(path, limits::kAggregateFile)) throw InputError(path, "", *problem);
  LineReader reader(path, format == AggregateFormat::Xyz);
  AggregateGeometry geometry;
  double radius = 0.0;
  switch (format) {
    case AggregateFormat::Mackowski: geometry.positions_m = parse_mackowski(reader, radius); break;
    case AggregateFormat::Vtk: geometry.positions_m = parse_vtk(reader); break;
    case AggregateFormat::Xyz: geometry = parse_xyz(reader); break;
  }
  if (geometry.positions_m.empty()) reader.fail("no particles found");
  for (auto& p : geometry.positions_m) p *= length_unit_m;
  if (format == AggregateFormat::Mackowski) geometry.sphere_radius_m = radius * length_unit_m;
  return geometry;
}

void write_aggregate(const std::string& path, const AggregateGeometry& geometry,
                     AggregateFormat format, double length_unit_m) {
  check_length_unit(path, length_unit_m);
  if (geometry.positions_m.empty())
    throw std::invalid_argument("write_aggregate " + path + ": the aggregate has no particles");
  Points points;
  for (const auto& p : geometry.positions_m) {
    if (!p.allFinite())
      throw std::invalid_argument("write_aggregate " + path + ": particle " +
                                  std::to_string(points.size()) + " has a non-finite coordinate");
    points.push_back(p / length_unit_m);
  }

  write_file_atomic(path, [&](std::ostream& out) {
    out.imbue(std::locale::classic());
    out << std::setprecision(17);
    write_points(out, points, format);
  });
}

}  // namespace sootfit::io
