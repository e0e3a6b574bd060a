#include "sootfit/dem/air_drag.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sootfit::dem {

double cunningham_correction(double knudsen) {
  if (knudsen <= 0.0) return 1.0;
  return 1.0 + knudsen * (1.257 + 0.400 * std::exp(-1.10 / knudsen));
}

double rotational_slip_correction(double knudsen) { return 1.0 + 12.0 * 0.499 * std::max(knudsen, 0.0); }

AirDrag::AirDrag(const AirDragParams& params, double radius_m) {
  const double knudsen = params.mean_free_path_m / radius_m;
  const double mu = params.viscosity_Pa_s;
  b_translation_ = 6.0 * std::numbers::pi * mu * radius_m / cunningham_correction(knudsen);
  b_rotation_ = 8.0 * std::numbers::pi * mu * radius_m * radius_m * radius_m / rotational_slip_correction(knudsen);
}

void AirDrag::add_forces(ParticleState& state, double /*hist_dt*/, const ForceScope& scope) {
  for (std::size_t i = 0; i < state.size(); ++i) {
    if (!scope.covers(i)) continue;
    state.f[i] -= b_translation_ * state.v[i];
    state.tau[i] -= b_rotation_ * state.w[i];
  }
}

}  // namespace sootfit::dem
