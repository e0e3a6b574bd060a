#pragma once
// Force curves as AFM instruments write them (README "Instrument files"):
// JPK .jpk-force and .jpk-force-map archives and JPK text exports, Asylum
// Research .ibw (Igor binary wave 5), NT-MDT Nova text exports and AFM
// Workshop CSV exports. Every reader gives the same structure: one
// InstrumentCurve per curve in the file, in SI units, with the instrument's
// calibration (spring constant, sensitivity) and where each value came from.
//
// Sign conventions, the same for every vendor (each reader converts):
//   - heights are the cantilever base's position, larger = farther from the
//     sample (an approach makes them fall);
//   - the deflection and the force are positive when the tip is pushed away
//     from the sample (compression, repulsion);
//   - the tip-sample separation is height + deflection (afmformats' "tip
//     position"; "height minus deflection" where the deflection is counted
//     positive towards the sample).
//
// Every malformed file throws one sootfit::InputError naming the file, where
// in it (archive member, key, line or byte offset) and what was expected.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace sootfit::io {

// A calibration value and its provenance: "file" (the instrument wrote it),
// or the override that set it ("command line", "fit configuration ...").
struct Calibration {
  std::optional<double> value;
  std::string source;  // empty when there is no value
};

struct InstrumentSegment {
  std::string name;          // "extend", "pause" or "retract"
  std::size_t begin = 0;     // first point (index into the curve's columns)
  std::size_t end = 0;       // one past the last point
  std::optional<double> duration_s;
  std::optional<double> speed_m_s;  // the nominal piezo speed, when the file gives it
};

struct InstrumentCurve {
  std::string file;
  std::string format;        // "JPK force curve", "Asylum Igor binary wave", ...
  std::size_t index = 0;     // the curve's index in the file (a force map's point)

  // One value per point, in the file's order (segment 0 first); a column the
  // file cannot give is empty.
  std::vector<double> time_s;
  std::vector<double> height_piezo_m;     // the piezo's commanded (or calibrated) height
  std::vector<double> height_measured_m;  // the height sensor's
  std::vector<double> deflection_m;
  std::vector<double> force_N;
  std::vector<int> segment;               // index into segments

  std::vector<InstrumentSegment> segments;
  Calibration spring_constant_N_m;
  // m per unit of the deflection signal: m/V for a photodiode voltage (JPK,
  // Asylum's InvOLS, AFM Workshop); m/A for NT-MDT, whose signal is a current in nA.
  Calibration sensitivity_m_V;
  std::string signal_unit = "V";          // the deflection signal's unit

  std::vector<std::pair<std::string, std::string>> metadata;  // date, time, instrument, ...

  // The raw deflection signal (in signal_unit) and the file's own
  // deflection and force, kept so that an override can recompute them.
  std::vector<double> signal;
  std::vector<double> file_deflection_m;
  std::vector<double> file_force_N;

  std::size_t points() const { return segment.size(); }
};

// Overrides of the file's calibration (per curve in a fit configuration, or
// `sootfit curves --spring-constant/--sensitivity`).
struct CalibrationOverrides {
  std::optional<double> spring_constant_N_m;
  std::optional<double> sensitivity_m_V;
  std::string source = "command line";  // what the provenance says
};

// Whether `path` is a file an instrument reader takes (by extension, else by
// content: a zip archive, an Igor wave, a JPK text export, an AFM Workshop
// header, an NT-MDT three-column table); false for the project's own CSV.
bool is_instrument_file(const std::string& path);

// Every curve in the file, calibrated: deflection_m and force_N are computed
// from the signal with the overrides where given, else from the file's own
// conversion. A column that cannot be computed stays empty (see require_force).
std::vector<InstrumentCurve> read_instrument_file(const std::string& path,
                                                  const CalibrationOverrides& overrides = {});

// "JPK .jpk-force, ..." for messages: the formats the readers take.
std::string instrument_formats();

// What the curve lacks to give a force ("no sensitivity (m/V, ...) and no
// spring constant (N/m)"); "" when it has a force column.
std::string missing_calibration(const InstrumentCurve& curve);

// Throws InputError naming the file, the curve and the missing calibration
// (sensitivity, spring constant) unless the curve has a force column.
void require_force(const InstrumentCurve& curve);

}  // namespace sootfit::io
