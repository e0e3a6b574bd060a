#pragma once
// The format readers behind read_instrument_file (registry.cpp), one file
// each. They fill the columns they can and the file's calibration; the
// deflection and force are computed afterwards (calibration.cpp).
#include <optional>
#include <string>
#include <vector>

#include "sootfit/io/instrument/instrument_curve.hpp"

namespace sootfit::io::instrument {

std::vector<InstrumentCurve> read_jpk_force(const std::string& path);      // .jpk-force (zip)
std::vector<InstrumentCurve> read_jpk_force_map(const std::string& path);  // .jpk-force-map (zip)
std::vector<InstrumentCurve> read_jpk_text(const std::string& path, const std::string& text);
std::vector<InstrumentCurve> read_igor_ibw(const std::string& path, const std::string& bytes);
std::vector<InstrumentCurve> read_ntmdt_text(const std::string& path, const std::string& text);
std::vector<InstrumentCurve> read_afm_workshop(const std::string& path, const std::string& text);
std::vector<InstrumentCurve> read_nanoscope_text(const std::string& path, const std::string& text);
bool looks_like_nanoscope(const std::string& text);  // a Defl_<unit>_Ex/_Rt column in a header row

// Applies the overrides and computes deflection_m and force_N (calibration.cpp).
void calibrate(InstrumentCurve& curve, const CalibrationOverrides& overrides);

// Appends a segment of `points` points named `name` to the curve's segment list and labels.
void add_segment(InstrumentCurve& curve, InstrumentSegment segment);

// A column gathered segment by segment: kept only if every segment gave it.
struct SegmentedColumn {
  std::vector<double> values;
  bool complete = true;
  void add(const std::optional<std::vector<double>>& part) {
    if (!part) complete = false;
    else if (complete) values.insert(values.end(), part->begin(), part->end());
  }
  std::vector<double> take() { return complete ? std::move(values) : std::vector<double>{}; }
};

// The columns of a curve gathered segment by segment, stored into it at the end.
struct CurveColumns {
  SegmentedColumn piezo, measured, signal, deflection, force, time;
  void store(InstrumentCurve& curve) {
    curve.height_piezo_m = piezo.take();
    curve.height_measured_m = measured.take();
    curve.signal = signal.take();
    curve.file_deflection_m = deflection.take();
    curve.file_force_N = force.take();
    curve.time_s = time.take();
  }
};

// "h:mm:ss AM/PM" as "hh:mm:ss" (24 hours); anything else unchanged.
std::string time_24h(const std::string& text);

}  // namespace sootfit::io::instrument
