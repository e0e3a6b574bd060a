#pragma once
// An interaction adds forces and torques to the particle state. A simulation
// holds only the interactions its scene enabled (OpenMM-style: adding one
// never touches the integrator).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

// The one free coordinate of a body an interaction owns (the tip hanging on
// its cantilever spring), as a relaxation sees it.
struct FreeCoordinate {
  double* velocity_m_s;  // its rate of change, modified by the relaxation
  double force_N;        // net force on it at the last evaluation
};

// Which of its terms an evaluation adds (the relaxation's active set,
// Simulation::set_active_set). Without a mask, every term. With a mask of the
// particles that move, either the active part (every term with at least one
// moving particle, and every term with a moving body such as the tip) or the
// frozen part (the terms among resting particles only, with the static
// bodies: the substrate, the still air). The two parts add up to the whole.
struct ForceScope {
  const std::vector<std::uint8_t>* active = nullptr;
  bool frozen_part = false;

  // A term of particle i alone (with a static body).
  bool covers(std::size_t i) const { return !active || (((*active)[i] != 0) != frozen_part); }
  // A term between particles i and j.
  bool covers(std::size_t i, std::size_t j) const {
    return !active || ((((*active)[i] | (*active)[j]) != 0) != frozen_part);
  }
  // The terms with a moving body (the tip): all in the active part.
  bool covers_moving_body() const { return !frozen_part; }
};

class Interaction {
 public:
  virtual ~Interaction() = default;
  // Adds to state.f and state.tau the terms `scope` covers. History springs
  // advance by hist_dt (the time step, or 0 when forces are only evaluated).
  virtual void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) = 0;
  // Potential energy at the current state (J), for energy balances.
  virtual double potential_energy(const ParticleState& state) const = 0;
  virtual std::string name() const = 0;

  // An interaction with a body of its own (the AFM tip) advances that body
  // with the particles: kick() at each velocity half step, drift() when the
  // positions move to time t_next_s. Particle-only interactions ignore them.
  virtual void kick(double /*half_dt_s*/) {}
  virtual void drift(double /*t_next_s*/, double /*dt_s*/) {}
  // Which particles (or pairs, as i N + j) touch the surfaces of this
  // interaction at the given state, ascending; the quasi-static protocol tells
  // snaps by changes in it.
  virtual std::vector<std::size_t> touching(const ParticleState& /*state*/) const { return {}; }
  // That body's free coordinate, if it has one.
  virtual std::optional<FreeCoordinate> free_coordinate() { return std::nullopt; }

  // Checkpoints (Simulation::checkpoint): a copy of this interaction's state,
  // and copying such a state back (other is of the same type).
  virtual std::unique_ptr<Interaction> clone() const = 0;
  virtual void assign_from(const Interaction& other) = 0;
};

// clone() and assign_from() by the copy operations of Derived.
template <class Derived>
class CopyableInteraction : public Interaction {
 public:
  std::unique_ptr<Interaction> clone() const override {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
  void assign_from(const Interaction& other) override {
    static_cast<Derived&>(*this) = static_cast<const Derived&>(other);
  }
};

}  // namespace sootfit::dem
