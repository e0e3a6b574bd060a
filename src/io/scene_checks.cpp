#include "scene_checks.hpp"

#include "sootfit/core/number_text.hpp"

namespace sootfit::io {

namespace {

// The scene key behind a mode of the time-step estimate ("contact normal
// spring" -> contact.normal.k_N_m; dem/time_step.cpp names the modes).
std::string key_of_mode(const std::string& mode) {
  const bool spring = mode.ends_with(" spring");
  const std::string value = spring ? "k_N_m" : "gamma_kg_s";
  if (mode.find("Hamaker") != std::string::npos) return mode.starts_with("substrate") ? "hamaker.substrate.A_J" : "hamaker.particle.A_J";
  if (mode.starts_with("air drag")) return "air_drag.viscosity_Pa_s";
  if (mode.starts_with("neck connector")) return "necks.springs." + value;
  const std::pair<const char*, const char*> blocks[] = {
      {"substrate contact ", "substrate.contact."}, {"tip contact ", "tip.contact."}, {"contact ", "contact."}, {"neck ", "necks.springs."}};
  for (const auto& [prefix, key] : blocks) {
    if (!mode.starts_with(prefix)) continue;
    const std::string rest = mode.substr(std::string(prefix).size());
    return key + rest.substr(0, rest.find(' ')) + "." + value;
  }
  return "particles.density_kg_m3";
}

}  // namespace

void check_above_substrate(const std::vector<dem::Vec3>& x, double radius, double z_m, const JsonObject& aggregate,
                           const JsonObject& substrate, std::vector<std::string>& warnings) {
  std::size_t lowest = 0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (x[i].z() < x[lowest].z()) lowest = i;
  }
  const double overlap = (z_m + radius - x[lowest].z()) / (2.0 * radius);
  const double max_overlap = aggregate.number_or("max_overlap_fraction", 0.1, Range::fraction());
  const std::string what = "particle " + std::to_string(lowest) + " (centre at z = " + number_text(x[lowest].z()) +
                           " m) overlaps the substrate at z = " + number_text(z_m) + " m by " +
                           number_text(100.0 * overlap, 3) + " % of its diameter";
  if (overlap > max_overlap) {
    throw substrate.error("z_m", what + "; at most " + number_text(100.0 * max_overlap, 3) +
                                     " % is allowed (aggregate.max_overlap_fraction): expected every particle centre "
                                     "at least " + number_text(radius * (1.0 - 2.0 * max_overlap)) +
                                     " m above the substrate (check aggregate.lowest_center_z_m)");
  }
  if (overlap > 0.005) warnings.push_back(what);
}

void check_time_step_estimate(const dem::TimeStepEstimate& e, double mass_kg, const JsonObject& root) {
  if (e.non_finite_source.empty() && e.dt_stability_limit_s > 0.0) return;
  const std::string mode = e.non_finite_source.empty() ? e.limit_source : e.non_finite_source;
  const bool spring = mode.ends_with(" spring");
  throw root.error(key_of_mode(mode), "the " + mode + " is out of range for particles of " + number_text(mass_kg) +
                                          " kg: its " + (spring ? "angular frequency sqrt(k/m)" : "damping rate gamma/m") +
                                          " is not a finite number, so no time step can resolve it; expected a " +
                                          (spring ? "stiffness" : "damping") + " many orders of magnitude smaller");
}

}  // namespace sootfit::io
