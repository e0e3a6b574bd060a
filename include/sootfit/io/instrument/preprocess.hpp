#pragma once
// Preprocessing of an instrument curve, each step optional and reported
// (README "Instrument files"):
//   - baseline: offset + slope of the force against the height, fitted by
//     least squares on the non-contact part of the approach (first the
//     approach's first half, then again on the approach up to 90 % of the
//     way to the contact point); the range used is reported;
//   - contact point: the last point before the approach's force maximum at
//     which the baseline-corrected force is at or below zero;
//   - separation axis: height + deflection (instrument_curve.hpp's signs);
//   - segment selection: the approach (extend) or the retract segment.
// analyse_curve also says why a curve cannot be fitted: no force
// (sensitivity or spring constant missing), no contact, saturated deflection.
#include <string>
#include <vector>

#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/measured_curve.hpp"

namespace sootfit::io {

struct Baseline {
  bool fitted = false;
  double offset_N = 0.0;
  double slope_N_m = 0.0;        // N per m of height
  std::size_t begin = 0, end = 0;  // the points fitted, [begin, end)
  double from_m = 0.0, to_m = 0.0;  // their heights
  double noise_N = 0.0;          // RMS of the fit's residuals
};

struct ContactPoint {
  bool found = false;
  std::size_t index = 0;
  double height_m = 0.0;
  double force_N = 0.0;  // the measured force there
};

inline constexpr const char* kBaselineMethod =
    "offset + slope fitted by least squares to the force against the height on the approach before contact "
    "(its first half, then again up to 90 % of the way to the contact point)";
inline constexpr const char* kContactMethod =
    "the last approach point before the force maximum where the baseline-corrected force is at or below zero";

struct CurveAnalysis {
  std::string height_column;       // "height_piezo_m" or "height_measured_m": the baseline's axis
  Baseline baseline;
  ContactPoint contact;
  std::vector<std::string> problems;  // empty: the curve can be fitted
};

CurveAnalysis analyse_curve(const InstrumentCurve& curve);

// The height axis: the piezo's where the file gives it, else the sensor's.
const std::vector<double>& default_height(const InstrumentCurve& curve);
// height + deflection, point by point; empty without a deflection.
std::vector<double> separation_m(const InstrumentCurve& curve, const std::vector<double>& height);

// How an instrument curve becomes the fitter's measured curve.
struct MeasuredCurveChoice {
  std::string axis;                // "" (piezo height, else measured), "piezo", "measured", "separation", "time"
  bool subtract_baseline = false;  // force minus the fitted baseline
  bool origin_at_contact = false;  // the axis counted from the contact point (else from the first point)
};

// Segments "approach" (extend) and "retract" (pauses left out); the
// displacement axis relative to its origin; needs a force (require_force).
// Throws InputError naming the file and curve when a choice cannot be met.
MeasuredCurve to_measured_curve(const InstrumentCurve& curve, const MeasuredCurveChoice& choice);

}  // namespace sootfit::io
