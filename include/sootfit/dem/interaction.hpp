#pragma once
// An interaction adds forces and torques to the particle state. A simulation
// holds only the interactions its scene enabled (OpenMM-style: adding one
// never touches the integrator).
#include <string>

#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

class Interaction {
 public:
  virtual ~Interaction() = default;
  // Adds to state.f and state.tau. History springs advance by hist_dt (the
  // time step, or 0 when forces are only evaluated).
  virtual void add_forces(ParticleState& state, double hist_dt) = 0;
  // Potential energy at the current state (J), for energy balances.
  virtual double potential_energy(const ParticleState& state) const = 0;
  virtual std::string name() const = 0;
};

}  // namespace sootfit::dem
