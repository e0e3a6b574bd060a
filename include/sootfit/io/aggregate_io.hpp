#pragma once
// Readers and writers for aggregate geometries (particle centres).
//
// Formats:
//   Mackowski  text, one particle per line `1.  x y z`; the first column is the
//              particle radius in units of R (always 1), coordinates in units of R.
//   Vtk        legacy VTK POLYDATA, ASCII; the POINTS section, in units of R.
//   Xyz        header line `x,y,z` (names may carry a length unit: `x_nm`, `x[um]`;
//              any other unit, such as `x_furlong`, is refused), then
//              one particle per line, comma or whitespace separated; `#` starts a
//              comment line. The unit is whatever the caller says it is.
//
// Every malformed file throws one sootfit::InputError naming the file and the
// line, and saying what was expected.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sootfit::io {

enum class AggregateFormat { Mackowski, Vtk, Xyz };

// "mackowski", "vtk" or "xyz" (case-insensitive). Anything else throws
// InputError(file, where, ...): pass where the name came from, e.g. the
// configuration file and its key.
AggregateFormat aggregate_format_from_string(const std::string& name,
                                             const std::string& file = "",
                                             const std::string& where = "");
std::string to_string(AggregateFormat format);  // the name accepted above

// .txt/.dat -> Mackowski, .vtk -> Vtk, .csv/.xyz -> Xyz (case-insensitive);
// any other extension throws InputError naming the path.
AggregateFormat format_from_extension(const std::string& path);

struct AggregateGeometry {
  std::vector<Eigen::Vector3d> positions_m;  // particle centres, metres
  // Mackowski files only: the radius of their spheres (the first column, one
  // value for all), metres. The scene reader checks it against its R.
  std::optional<double> sphere_radius_m = std::nullopt;
  // xyz files only, when their header has the columns (SI, whatever the
  // length unit of the positions): each particle's initial velocity
  // `vx_m_s,vy_m_s,vz_m_s` and spin `wx_rad_s,wy_rad_s,wz_rad_s`. Empty otherwise.
  std::vector<Eigen::Vector3d> velocities_m_s = {};
  std::vector<Eigen::Vector3d> angular_velocities_rad_s = {};
};

// length_unit_m: how many metres one file unit is (R in metres for Mackowski
// and VTK files, e.g. 1e-9 for an xyz file in nm). Must be positive and finite,
// otherwise InputError. A file without any particle is an InputError.
AggregateGeometry read_aggregate(const std::string& path, AggregateFormat format,
                                 double length_unit_m);

// Writes positions_m / length_unit_m with 17 significant digits, to
// `path + ".tmp"` first and then renamed onto path, so an interrupted write
// never leaves a partial file. Reading the file back with the same unit gives
// bitwise-identical positions when the unit is a power of two (1 included);
// for other units the division and the multiplication each round, so the
// positions come back within one ulp.
// Throws InputError for a bad length unit, std::invalid_argument for an empty
// geometry or a non-finite coordinate, std::runtime_error when the file cannot
// be written.
void write_aggregate(const std::string& path, const AggregateGeometry& geometry,
                     AggregateFormat format, double length_unit_m);

}  // namespace sootfit::io
