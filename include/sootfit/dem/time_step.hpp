#pragma once
// Time-step limits from the springs, dampers and masses (physics.md section 1).
//
// Each mode (a spring k with a dashpot gamma acting on an effective inverse
// mass 1/m_eff) has w = sqrt(k / m_eff) and a damping rate r = gamma / m_eff.
// Velocity Verlet with the velocity-dependent force taken at the half step is
// stable for (w dt)^2 + 2 r dt < 4, i.e. dt < (sqrt(r^2 + 4 w^2) - r) / w^2
// (2/w without damping, 2/r without a spring). That is exact for one pair;
// a particle held by z necks (z >= 2) is limited earlier: measured on chains,
// trees and stars of set-A and set-B necks, the largest stable step was 0.64,
// 0.61, 0.56 and 0.51 of the pair limit for z = 2, 3, 4, 6, so the limit is
// scaled by 0.85 / sqrt(z). The steepest Hamaker force (its slope at h0)
// counts as a spring. The automatic step is the smaller of 0.3 / w_max
// (about 1 % phase error) and half the stability limit.
#include <string>
#include <vector>

#include "sootfit/dem/simulation_spec.hpp"

namespace sootfit::dem {

// One spring-dashpot mode, with its inverse effective mass (1/kg) split into
// the share of the translation and of the rotation, so that the limit can be
// taken again for other masses (inertia_scale_for).
struct StepMode {
  double k = 0.0;
  double gamma = 0.0;
  double inv_translation_1_kg = 0.0;
  double inv_rotation_1_kg = 0.0;
};

struct TimeStepEstimate {
  double omega_max_rad_s = 0.0;      // fastest spring
  std::string omega_source;          // which spring
  double damping_rate_max_1_s = 0.0; // strongest damping
  std::string damping_source;
  int coordination = 0;              // most necks on one particle
  double dt_stability_limit_s = 0.0;
  std::string limit_source;          // the mode that sets the limit
  double dt_recommended_s = 0.0;
  // The first mode whose angular frequency or damping rate is not a finite
  // number (a stiffness or damping so large, for the particle mass, that it
  // overflows), e.g. "contact normal spring"; empty when every one is finite.
  std::string non_finite_source;
  std::vector<StepMode> modes;       // every mode counted
};

// Factors on every particle's mass and moment of inertia (and on the bodies'
// masses), as the quasi-static relaxation uses them (fire_relaxation.hpp).
struct InertiaScale {
  double mass = 1.0;
  double inertia = 1.0;
};

// The stability limit with the masses and moments of inertia so scaled.
double stability_limit_s(const TimeStepEstimate& estimate, const InertiaScale& scale);

// The smallest factors (>= 1, to within 1 %) with which dt_s is within the
// stability limit: translation and rotation each as light as their own modes
// allow, then both raised by one factor for the modes that mix them.
InertiaScale inertia_scale_for(const TimeStepEstimate& estimate, double dt_s);

inline constexpr double kAccuracyOmegaDt = 0.3;
inline constexpr double kRecommendedFractionOfLimit = 0.5;

TimeStepEstimate estimate_time_step(const SimulationSpec& spec);

// The step a simulation of `spec` runs with: spec.dt_s when given, else the
// recommended one (infinite when no spring or damper is enabled).
double time_step_of(const SimulationSpec& spec);

}  // namespace sootfit::dem
