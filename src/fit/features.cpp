#include "sootfit/fit/features.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::fit {

const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> names = {"max_compression_force_N", "max_pull_force_N",
                                                 "rupture_count",           "mean_rupture_drop_N",
                                                 "work_of_detachment_J",    "detachment_distance_m"};
  return names;
}

std::map<std::string, double> curve_features(const std::vector<double>& x, const std::vector<double>& f,
                                             double threshold) {
  std::map<std::string, double> out;
  const std::size_t n = f.size();
  out["max_compression_force_N"] = n ? std::max(0.0, *std::max_element(f.begin(), f.end())) : 0.0;
  out["max_pull_force_N"] = n ? std::max(0.0, -*std::min_element(f.begin(), f.end())) : 0.0;

  int ruptures = 0;
  double drop_sum = 0.0;
  std::size_t low = 0;  // index of the running minimum since the last rupture
  for (std::size_t i = 1; i < n; ++i) {
    if (f[i] < f[low]) low = i;
    if (f[low] < -threshold && f[i] - f[low] > threshold) {
      std::size_t top = i;
      while (top + 1 < n && f[top + 1] >= f[top]) ++top;
      ++ruptures;
      drop_sum += f[top] - f[low];
      low = top;
      i = top;
    }
  }
  out["rupture_count"] = ruptures;
  out["mean_rupture_drop_N"] = ruptures ? drop_sum / ruptures : 0.0;

  double work = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    work += 0.5 * (std::max(-f[i], 0.0) + std::max(-f[i - 1], 0.0)) * std::abs(x[i] - x[i - 1]);
  }
  out["work_of_detachment_J"] = work;

  double first = 0.0, last = 0.0;
  bool pulling = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!pulling && f[i] < 0.0) {
      pulling = true;
      first = last = x[i];
    }
    if (pulling && -f[i] > threshold) last = x[i];
  }
  out["detachment_distance_m"] = std::abs(last - first);
  return out;
}

double default_feature_sigma(const std::string& name, double measured, double noise) {
  const double m = std::abs(measured);
  if (name == "rupture_count") return 1.0;
  if (name == "max_compression_force_N" || name == "max_pull_force_N") return std::max(2.0 * noise, 0.05 * m);
  if (name == "mean_rupture_drop_N") return std::max(2.0 * noise, 0.1 * m);
  if (name == "work_of_detachment_J") return std::max(0.1 * m, 1e-21);
  return std::max(0.05 * m, 1e-9);  // detachment distance
}

}  // namespace sootfit::fit
