// The deflection and force of a curve from its signal, the file's own
// conversion and the overrides; the provenance of each calibration value.
#include <cstdio>

#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

std::vector<double> scaled(const std::vector<double>& values, double factor) {
  std::vector<double> out(values);
  for (double& v : out) v *= factor;
  return out;
}

void apply(Calibration& c, const std::optional<double>& override_value, const std::string& source) {
  if (override_value) c = {override_value, source};
}

}  // namespace

void add_segment(InstrumentCurve& curve, InstrumentSegment segment) {
  const std::size_t length = segment.end;
  segment.begin = curve.segment.size();
  segment.end = segment.begin + length;
  curve.segment.insert(curve.segment.end(), length, static_cast<int>(curve.segments.size()));
  curve.segments.push_back(segment);
}

std::string time_24h(const std::string& text) {
  int h = 0, m = 0, s = 0;
  char half[3] = {};
  // At most "hh:mm:ss AM": no number sscanf could overflow.
  if (text.size() > 11 || std::sscanf(text.c_str(), "%2d:%2d:%2d %2s", &h, &m, &s, half) != 4 || h < 1 || h > 12)
    return text;
  const std::string ampm(half);
  if (ampm != "AM" && ampm != "PM") return text;
  h = h % 12 + (ampm == "PM" ? 12 : 0);
  char out[16];
  std::snprintf(out, sizeof out, "%02d:%02d:%02d", h, m, s);
  return out;
}

void calibrate(InstrumentCurve& curve, const CalibrationOverrides& overrides) {
  const Calibration file_sensitivity = curve.sensitivity_m_V;
  const Calibration file_spring = curve.spring_constant_N_m;
  apply(curve.sensitivity_m_V, overrides.sensitivity_m_V, overrides.source);
  apply(curve.spring_constant_N_m, overrides.spring_constant_N_m, overrides.source);
  const auto& sensitivity = curve.sensitivity_m_V.value;
  const auto& spring = curve.spring_constant_N_m.value;
  const bool new_sensitivity = overrides.sensitivity_m_V.has_value();
  const bool new_spring = overrides.spring_constant_N_m.has_value();

  curve.deflection_m.clear();
  if (!curve.file_deflection_m.empty() && !new_sensitivity) {
    curve.deflection_m = curve.file_deflection_m;
  } else if (!curve.signal.empty() && sensitivity) {
    curve.deflection_m = scaled(curve.signal, *sensitivity);
  } else if (!curve.file_deflection_m.empty() && file_sensitivity.value && *file_sensitivity.value != 0.0) {
    curve.deflection_m = scaled(curve.file_deflection_m, *sensitivity / *file_sensitivity.value);
  } else if (!curve.file_force_N.empty() && file_spring.value && *file_spring.value != 0.0) {
    curve.deflection_m = scaled(curve.file_force_N, 1.0 / *file_spring.value);
  }

  curve.force_N.clear();
  if (!curve.file_force_N.empty() && !new_sensitivity && !new_spring) {
    curve.force_N = curve.file_force_N;
  } else if (!curve.deflection_m.empty() && spring) {
    curve.force_N = scaled(curve.deflection_m, *spring);
  } else if (!curve.file_force_N.empty() && !new_spring) {
    curve.force_N = curve.file_force_N;  // a force the file gives, whatever the sensitivity
  }
}

}  // namespace sootfit::io::instrument

namespace sootfit::io {

std::string missing_calibration(const InstrumentCurve& curve) {
  if (!curve.force_N.empty()) return "";
  std::string missing;
  if (curve.deflection_m.empty() && !curve.sensitivity_m_V.value)
    missing = "no sensitivity (m/" + curve.signal_unit + ", to turn the deflection signal into metres)";
  if (!curve.spring_constant_N_m.value)
    missing += std::string(missing.empty() ? "no" : " and no") + " spring constant (N/m)";
  return missing.empty() ? "no force and no deflection signal" : missing;
}

void require_force(const InstrumentCurve& curve) {
  const std::string missing = missing_calibration(curve);
  if (missing.empty()) return;
  throw InputError(curve.file, "curve " + std::to_string(curve.index),
                   "cannot give a force: the file has " + missing +
                       "; give sensitivity_m_V and spring_constant_N_m in the fit configuration's curve, or "
                       "--sensitivity and --spring-constant on the command line");
}

}  // namespace sootfit::io
