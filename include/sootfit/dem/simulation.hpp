#pragma once
// A running DEM simulation: particle state, the interactions its spec
// enabled, and velocity Verlet for translation and rotation.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sootfit/dem/interaction.hpp"
#include "sootfit/dem/necks.hpp"
#include "sootfit/dem/pair_list.hpp"
#include "sootfit/dem/simulation_spec.hpp"
#include "sootfit/dem/time_step.hpp"

namespace sootfit::dem {

class Simulation {
 public:
  // Throws InstabilityError when a given dt exceeds the stability limit.
  explicit Simulation(const SimulationSpec& spec);

  // Adds an interaction with an outside body (the AFM tip). Forces are
  // re-evaluated so the next step starts consistently.
  void add_interaction(std::unique_ptr<Interaction> interaction);

  // One velocity Verlet step; then necks at or above E_crit break. Throws
  // InstabilityError (state left as it was reached) when the run blows up.
  void step();
  void run(std::uint64_t steps);

  // What a quasi-static relaxation needs (fire_relaxation.hpp): the step size
  // may change between steps (the stability checks follow it), velocities
  // are modified between steps, and forces re-evaluated without advancing
  // the history springs after such a change.
  void set_dt_s(double dt_s) { dt_s_ = dt_s; }
  ParticleState& mutable_state() { return state_; }
  void refresh_forces() { compute_forces(0.0); }
  // Inertia for the relaxation dynamics only (mass scaling, fire_relaxation.hpp):
  // factors >= 1 on each particle's mass and moment of inertia and on the
  // bodies' masses (the free coordinates). Forces, and so equilibria, do not
  // depend on them. Empty vectors: the physical inertia, as in any dynamics.
  struct InertiaScaling {
    std::vector<double> mass;     // per particle
    std::vector<double> inertia;  // per particle
    double bodies = 1.0;
  };
  void set_inertia_scaling(InertiaScaling scaling) { scaling_ = std::move(scaling); }
  const InertiaScaling& inertia_scaling() const { return scaling_; }
  // The relaxation's active set (fire_relaxation.hpp): only the particles
  // marked 1 move (the others keep their positions, and their velocities
  // must be zero); the bodies (the tip) move as always. The terms among the
  // resting particles alone (ForceScope's frozen part) are evaluated here,
  // once, and kept while the set stands (evaluated again if a resting
  // particle is moved from outside, as the tip's hanging cluster is); each
  // step then evaluates the rest, so that every particle's force stays the
  // whole of its terms. An empty mask ends it: every particle moves and every
  // term is evaluated.
  void set_active_set(std::vector<std::uint8_t> active);
  const std::vector<std::uint8_t>& active_set() const { return active_; }
  // How many particles move: all without an active set, else those marked.
  std::size_t moving_particles() const { return active_.empty() ? state_.size() : moving_; }
  // While held, necks at or above E_crit are kept (the quasi-static trials:
  // a neck breaks where its equilibrium energy reaches E_crit, not where a
  // relaxation path overshoots it); necks_overstressed() says whether any is.
  void hold_ruptures(bool held) { ruptures_held_ = held; }
  bool necks_overstressed() const { return necks_ && necks_->overstressed(); }
  // The free coordinates of the bodies the interactions own (the coupled tip).
  std::vector<FreeCoordinate> free_coordinates();
  // Per interaction, its name and which particles (or pairs) touch its
  // surfaces now (Interaction::touching).
  std::vector<std::pair<std::string, std::vector<std::size_t>>> touching() const;

  // The whole dynamic state (particles, contact and neck histories, the
  // bodies of the interactions, time and breaks), to go back to.
  struct Checkpoint {
    ParticleState state;
    std::optional<PairList> pair_list;
    std::vector<std::unique_ptr<Interaction>> interactions;
    std::unique_ptr<NeckModel> necks;
    double time_s;
    std::uint64_t steps;
    std::size_t breaks;
    double dt_s;
  };
  Checkpoint checkpoint() const;
  void restore(const Checkpoint& checkpoint);

  double time_s() const { return time_s_; }
  std::uint64_t steps_done() const { return steps_; }
  double dt_s() const { return dt_s_; }
  bool dt_automatic() const { return dt_automatic_; }
  const TimeStepEstimate& time_step_estimate() const { return estimate_; }

  const ParticleState& state() const { return state_; }
  const ParticleProperties& particles() const { return particles_; }
  const NeckModel* necks() const { return necks_.get(); }
  const PairList* pair_list() const { return pair_list_ ? &*pair_list_ : nullptr; }
  const std::vector<NeckBreak>& breaks() const { return breaks_; }
  std::vector<std::string> active_interactions() const;

  // Energy and momentum bookkeeping (about the origin).
  double kinetic_energy_J() const;
  double potential_energy_J() const;
  Vec3 linear_momentum() const;
  Vec3 angular_momentum() const;

 private:
  void compute_forces(double hist_dt);
  // Rebuilds the pair list when a particle has moved past its skin.
  void update_pair_list();
  // Every interaction's and the necks' terms in `scope`, added to f and tau.
  void add_terms(double hist_dt, const ForceScope& scope);
  // The frozen part at the present positions, and whether a resting particle
  // has moved since it was evaluated.
  void evaluate_frozen_part();
  bool frozen_part_stale() const;
  void check_stability(double max_speed2, double max_spin2) const;
  void check_rupture_resolved(const NeckBreak& b) const;
  // What the instability message advises about the time step.
  std::string step_advice() const;

  ParticleProperties particles_;
  double mass_;
  double inertia_;
  ParticleState state_;
  std::optional<PairList> pair_list_;
  std::vector<std::unique_ptr<Interaction>> interactions_;
  std::unique_ptr<NeckModel> necks_;
  bool track_orientation_ = false;
  TimeStepEstimate estimate_;
  InertiaScaling scaling_;
  std::vector<std::uint8_t> active_;     // empty: every particle moves
  std::size_t moving_ = 0;               // particles marked in active_
  std::vector<Vec3> frozen_f_, frozen_tau_;  // the frozen part's forces and torques ...
  std::vector<Vec3> frozen_x_;               // ... at these positions
  bool ruptures_held_ = false;
  double dt_s_ = 0.0;
  double max_step_m_ = 0.0;  // largest resolvable displacement per step
  bool dt_automatic_ = false;
  double time_s_ = 0.0;
  std::uint64_t steps_ = 0;
  std::vector<NeckBreak> breaks_;
};

}  // namespace sootfit::dem
