#include "sootfit/fit/parameter_hints.hpp"

#include <algorithm>
#include <regex>
#include <vector>

#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

namespace {

using nlohmann::json;

// Keys the scene reads only when another key has a given value.
struct ModeKey {
  std::string key, mode_key, mode_value;
};
const std::vector<ModeKey>& mode_keys() {
  static const std::vector<ModeKey> table = {
      {"cantilever.k_c_N_m", "cantilever.mode", "coupled"},
      {"cantilever.f0_Hz", "cantilever.mode", "filter\" or \"coupled"},
      {"cantilever.omega0_rad_s", "cantilever.mode", "filter\" or \"coupled"},
      {"cantilever.damping_ratio", "cantilever.mode", "filter\" or \"coupled"},
      {"cantilever.quality_factor", "cantilever.mode", "filter\" or \"coupled"},
      {"necks.e_crit.value_J", "necks.e_crit.distribution", "constant"},
      {"necks.e_crit.mean_J", "necks.e_crit.distribution", "normal"},
      {"necks.e_crit.stddev_J", "necks.e_crit.distribution", "normal"},
  };
  return table;
}

// Every dotted key of a number in the document.
void number_keys(const json& j, const std::string& prefix, std::vector<std::string>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) number_keys(v, prefix.empty() ? k : prefix + "." + k, out);
  } else if (j.is_number_float() || (j.is_number() && !j.is_number_integer())) {
    out.push_back(prefix);
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string mode_hint(const json& scene, const std::string& name) {
  for (const ModeKey& m : mode_keys()) {
    if (m.key != name) continue;
    const json* mode = io::find_dotted(scene, m.mode_key);
    std::string current = "not set";
    if (mode && mode->is_string()) {
      current = '"';  // built in steps: gcc 12 warns (-Wrestrict, falsely) on "\"" + string
      current += mode->get<std::string>();
      current += '"';
    }
    return name + " is read only with " + m.mode_key + " \"" + m.mode_value + "\" (this scene's is " + current +
           "); set both with the top-level scene_overrides";
  }
  return "";
}

}  // namespace

std::string unknown_parameter_hint(const json& scene, const std::string& name) {
  static const std::regex offset(R"(curves\.(\d+)\.offset_m)");
  std::smatch m;
  if (std::regex_match(name, m, offset)) {
    return "the offset of curve " + m[1].str() + " is fitted with \"fit_offset\" on that curve, not under parameters "
           "(fits/README.md)";
  }
  if (std::string hint = mode_hint(scene, name); !hint.empty()) return hint;
  std::vector<std::string> keys;
  number_keys(scene, "", keys);
  const std::size_t tolerance = std::max<std::size_t>(3, name.size() / 5);
  std::vector<std::pair<std::size_t, std::string>> close;
  for (const std::string& k : keys) {
    const std::size_t d = edit_distance(name, k);
    if (d <= tolerance) close.emplace_back(d, k);
  }
  std::stable_sort(close.begin(), close.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (close.empty()) return "";
  std::string text = "did you mean ";
  for (std::size_t i = 0; i < close.size() && i < 3 && close[i].first == close.front().first; ++i) {
    text += (i ? " or " : "") + close[i].second;  // the nearest names only
  }
  return text + "?";
}

}  // namespace sootfit::fit
