#include "sootfit/io/instrument/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sootfit/core/errors.hpp"

namespace sootfit::io {
namespace {

constexpr std::size_t kMinBaselinePoints = 10;
constexpr std::size_t kSaturatedRun = 10;  // points held at the maximum
constexpr double kContactNoiseFactor = 5.0;

void fit_line(const std::vector<double>& h, const std::vector<double>& f, std::size_t begin, std::size_t end, Baseline& b) {
  const double n = static_cast<double>(end - begin);
  double mh = 0, mf = 0;
  for (std::size_t i = begin; i < end; ++i) mh += h[i], mf += f[i];
  mh /= n, mf /= n;
  double shh = 0, shf = 0;
  for (std::size_t i = begin; i < end; ++i) shh += (h[i] - mh) * (h[i] - mh), shf += (h[i] - mh) * (f[i] - mf);
  b.slope_N_m = shh > 0 ? shf / shh : 0.0;
  b.offset_N = mf - b.slope_N_m * mh;
  double ss = 0;
  for (std::size_t i = begin; i < end; ++i) ss += std::pow(f[i] - b.offset_N - b.slope_N_m * h[i], 2);
  b.noise_N = std::sqrt(ss / n);
  b.fitted = true;
  b.begin = begin, b.end = end;
  b.from_m = h[begin], b.to_m = h[end - 1];
}

// The last point before the maximum (in [begin, end)) where f - baseline <= 0.
ContactPoint find_contact(const std::vector<double>& h, const std::vector<double>& f, std::size_t begin, std::size_t end,
                          const Baseline& b, std::size_t& peak) {
  const auto corrected = [&](std::size_t i) { return f[i] - b.offset_N - b.slope_N_m * h[i]; };
  peak = begin;
  for (std::size_t i = begin; i < end; ++i)
    if (corrected(i) > corrected(peak)) peak = i;
  ContactPoint c;
  for (std::size_t i = peak + 1; i-- > begin;) {
    if (corrected(i) <= 0.0) {
      c = {true, i, h[i], f[i]};
      break;
    }
  }
  return c;
}

// The longest run of points at the curve's maximum of `y`.
std::size_t run_at_maximum(const std::vector<double>& y) {
  if (y.empty()) return 0;
  const double top = *std::max_element(y.begin(), y.end());
  std::size_t run = 0, best = 0;
  for (double v : y) {
    run = v == top ? run + 1 : 0;
    best = std::max(best, run);
  }
  return best;
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

}  // namespace

const std::vector<double>& default_height(const InstrumentCurve& curve) {
  return curve.height_piezo_m.empty() ? curve.height_measured_m : curve.height_piezo_m;
}

std::vector<double> separation_m(const InstrumentCurve& curve, const std::vector<double>& height) {
  if (curve.deflection_m.size() != height.size()) return {};
  std::vector<double> out(height.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = height[i] + curve.deflection_m[i];
  return out;
}

CurveAnalysis analyse_curve(const InstrumentCurve& curve) {
  CurveAnalysis a;
  a.height_column = curve.height_piezo_m.empty() ? "height_measured_m" : "height_piezo_m";
  const std::vector<double>& h = default_height(curve);
  const std::vector<double>& deflection =
      !curve.signal.empty() ? curve.signal : !curve.deflection_m.empty() ? curve.deflection_m : curve.force_N;
  if (const std::size_t run = run_at_maximum(deflection); run >= kSaturatedRun)
    a.problems.push_back("saturated deflection: the signal stays at its maximum for " + std::to_string(run) +
                         " consecutive points");
  if (curve.force_N.empty()) {
    a.problems.push_back("missing calibration: " + missing_calibration(curve));
    return a;
  }
  if (h.empty()) {
    a.problems.push_back("no height column");
    return a;
  }
  const auto extend = std::find_if(curve.segments.begin(), curve.segments.end(),
                                   [](const InstrumentSegment& s) { return s.name == "extend"; });
  if (extend == curve.segments.end() || extend->end - extend->begin < 2 * kMinBaselinePoints) {
    a.problems.push_back("no approach (extend segment) of at least " + std::to_string(2 * kMinBaselinePoints) + " points");
    return a;
  }
  const std::vector<double>& f = curve.force_N;
  const std::size_t begin = extend->begin, end = extend->end;
  fit_line(h, f, begin, begin + (end - begin) / 2, a.baseline);
  std::size_t peak = begin;
  a.contact = find_contact(h, f, begin, end, a.baseline, peak);
  if (a.contact.found && a.contact.index > begin + kMinBaselinePoints) {
    const std::size_t stop = begin + std::max(kMinBaselinePoints, (a.contact.index - begin) * 9 / 10);
    fit_line(h, f, begin, stop, a.baseline);
    a.contact = find_contact(h, f, begin, end, a.baseline, peak);
  }
  const double rise = f[peak] - a.baseline.offset_N - a.baseline.slope_N_m * h[peak];
  if (!(rise > kContactNoiseFactor * a.baseline.noise_N) || !a.contact.found) {
    a.problems.push_back("no contact: the approach force rises at most " + number(rise) +
                         " N above the baseline, less than 5 times its noise (" + number(a.baseline.noise_N) + " N)");
    a.contact.found = false;
  }
  return a;
}

MeasuredCurve to_measured_curve(const InstrumentCurve& curve, const MeasuredCurveChoice& choice) {
  require_force(curve);
  const auto fail = [&](const std::string& problem) -> void {
    throw InputError(curve.file, "curve " + std::to_string(curve.index), problem);
  };
  MeasuredCurve m;
  m.file = curve.file;
  m.force_column = "force_N";
  std::vector<double> axis;
  if (choice.axis.empty() || choice.axis == "piezo" || choice.axis == "measured") {
    axis = choice.axis == "measured" ? curve.height_measured_m
           : choice.axis == "piezo"  ? curve.height_piezo_m
                                     : default_height(curve);
    m.axis_column = choice.axis == "measured" || curve.height_piezo_m.empty() ? "height_measured_m" : "height_piezo_m";
  } else if (choice.axis == "separation") {
    axis = separation_m(curve, default_height(curve));
    m.axis_column = "separation_m";
  } else if (choice.axis == "time") {
    axis = curve.time_s;
    m.axis_column = "time_s";
    m.axis = CurveAxis::Time;
  } else {
    fail("unknown axis '" + choice.axis + "'; expected piezo, measured, separation or time");
  }
  if (axis.size() != curve.points()) fail("the file gives no " + m.axis_column + " column");
  const CurveAnalysis analysis = choice.subtract_baseline || choice.origin_at_contact ? analyse_curve(curve) : CurveAnalysis{};
  if (choice.subtract_baseline && !analysis.baseline.fitted) fail("no baseline could be fitted (no force or no approach)");
  if (choice.origin_at_contact && !analysis.contact.found) fail("no contact point was found on the approach");
  const std::vector<double>& h = default_height(curve);
  const double origin = m.axis == CurveAxis::Time ? 0.0 : choice.origin_at_contact ? axis[analysis.contact.index] : axis.front();
  for (const InstrumentSegment& s : curve.segments) {
    if (s.name == "pause" || s.begin == s.end) continue;
    CurveSegment seg;
    seg.name = s.name == "extend" ? "approach" : "retract";
    for (std::size_t i = s.begin; i < s.end; ++i) {
      seg.axis.push_back(axis[i] - origin);
      double f = curve.force_N[i];
      if (choice.subtract_baseline) f -= analysis.baseline.offset_N + analysis.baseline.slope_N_m * h[i];
      seg.force_N.push_back(f);
      seg.line.push_back(static_cast<int>(i + 1));
    }
    m.segments.push_back(std::move(seg));
  }
  return m;
}

}  // namespace sootfit::io
