#include "sootfit/fit/features.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sootfit::fit {

namespace {

// One feature: its name on a displacement axis and on a time axis, and the
// default scale of its residual, sigma = max(relative |measured|,
// noise_multiple noise, floor), the floor in the unit of the name.
struct FeatureRule {
  std::string displacement;
  std::string time;
  double relative;
  double noise_multiple;
  double floor_displacement;
  double floor_time;
};

// The floors on a time axis. The time-axis curves sootfit fits are its own
// simulations: sampled every 1.6e-11 s (data/curves/README.md) to 6e-11 s
// (the published run), with detachments of about 1e-8 s and impulses of about
// 1e-18 N s. A duration is not resolved more finely than a few samples:
// 1e-10 s, which is also 0.025-2 nm of travel at the scenes' tip speeds
// (0.25-20 m/s), the order of the 1 nm floor of the distance. The impulse
// floor is those curves' noise level, 1e-11 N, over that time: 1e-21 N s.
// A rupture count is known to one rupture; a rupture density to one rupture
// per micrometre of retraction (the measured and simulated retractions are
// about 1 um long), on a time axis to one per 1e-8 s (100 per microsecond).
// The drop quantiles and the largest drop have the scales of the mean drop.
const std::vector<FeatureRule>& name_table() {
  static const std::vector<FeatureRule> table = {
      {"max_compression_force_N", "max_compression_force_N", 0.05, 2.0, 0.0, 0.0},
      {"max_pull_force_N", "max_pull_force_N", 0.05, 2.0, 0.0, 0.0},
      {"rupture_count", "rupture_count", 0.0, 0.0, 1.0, 1.0},
      {"mean_rupture_drop_N", "mean_rupture_drop_N", 0.1, 2.0, 0.0, 0.0},
      {"rupture_drop_q10_N", "rupture_drop_q10_N", 0.1, 2.0, 0.0, 0.0},
      {"rupture_drop_q50_N", "rupture_drop_q50_N", 0.1, 2.0, 0.0, 0.0},
      {"rupture_drop_q90_N", "rupture_drop_q90_N", 0.1, 2.0, 0.0, 0.0},
      {"max_rupture_drop_N", "max_rupture_drop_N", 0.1, 2.0, 0.0, 0.0},
      {"ruptures_per_um", "ruptures_per_us", 0.1, 0.0, 1.0, 100.0},
      {"work_of_detachment_J", "impulse_of_detachment_N_s", 0.1, 0.0, 1e-21, 1e-21},
      {"detachment_distance_m", "detachment_duration_s", 0.05, 0.0, 1e-9, 1e-10}};
  return table;
}

const std::string& name_on(AxisMapping axis, const FeatureRule& names) {
  return axis == AxisMapping::Time ? names.time : names.displacement;
}

std::vector<std::string> names_on(AxisMapping axis) {
  std::vector<std::string> out;
  for (const FeatureRule& names : name_table()) out.push_back(name_on(axis, names));
  return out;
}

// Integral of the pull force max(-f, 0) over the axis, by trapezoids.
double pull_integral(const std::vector<double>& x, const std::vector<double>& f) {
  double sum = 0.0;
  for (std::size_t i = 1; i < f.size(); ++i) {
    sum += 0.5 * (std::max(-f[i], 0.0) + std::max(-f[i - 1], 0.0)) * std::abs(x[i] - x[i - 1]);
  }
  return sum;
}

}  // namespace

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double at = q * static_cast<double>(values.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(at));
  const std::size_t j = std::min(i + 1, values.size() - 1);
  return values[i] + (at - static_cast<double>(i)) * (values[j] - values[i]);
}

const std::vector<std::string>& feature_names(AxisMapping axis) {
  static const std::vector<std::string> displacement = names_on(AxisMapping::Displacement);
  static const std::vector<std::string> time = names_on(AxisMapping::Time);
  return axis == AxisMapping::Time ? time : displacement;
}

std::string feature_name_on(AxisMapping axis, const std::string& name) {
  for (const FeatureRule& names : name_table()) {
    if (names.displacement == name || names.time == name) return name_on(axis, names);
  }
  return "";
}

FeatureMarks feature_marks(const std::vector<double>& f, double threshold) {
  FeatureMarks m;
  const std::size_t n = f.size();
  std::size_t low = 0;  // index of the running minimum since the last rupture
  for (std::size_t i = 1; i < n; ++i) {
    if (f[i] < f[low]) low = i;
    if (f[low] < -threshold && f[i] - f[low] > threshold) {
      // The climb goes on to its highest point before the force falls back
      // by more than the threshold: dips smaller than that (noise on a
      // measured curve, ringing on a simulated one) do not split a rise.
      std::size_t top = i;
      for (std::size_t j = i + 1; j < n && f[j] >= f[top] - threshold; ++j) {
        if (f[j] >= f[top]) top = j;
      }
      m.ruptures.push_back({low, top});
      low = top;
      i = top;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (f[i] < f[m.max_pull]) m.max_pull = i;
    if (!m.pulls && f[i] < 0.0) {
      m.pulls = true;
      m.detachment_first = m.detachment_last = i;
    }
    if (m.pulls && -f[i] > threshold) m.detachment_last = i;
  }
  return m;
}

std::map<std::string, double> curve_features(const std::vector<double>& x, const std::vector<double>& f,
                                             double threshold, AxisMapping mapping) {
  std::map<std::string, double> out;
  const std::size_t n = f.size();
  out["max_compression_force_N"] = n ? std::max(0.0, *std::max_element(f.begin(), f.end())) : 0.0;
  out["max_pull_force_N"] = n ? std::max(0.0, -*std::min_element(f.begin(), f.end())) : 0.0;

  // A rupture is the full rise from its pulling minimum to the next top.
  const FeatureMarks marks = feature_marks(f, threshold);
  std::vector<double> drops;
  double drop_sum = 0.0;
  for (const FeatureMarks::Rupture& r : marks.ruptures) {
    drops.push_back(f[r.top] - f[r.low]);
    drop_sum += drops.back();
  }
  const int ruptures = static_cast<int>(marks.ruptures.size());
  out["rupture_count"] = ruptures;
  out["mean_rupture_drop_N"] = ruptures ? drop_sum / ruptures : 0.0;
  out["rupture_drop_q10_N"] = quantile(drops, 0.1);
  out["rupture_drop_q50_N"] = quantile(drops, 0.5);
  out["rupture_drop_q90_N"] = quantile(drops, 0.9);
  out["max_rupture_drop_N"] = drops.empty() ? 0.0 : *std::max_element(drops.begin(), drops.end());
  // Per micrometre of the curve's axis span (per microsecond on a time axis).
  const double span = n > 1 ? std::abs(x.back() - x.front()) : 0.0;
  out[feature_name_on(mapping, "ruptures_per_um")] = span > 0.0 ? ruptures / (span / 1e-6) : 0.0;

  // One computation on either axis; the names say what it holds there.
  out[feature_name_on(mapping, "work_of_detachment_J")] = pull_integral(x, f);
  out[feature_name_on(mapping, "detachment_distance_m")] =
      marks.pulls ? std::abs(x[marks.detachment_last] - x[marks.detachment_first]) : 0.0;
  return out;
}

double default_feature_sigma(const std::string& name, double measured, double noise) {
  for (const FeatureRule& rule : name_table()) {
    if (name != rule.displacement && name != rule.time) continue;
    const double floor = name == rule.time ? rule.floor_time : rule.floor_displacement;
    return std::max({rule.relative * std::abs(measured), rule.noise_multiple * noise, floor});
  }
  throw std::invalid_argument("default_feature_sigma: no feature is called '" + name + "'");
}

}  // namespace sootfit::fit
