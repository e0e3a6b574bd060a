#include "sootfit/dem/time_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sootfit::dem {

namespace {

// Effective inverse masses (in units of 1/m) of the modes of a pair of equal
// spheres and of a sphere on an immovable body. I = 2/5 m R^2, so a torque
// through lever R acts on R^2/I = 2.5/m.
struct InverseMass {
  double normal, sliding, rotation;
};
constexpr InverseMass kPair{2.0, 2.0 + 5.0, 5.0};
constexpr InverseMass kWall{1.0, 1.0 + 2.5, 2.5};

struct Tracker {
  TimeStepEstimate& e;
  double inv_m;
  void spring(double k, double inv_mass, const std::string& what) {
    const double w = std::sqrt(k * inv_mass * inv_m);
    if (w > e.omega_max_rad_s) {
      e.omega_max_rad_s = w;
      e.omega_source = what;
    }
  }
  void damper(double gamma, double inv_mass, const std::string& what) {
    const double rate = gamma * inv_mass * inv_m;
    if (rate > e.damping_rate_max_1_s) {
      e.damping_rate_max_1_s = rate;
      e.damping_source = what;
    }
  }
  void contact(const ContactParams& p, const InverseMass& im, const std::string& who) {
    spring(p.k_n, im.normal, who + " normal spring");
    damper(p.gamma_n, im.normal, who + " normal damping");
    spring(p.sliding.k, im.sliding, who + " sliding spring");
    damper(p.sliding.gamma, im.sliding, who + " sliding damping");
    spring(p.rolling.k, im.rotation, who + " rolling spring");
    damper(p.rolling.gamma, im.rotation, who + " rolling damping");
    spring(p.torsion.k, im.rotation, who + " torsion spring");
    damper(p.torsion.gamma, im.rotation, who + " torsion damping");
  }
};

}  // namespace

TimeStepEstimate estimate_time_step(const SimulationSpec& spec) {
  TimeStepEstimate e;
  Tracker t{e, 1.0 / spec.particles.mass_kg()};
  if (spec.contact) t.contact(*spec.contact, kPair, "contact");
  if (spec.substrate && spec.substrate->contact) t.contact(*spec.substrate->contact, kWall, "substrate contact");
  for (const SurfaceContact& surface : spec.other_surfaces) {
    // A movable body adds its inverse mass to the particle's (in units of 1/m).
    const double extra = surface.body_mass_kg > 0.0 ? spec.particles.mass_kg() / surface.body_mass_kg : 0.0;
    t.contact(surface.contact, {kWall.normal + extra, kWall.sliding + extra, kWall.rotation}, surface.name + " contact");
  }
  if (spec.necks && !spec.necks->necks.empty()) {
    const ContactParams& b = spec.necks->params.bonded;
    if (spec.necks->params.model == NeckModelKind::BondedContact) {
      t.contact(b, kPair, "neck");
    } else {
      // Five springs in parallel in stretching (5k); bending about a side
      // axis stores 3/2 k R^2 theta^2, i.e. torque 3 k R^2 per radian.
      t.spring(5.0 * b.k_n, kPair.normal, "neck connector springs (stretching)");
      t.spring(3.0 * b.k_n, kPair.rotation, "neck connector springs (bending)");
      t.damper(5.0 * b.gamma_n, kPair.normal, "neck connector dashpots");
    }
  }
  const double inf = std::numeric_limits<double>::infinity();
  const double by_omega = e.omega_max_rad_s > 0 ? 1.0 / e.omega_max_rad_s : inf;
  const double by_rate = e.damping_rate_max_1_s > 0 ? 1.0 / e.damping_rate_max_1_s : inf;
  e.dt_stability_limit_s = std::min(2.0 * by_omega, 2.0 * by_rate);
  e.dt_recommended_s = std::min(kAccuracyOmegaDt * by_omega, kAccuracyRateDt * by_rate);
  return e;
}

}  // namespace sootfit::dem
