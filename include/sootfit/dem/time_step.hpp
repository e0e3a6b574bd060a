#pragma once
// Time-step limits from the stiffest spring and the strongest damping
// (physics.md section 1). For a spring of stiffness k acting on an effective
// inverse mass 1/m_eff, w = sqrt(k/m_eff); velocity Verlet is stable for
// w dt < 2 and accurate (about 1 % phase error) for w dt < 0.3. A dashpot
// gamma decays velocities at the rate gamma/m_eff, explicit integration of
// which is stable for rate dt < 2.
#include <string>

#include "sootfit/dem/simulation_spec.hpp"

namespace sootfit::dem {

struct TimeStepEstimate {
  double omega_max_rad_s = 0.0;      // fastest spring
  std::string omega_source;          // which spring
  double damping_rate_max_1_s = 0.0; // strongest damping
  std::string damping_source;
  double dt_stability_limit_s = 0.0; // min(2/omega, 2/rate)
  double dt_recommended_s = 0.0;     // min(0.3/omega, 0.5/rate)
};

// Safety factors of the automatic rule, relative to omega and the damping rate.
inline constexpr double kAccuracyOmegaDt = 0.3;
inline constexpr double kAccuracyRateDt = 0.5;

TimeStepEstimate estimate_time_step(const SimulationSpec& spec);

}  // namespace sootfit::dem
