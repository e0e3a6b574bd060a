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

  // An interaction with a body of its own (the AFM tip) advances that body
  // with the particles: kick() at each velocity half step, drift() when the
  // positions move to time t_next_s. Particle-only interactions ignore them.
  virtual void kick(double /*half_dt_s*/) {}
  virtual void drift(double /*t_next_s*/, double /*dt_s*/) {}
};

}  // namespace sootfit::dem
