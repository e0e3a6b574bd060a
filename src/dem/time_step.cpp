#include "sootfit/dem/time_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "sootfit/dem/air_drag.hpp"

namespace sootfit::dem {

namespace {

// Effective inverse masses (in units of 1/m, split into the share of the
// translation and of the rotation) of the modes of a pair of equal spheres
// and of a sphere on an immovable body. I = 2/5 m R^2, so a torque through
// lever R acts on R^2/I = 2.5/m.
// The total is kept as written, so that the limit is the same number it was
// before the split was recorded.
struct ModeMass {
  double total, translation, rotation;
};
struct InverseMass {
  ModeMass normal, sliding, rotation;
};
constexpr InverseMass kPair{{2.0, 2.0, 0.0}, {2.0 + 5.0, 2.0, 5.0}, {5.0, 0.0, 5.0}};
constexpr InverseMass kWall{{1.0, 1.0, 0.0}, {1.0 + 2.5, 1.0, 2.5}, {2.5, 0.0, 2.5}};

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Largest stable step of one spring-dashpot mode.
double mode_limit(double omega, double rate) {
  if (omega <= 0.0) return rate > 0.0 ? 2.0 / rate : kInfinity;
  return (std::sqrt(rate * rate + 4.0 * omega * omega) - rate) / (omega * omega);
}

struct Tracker {
  TimeStepEstimate& e;
  double inv_m;
  double limit = kInfinity;

  void mode(double k, double gamma, ModeMass im, const std::string& what) {
    if (k <= 0.0 && gamma <= 0.0) return;
    e.modes.push_back({k, gamma, im.translation * inv_m, im.rotation * inv_m});
    const double inv_mass = im.total;
    const double omega = std::sqrt(std::max(k, 0.0) * inv_mass * inv_m);
    const double rate = gamma * inv_mass * inv_m;
    if (e.non_finite_source.empty() && !(std::isfinite(omega) && std::isfinite(rate))) {
      e.non_finite_source = what + (std::isfinite(omega) ? " damping" : " spring");
    }
    if (omega > e.omega_max_rad_s) {
      e.omega_max_rad_s = omega;
      e.omega_source = what + " spring";
    }
    if (rate > e.damping_rate_max_1_s) {
      e.damping_rate_max_1_s = rate;
      e.damping_source = what + " damping";
    }
    const double dt = mode_limit(omega, rate);
    if (dt < limit) {
      limit = dt;
      e.limit_source = what + (k > 0.0 && gamma > 0.0 ? " spring and damping" : k > 0.0 ? " spring" : " damping");
    }
  }
  void contact(const ContactParams& p, const InverseMass& im, const std::string& who) {
    mode(p.k_n, p.gamma_n, im.normal, who + " normal");
    mode(p.sliding.k, p.sliding.gamma, im.sliding, who + " sliding");
    mode(p.rolling.k, p.rolling.gamma, im.rotation, who + " rolling");
    mode(p.torsion.k, p.torsion.gamma, im.rotation, who + " torsion");
  }
  // The slope of the Hamaker force at h0, where it is steepest.
  void hamaker(const HamakerLaw& law, double radius, ModeMass inv_mass, const std::string& who) {
    if (!law.enabled()) return;
    const double h = law.h0_m, dh = 1e-4 * law.h0_m;
    const double slope = (law.unsaturated_attraction(radius, h) - law.unsaturated_attraction(radius, h + dh)) / dh;
    mode(slope, 0.0, inv_mass, who + " Hamaker");
  }
};

double crowding_factor(int coordination) {
  return coordination >= 2 ? 0.85 / std::sqrt(static_cast<double>(coordination)) : 1.0;
}

int max_neck_degree(const std::vector<Neck>& necks) {
  std::map<int, int> degree;
  int best = 0;
  for (const Neck& n : necks) best = std::max({best, ++degree[n.i], ++degree[n.j]});
  return best;
}

}  // namespace

TimeStepEstimate estimate_time_step(const SimulationSpec& spec) {
  TimeStepEstimate e;
  const double R = spec.particles.radius_m;
  Tracker t{e, 1.0 / spec.particles.mass_kg()};
  if (spec.contact) t.contact(*spec.contact, kPair, "contact");
  if (spec.hamaker) {
    HamakerLaw pair = *spec.hamaker;
    pair.geometry = HamakerGeometry::SphereSphere;
    t.hamaker(pair, R, kPair.normal, "particle");
  }
  if (spec.substrate) {
    if (spec.substrate->contact) t.contact(*spec.substrate->contact, kWall, "substrate contact");
    if (spec.substrate->hamaker) {
      HamakerLaw plane = *spec.substrate->hamaker;
      plane.geometry = HamakerGeometry::SpherePlane;
      t.hamaker(plane, R, kWall.normal, "substrate");
    }
  }
  for (const SurfaceContact& surface : spec.other_surfaces) {
    // A movable body adds its inverse mass to the particle's (in units of 1/m).
    const double extra = surface.body_mass_kg > 0.0 ? spec.particles.mass_kg() / surface.body_mass_kg : 0.0;
    const InverseMass im{{kWall.normal.total + extra, kWall.normal.translation + extra, 0.0},
                         {kWall.sliding.total + extra, kWall.sliding.translation + extra, kWall.sliding.rotation},
                         kWall.rotation};
    t.contact(surface.contact, im, surface.name + " contact");
  }
  if (spec.air_drag) {
    // Pure damping of each sphere's velocity and (through lever R) spin.
    const AirDrag drag(*spec.air_drag, R);
    t.mode(0.0, drag.translational_coefficient_kg_s(), {1.0, 1.0, 0.0}, "air drag (translation)");
    t.mode(0.0, drag.rotational_coefficient_kg_m2_s() / (R * R), {2.5, 0.0, 2.5}, "air drag (rotation)");
  }
  if (spec.necks && !spec.necks->necks.empty()) {
    const ContactParams& b = spec.necks->params.bonded;
    if (spec.necks->params.model == NeckModelKind::BondedContact) {
      t.contact(b, kPair, "neck");
    } else {
      // Five springs and dashpots in parallel in stretching (5k); bending
      // about a side axis stores 3/2 k R^2 theta^2, i.e. torque 3 k R^2 per radian.
      t.mode(5.0 * b.k_n, 5.0 * b.gamma_n, kPair.normal, "neck connector (stretching)");
      t.mode(3.0 * b.k_n, 3.0 * b.gamma_n, kPair.rotation, "neck connector (bending)");
    }
    e.coordination = max_neck_degree(spec.necks->necks);
  }
  const double crowding = crowding_factor(e.coordination);
  e.dt_stability_limit_s = t.limit * crowding;
  if (crowding < 1.0) e.limit_source += " (" + std::to_string(e.coordination) + " necks on one particle)";
  const double by_accuracy = e.omega_max_rad_s > 0 ? kAccuracyOmegaDt / e.omega_max_rad_s : kInfinity;
  e.dt_recommended_s = std::min(by_accuracy, kRecommendedFractionOfLimit * e.dt_stability_limit_s);
  return e;
}

double stability_limit_s(const TimeStepEstimate& e, const InertiaScale& scale) {
  double limit = kInfinity;
  for (const StepMode& m : e.modes) {
    const double inv_mass = m.inv_translation_1_kg / scale.mass + m.inv_rotation_1_kg / scale.inertia;
    limit = std::min(limit, mode_limit(std::sqrt(m.k * inv_mass), m.gamma * inv_mass));
  }
  return limit * crowding_factor(e.coordination);
}

namespace {

// Smallest factor c >= 1 for which `stable(c)` holds (stable is monotone in c),
// to within 1 %; `stable` must hold for some c below 1e12.
template <class Stable>
double smallest_stable_factor(Stable stable) {
  if (stable(1.0)) return 1.0;
  double lo = 1.0, hi = 2.0;
  while (!stable(hi) && hi < 1e12) lo = hi, hi *= 2.0;
  while (hi > 1.01 * lo) {
    const double mid = std::sqrt(lo * hi);
    (stable(mid) ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace

InertiaScale inertia_scale_for(const TimeStepEstimate& e, double dt_s) {
  constexpr double kLarge = 1e300;
  auto stable = [&](double mass, double inertia) { return stability_limit_s(e, {mass, inertia}) >= dt_s; };
  // Translation and rotation apart (each with the other frozen), then both by one factor for the modes they share.
  InertiaScale s;
  s.mass = smallest_stable_factor([&](double c) { return stable(c, kLarge); });
  s.inertia = smallest_stable_factor([&](double c) { return stable(kLarge, c); });
  const double both = smallest_stable_factor([&](double c) { return stable(c * s.mass, c * s.inertia); });
  s.mass *= both;
  s.inertia *= both;
  return s;
}

double time_step_of(const SimulationSpec& spec) {
  return spec.dt_s > 0.0 ? spec.dt_s : estimate_time_step(spec).dt_recommended_s;
}

}  // namespace sootfit::dem
