#pragma once
// Reader for measured AFM force curves as instruments export them: a text
// table with a header line, one point per line.
//
//   - An optional UTF-8 byte-order mark; `#` comment lines and blank lines are
//     skipped; CRLF line ends are accepted.
//   - Cells are separated by `,` or `;` or tabs (the first of these found in the
//     header line), else by runs of whitespace.
//   - Header cells carry their unit: `time_s`, `t [ms]`, `t (ms)`, `F [nN]`,
//     `z_um`, or a bare unit (`um`, `nN`). Or the line after the header is a
//     units row (`s,um,nN`): no numbers, at least one recognised unit.
//   - Units: time s ms us µs ns; length m mm um µm nm pm; force N mN uN µN nN pN.
//     Values are converted to SI.
//   - An optional segment column holds approach/extend/trace or
//     retract/retraction/retrace (any case); consecutive points with the same
//     value form one segment.
//
// Every malformed file throws one sootfit::InputError naming the file and the
// line (and the column, when one cell is at fault).
#include <string>
#include <vector>

namespace sootfit::io {

enum class CurveAxis { Time, Displacement };

struct CurveSegment {
  std::string name;             // "approach", "retract", or "all" (one monotonic sweep)
  std::vector<double> axis;     // s or m; strictly monotonic within the segment
  std::vector<double> force_N;  // newtons
  std::vector<int> line;        // the source line (1-based) of each point
};

struct MeasuredCurve {
  std::string file;
  CurveAxis axis = CurveAxis::Displacement;
  std::string axis_column;   // header cells as written, e.g. "t [ms]"
  std::string force_column;
  std::vector<CurveSegment> segments;  // in file order
};

struct CurveReadOptions {
  // Header names (the whole cell, or the name without its unit, any case).
  std::string axis_column;     // empty: the first column whose unit is a time or a length
  std::string force_column;    // empty: the first column whose unit is a force
  std::string segment_column;  // empty: a column named "segment" if present
  // Without a segment column, a non-monotonic axis is split at its turning
  // point (the extremum farthest from the first value) into "approach" (up to
  // and including the turning point) and "retract"; each must be strictly
  // monotonic. If false, a non-monotonic axis is an error.
  bool split_at_turning_point = true;
};

MeasuredCurve read_measured_curve(const std::string& path, const CurveReadOptions& options = {});

}  // namespace sootfit::io
